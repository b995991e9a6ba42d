# SPDX-License-Identifier: MIT
"""The offline (forward-backward) estimate end to end (issue 13): ``orientd --replay --offline``,
``orient.estimate(..., offline=True)`` and ``orient smooth``. Offline beats online on a simulated phone-class trace
with a large gyro bias from a moving start; the output format equals replay's; runs are deterministic; bad
requests fail with a clear message. Skips when orientd or the core library is not built."""
from __future__ import annotations

import io
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from orient.evaluate import score

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build"))
ORIENTD = BUILD / "orientd"

pytestmark = pytest.mark.skipif(not ORIENTD.exists(), reason=f"orientd is not built at {ORIENTD}")


def _lib_missing() -> str | None:
    try:
        from orient.estimator import library_path

        library_path()
    except Exception as e:  # EstimatorUnavailable: not built here
        return str(e)
    return None


needs_lib = pytest.mark.skipif(_lib_missing() is not None, reason="the orient_capi library is not built")


@pytest.fixture(scope="module")
def trace(tmp_path_factory) -> Path:
    """60 s hand-held at 100 Hz through the phone preset: a turn-on gyro bias of several deg/s, motion from t = 0,
    the magnetometer at 50 Hz (empty cells between)."""
    from imusim.generate import generate
    from orient.trace import write_trace

    p = tmp_path_factory.mktemp("offline") / "phone.csv"
    write_trace(p, generate("handheld", "phone", 100.0, 60.0, 3))
    return p


