# SPDX-License-Identifier: MIT
"""End to end: the real ``orientd --imu sim`` streams a trace through the simulated IMU, the real driver and the
estimator into a pseudo-terminal; ``orient log`` reads it through pyserial; the log matches the trace's truth
within the estimator's bounds, and orientd's exit (the pty closing) ends the log cleanly with a complete file.

Skips, saying why, while $ORIENT_BUILD_DIR/orientd (default build/orientd) does not exist or does not stream with
--imu sim yet.
"""
from __future__ import annotations

import os
import re
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from orient import protocol as P
from orient.cli import main
from orient.rotation import quat_conj, quat_from_axis_angle, quat_rotate

ROOT = Path(__file__).resolve().parents[2]
# Same convention as scripts/test.sh and test_orientd_stream.py: $ORIENT_BUILD_DIR/orientd (default build/).
ORIENTD = Path(os.environ.get("ORIENT_BUILD_DIR", ROOT / "build")) / "orientd"
RATE = 200.0
SECONDS = 4.0


def _trace(path: Path, seconds: float = SECONDS) -> None:
    """A smooth rotation with exact truth: gyro in the body frame, gravity and a field rotated into it."""
    from orient.trace import Trace, write_trace

    n = int(RATE * seconds)
    t = np.arange(n) / RATE
    # Rotation about a fixed tilted axis with angle a(t) = 0.6 sin(1.5 t): body rate = axis * a'(t).
    axis = np.array([0.4, -0.3, 0.866])
    axis /= np.linalg.norm(axis)
    ang = 0.6 * np.sin(1.5 * t)
    rate = 0.6 * 1.5 * np.cos(1.5 * t)
    q = quat_from_axis_angle(np.tile(axis, (n, 1)), ang)
    gyr = np.outer(rate, axis)
    g_world = np.array([0, 0, 9.80665])
    m_world = np.array([0.0, 20.0, -40.0])
    qi = quat_conj(q)
    acc = quat_rotate(qi, np.tile(g_world, (n, 1)))
    mag = quat_rotate(qi, np.tile(m_world, (n, 1)))
    write_trace(str(path), Trace(t, gyr, acc, mag, q, None, {"source": "test_host_e2e rotation"}))


def _streaming_orientd(tmp_path: Path, seconds: float = SECONDS) -> Path:
    if not ORIENTD.exists():
        pytest.skip(f"{ORIENTD} not built (run scripts/setup.sh or set $ORIENT_BUILD_DIR)")
    trace = tmp_path / "trace.csv"
    _trace(trace, seconds)
    try:
        r = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace), "--fast", "--port", "-",
                            "--count", "5"], capture_output=True, timeout=30)
    except subprocess.TimeoutExpired:
        pytest.skip(f"{ORIENTD} --imu sim --fast --count 5 did not finish in 30 s")
    got = P.Decoder().feed(r.stdout)
    if r.returncode != 0 or not any(isinstance(m, P.Orientation) for m in got):
        why = r.stderr.decode(errors="replace").strip().splitlines()
        pytest.skip(f"{ORIENTD} does not stream with --imu sim yet (exit {r.returncode}: "
                    f"{why[-1] if why else 'no orientation frames'})")
    return trace


