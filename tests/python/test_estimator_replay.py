# SPDX-License-Identifier: MIT
"""End to end: the estimator through the built ``orientd --replay`` (CONVENTIONS.md, "Replay contract").

Finds the binary at $ORIENT_BUILD_DIR/orientd (default <repo>/build/orientd) and skips when it is not built.
Simulated traces come from ``imusim generate``; the real-data test replays one BROAD trial (skipped when
../shared is absent) and asserts bounds well inside what bench/bench_broad.py shows for it, so that a
regression fails and noise does not.
"""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from orient.evaluate import score

REPO = Path(__file__).resolve().parents[2]
ORIENTD = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build")) / "orientd"
BROAD = REPO.parent / "shared" / "datasets" / "broad"


def _replay_available() -> str | None:
    if not ORIENTD.exists():
        return f"orientd is not built at {ORIENTD} (build the tree, or set ORIENT_BUILD_DIR)"
    p = subprocess.run([str(ORIENTD), "--replay", "-"], input="", capture_output=True, text=True)
    if "not part of this build" in p.stderr:
        return f"{ORIENTD} was linked without replay.c: {p.stderr.strip()}"
    return None


_WHY = _replay_available()
pytestmark = pytest.mark.skipif(_WHY is not None, reason=_WHY or "")


def replay(trace: Path | str, mode: str, *extra: str, stdin: str | None = None) -> np.ndarray:
    p = subprocess.run([str(ORIENTD), "--replay", str(trace), "--mode", mode, *extra], capture_output=True,
                       text=True, input=stdin)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].startswith("t,qw,qx,qy,qz")
    return np.loadtxt(lines[1:], delimiter=",", ndmin=2)


def generate(tmp_path: Path, scenario: str, *args: str) -> Path:
    from imusim.cli import main as imusim_main

    out = tmp_path / f"{scenario}.csv"
    assert imusim_main(["generate", scenario, *args, "-o", str(out)]) == 0
    return out


def test_rows_match_input_and_quaternions_are_unit(tmp_path):
    from orient.trace import read_trace

    path = generate(tmp_path, "random", "--duration", "5", "--seed", "3", "--jitter", "0.0005", "--drop", "0.02",
                    "--mag-rate", "20")
    tr = read_trace(path)
    for mode in ("gyro", "6d", "9d"):
        out = replay(path, mode)
        assert out.shape[0] == len(tr)
        np.testing.assert_allclose(out[:, 0], tr.t, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(out[:, 1:5], axis=1), 1.0, atol=1e-6)
    # the same through stdin
    out_stdin = replay("-", "9d", stdin=path.read_text())
    np.testing.assert_array_equal(out_stdin, replay(path, "9d"))


def test_gyro_mode_starts_from_truth_and_integrates_exactly(tmp_path):
    path = generate(tmp_path, "constant_rate", "--noise-free", "--duration", "10", "--param", "dps=1000")
    from orient.trace import read_trace

    tr = read_trace(path)
    out = replay(path, "gyro")
    s = score(out[:, 1:5], tr.quat)
    assert s.total_deg < 0.05, s  # float rounding only, over 10 s at 1000 deg/s


def test_simulated_9d_and_6d_accuracy(tmp_path):
    from orient.trace import read_trace

    # ideal sensor, hand-held motion with 3 m/s^2 accelerations: about 2.7 deg (9D total; 1.6 with the old fixed
    # 25 s heading filter, which does worse on noisy sensors: docs/ESTIMATOR.md), 0.87 deg (6D incl.)
    path = generate(tmp_path, "handheld", "--noise-free", "--duration", "60", "--seed", "1")
    tr = read_trace(path)
    s9 = score(replay(path, "9d")[:, 1:5], tr.quat)
    s6 = score(replay(path, "6d")[:, 1:5], tr.quat)
    assert s9.total_deg < 3.2, s9
    assert s6.inclination_deg < 1.3, s6


def test_magnetic_disturbance_is_rejected(tmp_path):
    from orient.trace import read_trace

    # a 40 uT field from 24 s to 36 s; about 0.1 deg heading error when it is rejected, tens of degrees if not
    path = generate(tmp_path, "mag_disturbance", "--noise-free", "--duration", "60", "--seed", "2")
    tr = read_trace(path)
    out = replay(path, "9d")
    s9 = score(out[:, 1:5], tr.quat)
    flags = out[:, 10].astype(int)
    assert np.any(flags & (1 << 3)), "no sample flagged MAG_REJECTED during the disturbance"
    assert s9.heading_deg < 1.0, s9


@pytest.mark.skipif(not BROAD.is_dir(), reason=f"BROAD data not present at {BROAD} (../shared absent)")
def test_broad_trial(tmp_path):
    from imusim.importers import import_broad
    from orient.trace import write_trace

    trial = BROAD / "05_undisturbed_slow_rotation_with_breaks_B.hdf5"
    tr = import_broad(trial)
    path = tmp_path / "broad05.csv"
    write_trace(path, tr)
    s9 = score(replay(path, "9d")[:, 1:5], tr.quat, tr.moving)
    s6 = score(replay(path, "6d")[:, 1:5], tr.quat, tr.moving)
    # bench_broad.py shows about 0.9 deg (9D total) and 0.33 deg (6D inclination) on this trial
    assert s9.total_deg < 1.5, s9
    assert s6.inclination_deg < 0.55, s6


INRIA = REPO.parent / "shared" / "datasets" / "inria"


@pytest.mark.skipif(not INRIA.is_dir(), reason=f"Inria phone data not present at {INRIA} (../shared absent)")
def test_inria_phone_trial():
    """A phone family trial end to end: raw iPhone 4S gyro with its turn-on bias, motion from the first sample, the
    magnetometer on a fraction of the rows."""
    from orient.trace import read_trace

    from orient.evaluate import errors

    path = INRIA / "Thibaud_iPhone4S_NoDist_AR.csv"
    tr = read_trace(path)
    r9, r6 = replay(path, "9d"), replay(path, "6d")
    s9 = score(r9[:, 1:5], tr.quat, tr.moving)
    s6 = score(r6[:, 1:5], tr.quat, tr.moving)
    # bench_families.py --trials shows about 3.1 deg (9D total; VQF 4.1) and 1.3 deg (6D inclination) on this trial
    assert s9.total_deg < 4.5, s9
    assert s6.inclination_deg < 2.0, s6
    # the reported std covers the error (columns incl_std, heading_std): 63 % of the moving samples for the 6D
    # inclination, 58 % for the 9D heading (26 % and 57 % while the inclination std ignored the bias loop's innovations)
    m = tr.moving.astype(bool) & np.all(np.isfinite(tr.quat), axis=1)
    cover_i6 = np.mean(errors(r6[m, 1:5], tr.quat[m]).inclination <= r6[m, 8])
    cover_h9 = np.mean(errors(r9[m, 1:5], tr.quat[m]).heading <= r9[m, 9])
    assert 0.45 <= cover_i6 <= 0.95, cover_i6
    assert 0.45 <= cover_h9 <= 0.95, cover_h9