def replay(trace: Path, mode: str, *extra: str) -> str:
    p = subprocess.run([str(ORIENTD), "--replay", str(trace), "--mode", mode, *extra], capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    return p.stdout


def table(text: str) -> np.ndarray:
    return np.loadtxt(io.StringIO(text), delimiter=",", skiprows=1, ndmin=2)


def test_offline_beats_online_and_keeps_the_replay_format(trace):
    from orient.trace import read_trace

    tr = read_trace(trace)
    for mode in ("9d", "6d"):
        on, off = replay(trace, mode), replay(trace, mode, "--offline")
        assert on.splitlines()[0] == off.splitlines()[0] == "t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags"
        a, b = table(on), table(off)
        assert a.shape == b.shape == (len(tr), 11)
        assert np.array_equal(a[:, 0], b[:, 0])  # t written back the same way
        assert np.isfinite(b).all() and np.allclose(np.linalg.norm(b[:, 1:5], axis=1), 1.0, atol=1e-6)
        assert (b[:, 8:10] >= 0).all() and (b[:, 8:10] <= np.pi + 1e-6).all()
        s_on, s_off = score(a[:, 1:5], tr.quat), score(b[:, 1:5], tr.quat)
        e_on, e_off = (s_on.total_deg, s_off.total_deg) if mode == "9d" else (s_on.inclination_deg,
                                                                               s_off.inclination_deg)
        print(f"{mode}: online {e_on:.2f} deg, offline {e_off:.2f} deg")
        assert e_off < 0.8 * e_on, (mode, e_on, e_off)
    # bias known in hindsight: at the first row the offline bias is already what the whole recording showed (the
    # online one starts from zero)
    import json

    truth_bias = np.array(json.loads(tr.meta["sensor"])["gyro"]["bias"])
    e_on = np.linalg.norm(table(replay(trace, "6d"))[0, 5:8] - truth_bias)
    e_off = np.linalg.norm(table(replay(trace, "6d", "--offline"))[0, 5:8] - truth_bias)
    assert e_off < 0.5 * e_on, (np.degrees(e_on), np.degrees(e_off))


def test_offline_is_deterministic_and_refuses_gyro_mode(trace):
    assert replay(trace, "9d", "--offline") == replay(trace, "9d", "--offline")
    p = subprocess.run([str(ORIENTD), "--replay", str(trace), "--mode", "gyro", "--offline"], capture_output=True,
                       text=True)
    assert p.returncode == 2 and "--offline needs --mode 6d or 9d" in p.stderr and p.stdout == ""


@needs_lib
def test_python_api_and_orient_smooth_agree_with_replay(trace, tmp_path):
    import orient
    from orient.cli import main
    from orient.trace import read_trace

    tr = read_trace(trace)
    for mode in ("9d", "6d"):
        ref = table(replay(trace, mode, "--offline"))
        q = orient.estimate(tr.t, tr.gyr, tr.acc, tr.mag, mode=mode, offline=True)
        assert np.abs(q - ref[:, 1:5]).max() < 1e-6
        out = tmp_path / f"smooth_{mode}.csv"
        assert main(["smooth", str(trace), "-o", str(out), "--mode", mode]) == 0
        text = out.read_text()
        assert text.splitlines()[0] == "t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags"
        got = table(text)
        assert got.shape == ref.shape and np.array_equal(got[:, 0], ref[:, 0]) and np.array_equal(got[:, 10],
                                                                                                   ref[:, 10])
        assert np.abs(got[:, 1:10] - ref[:, 1:10]).max() < 1e-6
        if mode == "6d":  # the same code and writer: the very same file
            assert text == replay(trace, mode, "--offline")


@needs_lib
def test_estimator_offline_refusals(trace, tmp_path, capsys):
    import orient
    from orient.cli import main

    with pytest.raises(ValueError, match="6d or 9d"):
        orient.Estimator("gyro").offline_batch(np.arange(3.0), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="t must increase"):
        orient.estimate(np.array([0.0, 0.0]), np.zeros((2, 3)), np.zeros((2, 3)), mode="6d", offline=True)
    # a log without raw samples cannot be smoothed: it says so, exit 1, nothing written
    log = tmp_path / "est.csv"
    log.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n0.01,1,0,0,0\n")
    assert main(["smooth", str(log), "-o", str(tmp_path / "out.csv")]) == 1
    assert "orient smooth" in capsys.readouterr().err and not (tmp_path / "out.csv").exists()
    assert main(["smooth", str(trace), "-o", str(tmp_path / "x.csv"), "--set", "no_such=1"]) == 2
    assert "no_such" in capsys.readouterr().err


BROAD = REPO.parent / "shared" / "datasets" / "broad"


@pytest.mark.skipif(not BROAD.is_dir(), reason=f"BROAD data not present at {BROAD} (../shared absent)")
def test_broad_attached_phone_hard_iron_in_hindsight(tmp_path):
    """BROAD trial 27: a vibrating phone lies on the IMU, a field offset fixed to the body over a narrow range of
    orientations (no sphere fit pins it down). The offline heading takes the online estimator's gyro-aided hard
    iron after the whole recording: bench_families.py shows 1.05 deg 9D total (6.41 without it, online 3.95)."""
    from imusim.importers import import_broad
    from orient.trace import write_trace

    tr = import_broad(BROAD / "27_disturbed_phone_vibration_B.hdf5")
    path = tmp_path / "broad27.csv"
    write_trace(path, tr)
    off = score(table(replay(path, "9d", "--offline"))[:, 1:5], tr.quat, tr.moving)
    on = score(table(replay(path, "9d"))[:, 1:5], tr.quat, tr.moving)
    assert off.total_deg < 2.0 and off.total_deg < 0.6 * on.total_deg, (off, on)


INRIA = REPO.parent / "shared" / "datasets" / "inria"


@pytest.mark.skipif(not INRIA.is_dir(), reason=f"Inria data not present at {INRIA} (../shared absent)")
def test_inria_running_hand_inclination_in_hindsight():
    """Inria's Jakob_Nexus5_NoDist_RunningHand: arm swing at 120-170 deg/s with a raw phone gyro (z bias about 3.5
    deg/s). The causal passes learn about 9.6 deg/s there and their join gave 8.05 deg 6D inclination (online
    4.97); the zero-phase stage's bias fit brings the bias to about 4 deg/s and the inclination to 2.10 deg
    (bench_families.py --offline; VQF offline 1.55)."""
    from orient.trace import read_trace

    path = INRIA / "Jakob_Nexus5_NoDist_RunningHand.csv"
    tr = read_trace(path)
    rows = table(replay(path, "6d", "--offline"))
    s = score(rows[:, 1:5], tr.quat, tr.moving)
    assert s.inclination_deg < 3.0, s
    bz = np.degrees(np.median(rows[:, 7]))
    assert 2.5 < bz < 5.5, bz
