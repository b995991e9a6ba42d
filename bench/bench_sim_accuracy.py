#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Benchmark 2: the BROAD table on simulated traces with known truth (``imusim generate``).

Scenarios cover static, slow and fast rotation, translation (hand-held), magnetic disturbance, gyro bias with rests,
vibration, and timing faults (jitter and dropped samples), seen through imusim's ``mpu9250-calibrated`` preset
(``--sensors calibrated``, the default): scale, misalignment, accelerometer bias and hard/soft iron set to zero,
noise, quantization and the gyro's bias random walk kept, and a gyro bias of about 1 deg/s per axis
(imusim.sensor.CALIBRATED_GYRO_BIAS: what is left after a turn-on offset calibration, for the filters to estimate). Uncalibrated, the preset's
accelerometer bias (up to 80 mg) tilts every 6D estimate by degrees, a 20 uT hard iron turns every heading, and an
initial gyro offset of up to 5 deg/s with 3% scale errors dominates the rest: no filter can tell those from the
truth, so they would swamp the comparison. ``--sensors raw`` shows the preset as it is. Orient runs through ``orientd --replay``; VQF, Fusion and Madgwick as in
bench_broad.py (same settings, same NWU->ENU conversion). Peers assume a fixed rate (their APIs take one); where the
magnetometer leaves a sample empty they get the last one. Scores are RMS over all samples (orient.evaluate.score).

Usage: bench/bench_sim_accuracy.py [--orientd PATH] [--duration S] [--sensors calibrated|raw] [--no-peers]
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_broad import find_orientd, missing_peers, run_fusion, run_madgwick, run_orientd, run_vqf  # noqa: E402

from orient.evaluate import score  # noqa: E402

SCENARIOS = [
    ("static", ["static"]),
    ("slow rotation", ["random", "--param", "max_dps=60"]),
    ("fast rotation", ["random", "--param", "max_dps=600"]),
    ("translation (hand-held)", ["handheld"]),
    ("magnetic disturbance", ["mag_disturbance"]),
    ("gyro bias, rests", ["rest"]),
    ("vibration", ["vibration"]),
    ("jitter 1 ms + 2% dropped", ["random", "--param", "max_dps=200", "--jitter", "0.001", "--drop", "0.02"]),
    ("mag at 20 Hz", ["random", "--param", "max_dps=200", "--mag-rate", "20"]),
]


def hold_last(a: np.ndarray) -> np.ndarray:
    """Fill NaN rows with the previous measured row (the first measured row before any)."""
    a = a.copy()
    ok = np.all(np.isfinite(a), axis=1)
    if not ok.any():
        return np.zeros_like(a)
    idx = np.where(ok, np.arange(len(a)), 0)
    np.maximum.accumulate(idx, out=idx)
    first = int(np.argmax(ok))
    idx[:first] = first
    return a[idx]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--orientd")
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sensors", choices=("calibrated", "raw"), default="calibrated",
                    help="calibrated: systematic errors removed but a residual gyro bias (default); raw: the preset")
    ap.add_argument("--no-peers", action="store_true")
    args = ap.parse_args(argv)
    orientd = find_orientd(args.orientd)
    if not orientd.exists():
        print(f"bench_sim_accuracy: {orientd} not found; build it first", file=sys.stderr)
        return 2
    if not args.no_peers and (msg := missing_peers("bench_sim_accuracy")):
        print(msg, file=sys.stderr)
        return 2
    from imusim.cli import main as imusim_main
    from orient.trace import read_trace

    peers = [] if args.no_peers else [("VQF", run_vqf), ("Fusion", run_fusion), ("Madgwick", run_madgwick)]
    names = ["Orient"] + [p[0] for p in peers]
    from imusim.sensor import CALIBRATED_GYRO_BIAS
    what = (f"mpu9250-calibrated: no scale, axis, accelerometer bias or hard/soft iron errors, gyro bias "
            f"{CALIBRATED_GYRO_BIAS} rad/s" if args.sensors == "calibrated" else "mpu9250 as is (uncalibrated)")
    print(f"Simulated traces (imusim generate, preset {what}, {args.rate:g} Hz, {args.duration:g} s, seed "
          f"{args.seed}); RMS errors in degrees over all samples; 9D: total / heading / inclination, 6D: inclination")
    hdr = f"{'scenario':<26}" + "".join(f" | {n:^23}" for n in names)
    print(hdr)
    print(f"{'':<26}" + " | tot9  head9 inc9  inc6 " * len(names))
    table = {n: [] for n in names}
    with tempfile.TemporaryDirectory(prefix="orient-sim-") as tmp:
        preset = "mpu9250-calibrated" if args.sensors == "calibrated" else "mpu9250"
        for label, gen in SCENARIOS:
            path = Path(tmp) / "trace.csv"
            rc = imusim_main(["generate", *gen, "--preset", preset, "--rate", str(args.rate), "--duration",
                              str(args.duration), "--seed", str(args.seed), "-o", str(path)])
            if rc != 0:
                print(f"bench_sim_accuracy: imusim generate {' '.join(gen)} failed", file=sys.stderr)
                return 1
            tr = read_trace(path)
            res = {"Orient": (run_orientd(orientd, path, "9d")[0], run_orientd(orientd, path, "6d")[0])}
            rate = tr.rate_hz
            mag = hold_last(tr.mag) if tr.mag is not None else np.zeros_like(tr.acc)
            for n, fn in peers:
                res[n] = fn(tr.gyr, tr.acc, mag, rate)
            row = f"{label:<26}"
            for n in names:
                s9, s6 = score(res[n][0], tr.quat), score(res[n][1], tr.quat)
                table[n].append((s9.total_deg, s9.heading_deg, s9.inclination_deg, s6.inclination_deg))
                row += " | " + " ".join(f"{v:5.2f}" for v in table[n][-1]) + " "
            print(row, flush=True)
    print("-" * len(hdr))
    print(f"{'MEAN':<26}" + "".join(" | " + " ".join(f"{v:5.2f}" for v in np.mean(table[n], axis=0)) + " "
                                   for n in names))
    return 0


if __name__ == "__main__":
    sys.exit(main())
