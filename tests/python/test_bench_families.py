# SPDX-License-Identifier: MIT
"""bench/bench_families.py's pieces: the phone-class preset, the simulated-trace maker (gaps, determinism), and
the harness end to end on a small simulated family with Orient alone (skipped when orientd is not built).
The benchmark's figures themselves are printed by the script, never asserted here."""
from __future__ import annotations

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
ORIENTD = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build")) / "orientd"
sys.path.insert(0, str(REPO / "bench"))

bf = pytest.importorskip("bench_families", reason="bench/bench_families.py imports the bench helpers")


def test_phone_preset_has_a_large_raw_gyro_bias_and_a_50_hz_calibrated_magnetometer():
    import json

    from imusim.generate import generate

    biases = []
    for seed in range(6):
        tr = generate("handheld", "phone", 100.0, 4.0, seed)
        sensor = json.loads(tr.meta["sensor"])
        biases.append(sensor["gyro"]["bias"])
        assert sensor["mag"]["bias"] == [0.0, 0.0, 0.0] and sensor["accel"]["bias"] == [0.0, 0.0, 0.0]
        fresh = np.all(np.isfinite(tr.mag), axis=1)
        assert fresh.sum() == 200  # 50 Hz of a 100 Hz trace for 4 s
        # handheld moves from the first sample: a moving start
        assert np.degrees(np.linalg.norm(tr.gyr[:20], axis=1)).max() > 5.0
    b = np.degrees(np.abs(np.array(biases)))
    assert b.max() <= 5.0 + 1e-6 and b.max() > 2.0  # several deg/s, within the preset's +-5 deg/s


def test_sim_maker_cuts_gaps_deterministically(tmp_path):
    kw = dict(scenario="handheld", preset="mpu9250-calibrated", rate_hz=100.0, duration_s=20.0)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    bf._make_sim(a, kw, {"gaps": (3, 0.3, 2.0)}, 4)
    bf._make_sim(b, kw, {"gaps": (3, 0.3, 2.0)}, 4)
    assert a.read_bytes() == b.read_bytes()
    from orient.trace import read_trace

    tr = read_trace(a)
    dt = np.diff(tr.t)
    assert np.sum(dt > 0.25) == 3 and dt.max() <= 2.0 + 0.02
    assert tr.meta["gaps"].startswith("3 gaps")


def test_field_fraction_follows_the_seed(tmp_path):
    kw = dict(scenario="mag_disturbance", preset="mpu9250-calibrated", rate_hz=50.0, duration_s=10.0)
    from orient.trace import read_trace

    fr = (0.05, 0.30)
    for seed, want in ((0, 0.05), (1, 0.30)):
        p = tmp_path / f"m{seed}.csv"
        bf._make_sim(p, kw, {"field_frac": fr}, seed)
        tr = read_trace(p)
        assert f"{want * bf.EARTH_FIELD_UT:g}"[:4] in tr.meta["scenario"]


needs_orientd = pytest.mark.skipif(not ORIENTD.exists(), reason=f"orientd is not built at {ORIENTD}")


@needs_orientd
def test_setting_names_come_from_orientd():
    names = bf.orientd_names(ORIENTD)
    assert len(names) >= 3 and all(n.replace("_", "").isalnum() for n in names)


@needs_orientd
def test_harness_end_to_end_on_a_small_family(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(bf, "SIM_SCENARIOS", [
        ("tiny handheld", dict(scenario="handheld", preset="phone", rate_hz=50.0, duration_s=6.0), {}),
        ("tiny gaps", dict(scenario="random", preset="mpu9250-calibrated", rate_hz=50.0, duration_s=6.0),
         {"gaps": (1, 0.3, 0.5)}),
    ])
    argv = ["--families", "sim", "--seeds", "2", "--no-peers", "--jobs", "1", "--cache", str(tmp_path),
            "--orientd", str(ORIENTD), "--trials"]
    assert bf.main(argv) == 0
    out = capsys.readouterr().out
    assert "simulated (imusim, exact truth): 4 trials (2 seeds x 2 scenarios)" in out
    assert "tiny gaps #1" in out and "runtime" in out
    row = next(ln for ln in out.splitlines() if "9D total RMSE (mean, deg)" in ln)
    assert math.isfinite(float(row.split()[-1]))
    assert len(list((tmp_path / "sim").glob("*.csv"))) == 4 and len(list((tmp_path / "truth").glob("*.npz"))) == 4
    # cached: a second run makes no new trace
    before = sorted(p.stat().st_mtime_ns for p in (tmp_path / "sim").glob("*.csv"))
    assert bf.main(argv) == 0
    assert sorted(p.stat().st_mtime_ns for p in (tmp_path / "sim").glob("*.csv")) == before


@needs_orientd
def test_bad_options_exit_2(tmp_path, capsys):
    assert bf.main(["--families", "moon", "--orientd", str(ORIENTD)]) == 2
    assert "unknown family moon" in capsys.readouterr().err
    assert bf.main(["--families", "sim", "--no-peers", "--orientd", str(ORIENTD), "--set", "no_such=1"]) == 2
    assert "no_such" in capsys.readouterr().err
    assert bf.main(["--families", "sim", "--orientd", str(tmp_path / "none")]) == 2


@needs_orientd
def test_missing_peer_is_exit_2_with_the_install_command(monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "vqf" else real(name, *a))
    assert bf.main(["--families", "sim", "--orientd", str(ORIENTD)]) == 2
    err = capsys.readouterr().err
    assert "vqf" in err and "requirements.txt" in err