def test_orientd_sim_over_pty_logged_matches_truth(tmp_path):
    trace = _streaming_orientd(tmp_path)
    link = tmp_path / "orientd.pty"
    proc = subprocess.Popen([str(ORIENTD), "--imu", "sim", "--trace", str(trace), "--realtime", "--port", "pty",
                             "--pty-link", str(link), "--mode", "6d", "--content", "all", "--samples"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 10
        while not link.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert link.exists(), f"orientd made no pty link: {proc.stderr.read().decode(errors='replace')}"
        out = tmp_path / "log.csv"
        part = Path(str(out) + ".part")
        res = {}
        argv = ["log", "--port", str(link), "-o", str(out), "-q"]
        th = threading.Thread(target=lambda: res.setdefault("rc", main(argv)), daemon=True)
        th.start()
        # The port is open once the .part file exists: what orientd sent before that is not the log's (opening a
        # serial port flushes its input), every frame sent after it is. When that was depends on how fast this
        # machine started the logger, so it is measured here, not assumed.
        deadline = time.monotonic() + 20
        while not part.exists() and th.is_alive() and time.monotonic() < deadline:
            time.sleep(0.01)
        t_open = time.monotonic()
        proc.wait(timeout=SECONDS + 20)
        th.join(10)
        assert not th.is_alive(), "orient log did not end when orientd closed the pty"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    err = proc.stderr.read().decode(errors="replace")
    assert proc.returncode == 0, err
    assert res["rc"] == 0
    assert out.exists() and not Path(str(out) + ".part").exists()
    assert out.read_text().endswith("\n")

    from orient.evalfiles import evaluate_files, read_estimate
    from orient.trace import read_trace

    est = read_estimate(str(out))
    log_as_trace = read_trace(str(out))  # a log with samples is a trace
    n = len(est.t)
    # Every sample whose frame left after the port was open is logged: from the time orientd says its timeline maps
    # to on CLOCK_MONOTONIC (a frame leaves at or after its sample's time) to the end of the trace, no row missing.
    m = re.search(r"CLOCK_MONOTONIC_us = timestamp_us \+ (-?\d+)", err)
    assert m, err
    tr = read_trace(str(trace))
    after_open = tr.t[tr.t * 1e6 + int(m.group(1)) >= t_open * 1e6]
    logged = set(np.rint(est.t * RATE).astype(int))
    missing = [t for t in after_open if int(round(t * RATE)) not in logged]
    assert len(after_open) > 0 and not missing, (f"{len(missing)} of the {len(after_open)} rows sent after the port "
                                                 f"was open not logged (from t = {missing[:1]} s); {n} rows logged")
    ok = np.isfinite(est.q).all(axis=1)
    assert ok.mean() > 0.95
    assert np.allclose(np.linalg.norm(est.q[ok], axis=1), 1, atol=1e-5)
    # Samples went through the simulated device and the real driver: equal to the trace within quantization.
    gyr_ok = np.isfinite(log_as_trace.gyr).all(axis=1)
    assert gyr_ok.mean() > 0.95
    # The device timestamps are the trace's sample times; at equal times the samples agree within the simulated
    # MPU-9250's quantization (gyro LSB 1e-3 rad/s at 2000 deg/s, accelerometer 5e-3 m/s^2 at 16 g, AK8963 0.15 uT).
    j = np.clip(np.searchsorted(tr.t, log_as_trace.t - 1e-7), 0, len(tr) - 1)
    same = (np.abs(tr.t[j] - log_as_trace.t) < 1e-6) & gyr_ok
    assert same.mean() > 0.9
    assert np.abs(log_as_trace.gyr[same] - tr.gyr[j[same]]).max() < 2e-3
    assert np.abs(log_as_trace.acc[same] - tr.acc[j[same]]).max() < 1e-2
    has_mag = same & np.isfinite(log_as_trace.mag).all(axis=1)
    assert has_mag.sum() > 0.3 * same.sum()
    assert np.abs(log_as_trace.mag[has_mag] - tr.mag[j[has_mag]]).max() < 0.5
    # After the estimator settles (first second), inclination stays within 2 deg in 6D for this smooth motion.
    r = evaluate_files(str(out), str(trace))
    settled = r.t > 1.0
    incl = np.degrees(r.errors.inclination[settled])
    incl = incl[np.isfinite(incl)]
    assert len(incl) > 0.5 * settled.sum()
    assert np.sqrt(np.mean(incl ** 2)) < 2.0, f"inclination RMSE {np.sqrt(np.mean(incl ** 2)):.2f} deg"


def test_orient_send_to_orientd(tmp_path, capsys):
    # Long enough that the trace cannot end (orientd exits) before the commands get there; terminated at the end.
    trace = _streaming_orientd(tmp_path, seconds=60.0)
    link = tmp_path / "orientd.pty"
    proc = subprocess.Popen([str(ORIENTD), "--imu", "sim", "--trace", str(trace), "--realtime", "--port", "pty",
                             "--pty-link", str(link), "--mode", "6d"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 10
        while not link.exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        assert link.exists()
        capsys.readouterr()
        assert main(["send", "--port", str(link), "query"]) == 0
        out = capsys.readouterr().out
        assert "GET_VERSION: OK" in out and "part: mpu9250" in out and "GET_STATUS: OK" in out
        assert "mode: 1" in out  # --mode 6d
        assert main(["send", "--port", str(link), "rate", "50"]) == 0
        assert "hz: 50" in capsys.readouterr().out
        # A rate the device would refuse is refused before it is sent (exit 2, issue 12); one above the sensor
        # rate, after GET_CONFIG told the host what that is.
        assert main(["send", "--port", str(link), "rate", "-3"]) == 2
        assert "positive finite" in capsys.readouterr().err
        assert main(["send", "--port", str(link), "rate", "1000"]) == 2
        assert "above the device's sensor rate 200" in capsys.readouterr().err
    finally:
        proc.terminate()
        proc.wait(10)
