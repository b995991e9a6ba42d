#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The Python API's cost: orient.estimate (the C core in-process, through ctypes) on N samples, against
`orientd --replay` on the same samples written as a trace (which also parses and prints text).

    ORIENT_BUILD_DIR=build python3 bench/bench_python_api.py [--samples 1000000] [--mode 9d] [--repeat 3]

Prints the figures (samples/s, wall time, best of --repeat); asserts nothing about speed. The samples are a
simulated 9D motion at 1 kHz with a 100 Hz magnetometer (NaN rows in between), like a recorded log.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def samples(n: int, rate: float = 1000.0, mag_every: int = 10):
    """A smooth rotation (roll, pitch, yaw sinusoids), its body rates, gravity and the earth field in the body
    frame, with noise, a gyro bias, and the magnetometer at a tenth of the rate (NaN rows in between)."""
    from orient.rotation import quat_conj, quat_from_rpy, quat_log, quat_mul, quat_rotate

    rng = np.random.default_rng(1)
    t = np.arange(n + 1) / rate
    rpy = np.stack([0.6 * np.sin(2 * np.pi * 0.13 * t), 0.4 * np.sin(2 * np.pi * 0.21 * t + 1),
                    1.5 * np.sin(2 * np.pi * 0.05 * t + 2)], axis=1)
    q = quat_from_rpy(rpy)
    gyr = 2 * quat_log(quat_mul(quat_conj(q[:-1]), q[1:])) * rate  # body rate over each interval
    q, t = q[:-1], t[:-1]
    qc = quat_conj(q)
    acc = quat_rotate(qc, np.array([0, 0, 9.81])) + rng.normal(0, 0.02, (n, 3))
    mag = quat_rotate(qc, np.array([0, 20.0, -45.0])) + rng.normal(0, 0.3, (n, 3))
    mag[np.arange(n) % mag_every != 0] = np.nan
    gyr = gyr + rng.normal(0, 0.002, (n, 3)) + 0.01
    return t, gyr, acc, mag


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--mode", default="9d", choices=("gyro", "6d", "9d"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-replay", action="store_true", help="skip the orientd --replay comparison")
    a = ap.parse_args()
    import orient
    from orient.estimator import library_path

    t0 = time.perf_counter()
    t, gyr, acc, mag = samples(a.samples)
    print(f"set-up: {a.samples} samples in {time.perf_counter() - t0:.1f} s")
    print(f"library: {library_path()}")
    best = cpu = float("inf")
    for _ in range(a.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        q = orient.estimate(t, gyr, acc, mag, mode=a.mode)
        best, cpu = min(best, time.perf_counter() - t0), min(cpu, time.process_time() - c0)
    assert q.shape == (a.samples, 4) and np.isfinite(q).all()
    print(f"orient.estimate ({a.mode}): {a.samples} samples in {best:.3f} s wall, {cpu:.3f} s CPU (best of "
          f"{a.repeat}) = {a.samples / best / 1e6:.2f} M samples/s (load average {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} CPUs)")
    orientd = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build")) / "orientd"
    if a.no_replay or not orientd.exists():
        print("orientd --replay: not measured" + ("" if a.no_replay else f" ({orientd} not built)"))
        return 0
    from orient.trace import Trace, write_trace

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "bench.csv"
        write_trace(path, Trace(t=t, gyr=gyr, acc=acc, mag=mag), exact=True)
        t0 = time.perf_counter()
        p = subprocess.run([str(orientd), "--replay", str(path), "--mode", a.mode], stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
        dt = time.perf_counter() - t0
        if p.returncode:
            print(f"orientd --replay failed: {p.stderr.strip()}", file=sys.stderr)
            return 1
    print(f"orientd --replay ({a.mode}, parses and prints CSV): {a.samples} samples in {dt:.3f} s = "
          f"{a.samples / dt / 1e6:.2f} M samples/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
