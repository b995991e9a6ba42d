#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Benchmark 1: orientation accuracy on the twelve BROAD trials, Orient next to VQF, Fusion and Madgwick.

Data and scoring: D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD - A Benchmark for Robust Inertial
Orientation Estimation", Data 6(7):72, 2021, doi:10.3390/data6070072 (CC BY 4.0). Scores come from
``orient.evaluate.score`` (RMS over the samples marked moving, no heading alignment).

Orient runs through the real contract, ``orientd --replay TRACE --mode 9d|6d``; the trials are converted once to
trace CSVs with ``imusim.importers.import_broad`` and cached outside the repository (``--cache``, default
``$ORIENT_CACHE`` or ``/tmp/orient-bench-cache/broad``). Peers run in the same invocation, each with its documented
defaults: VQF (``vqf`` package, default parameters), Fusion (``imufusion``, the settings its README gives:
gain 0.5, gyroscope range 2000 deg/s, rejection 10 deg / 10 deg, timeout 5 s, with its bias algorithm) and Madgwick
(``ahrs`` package, default gains). Fusion and Madgwick report NWU; they are converted to ENU here and the
conversion is checked against the truth at the start of every trial (printed as ``frame check``).

Usage: bench/bench_broad.py [--orientd PATH] [--data DIR] [--cache DIR] [--trials 02,07,...] [--no-peers]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from orient.evaluate import errors, score
from orient.rotation import quat_exp, quat_mul

REPO = Path(__file__).resolve().parents[1]
VQF_6D_INCL, VQF_9D_TOTAL = 0.587, 2.449  # issue 4's reference figures (measured with vqf defaults)
# The BROAD IMU's samples lag the optical truth by a few ms (gyro-truth cross-correlation; sensor filter delay).
# Predicting the output over that delay helps every filter alike; shown separately, never in the main table.
LATENCY = 0.0025

# NWU world -> ENU world: +90 deg about z (north = NWU x becomes ENU y), applied on the world side.
Q_NWU_TO_ENU = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])


PEER_REQUIREMENTS = REPO / "bench" / "requirements.txt"  # the peers' pins (their import names are their PyPI names)


def missing_peers(prog: str) -> str | None:
    """None when every peer package imports; otherwise the message that says which are missing and how to get them."""
    import importlib.util

    pins = [ln.split("#")[0].strip() for ln in PEER_REQUIREMENTS.read_text().splitlines()]
    missing = [name for name in (p.split("==")[0] for p in pins if p) if importlib.util.find_spec(name) is None]
    if not missing:
        return None
    return (f"{prog}: the peer package(s) {', '.join(missing)} are not installed in {sys.executable}; install them with "
            f"'{Path(sys.executable).parent / 'pip'} install -r {PEER_REQUIREMENTS}', "
            f"or run with --no-peers for Orient alone")


def find_orientd(arg: str | None) -> Path:
    if arg:
        return Path(arg)
    return Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build")) / "orientd"


def convert(hdf5: Path, cache: Path) -> Path:
    """The trial as a trace CSV in the cache (rebuilt when the .hdf5 is newer)."""
    from imusim.importers import import_broad
    from orient.trace import write_trace

    out = cache / (hdf5.stem + ".csv")
    if not out.exists() or out.stat().st_mtime < hdf5.stat().st_mtime:
        cache.mkdir(parents=True, exist_ok=True)
        tmp = out.with_suffix(".tmp")
        write_trace(tmp, import_broad(hdf5))
        tmp.replace(out)
    return out


def run_orientd(orientd: Path, trace: Path, mode: str, *extra: str) -> tuple[np.ndarray, float]:
    t0 = time.perf_counter()
    p = subprocess.run([str(orientd), "--replay", str(trace), "--mode", mode, *extra], capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"bench_broad: orientd failed on {trace}: {p.stderr.strip()}")
    lines = p.stdout.splitlines()
    if not lines or not lines[0].startswith("t,qw,qx,qy,qz"):
        raise SystemExit(f"bench_broad: orientd output on {trace} lacks the t,qw,qx,qy,qz header")
    q = np.loadtxt(lines[1:], delimiter=",", usecols=(1, 2, 3, 4), ndmin=2)
    return q, dt


def run_vqf(gyr, acc, mag, rate, latency: float = 0.0):
    from vqf import VQF

    out = VQF(1.0 / rate).updateBatch(np.ascontiguousarray(gyr), np.ascontiguousarray(acc), np.ascontiguousarray(mag))
    if latency > 0:  # the same output prediction as orientd --latency: q (x) exp((gyr - bias) * latency)
        d = quat_exp((gyr - out["bias"]) * latency)
        return quat_mul(out["quat9D"], d), quat_mul(out["quat6D"], d)
    return out["quat9D"], out["quat6D"]


def run_fusion(gyr, acc, mag, rate):
    import imufusion

    res = []
    for use_mag in (True, False):
        ahrs = imufusion.Ahrs()
        ahrs.set_settings(imufusion.AhrsSettings(sample_rate=rate, convention=imufusion.CONVENTION_NWU, gain=0.5,
                                                 gyroscope_range=2000.0, acceleration_rejection=10.0,
                                                 magnetic_rejection=10.0, rejection_timeout=5.0))
        bias = imufusion.Bias()
        bias.set_settings(imufusion.BiasSettings(sample_rate=rate, stationary_threshold=3.0, stationary_period=3.0))
        g_deg = np.degrees(gyr)
        a_g = acc / 9.81  # Fusion takes g
        q = np.empty((len(gyr), 4))
        for i in range(len(gyr)):
            g = bias.update(g_deg[i])
            if use_mag:
                ahrs.update(g, a_g[i], mag[i])
            else:
                ahrs.update_no_magnetometer(g, a_g[i])
            q[i] = ahrs.get_quaternion()  # (w, x, y, z)
        res.append(quat_mul(Q_NWU_TO_ENU, q))
    return res[0], res[1]


def run_madgwick(gyr, acc, mag, rate):
    from ahrs.filters import Madgwick

    q9 = Madgwick(gyr=gyr, acc=acc, mag=mag, frequency=rate).Q  # (w, x, y, z), NWU (x north, z up)
    q6 = Madgwick(gyr=gyr, acc=acc, frequency=rate).Q
    return quat_mul(Q_NWU_TO_ENU, q9), quat_mul(Q_NWU_TO_ENU, q6)


def frame_check(q9, truth, moving) -> float:
    """Median total error (deg) over the last 5 s before the first scored sample (the sensor rests there):
    small when the frame convention is right, ~90 or ~180 deg when it is not."""
    ok = np.all(np.isfinite(truth), axis=1)
    first = int(np.argmax(moving & ok)) if np.any(moving & ok) else len(truth)
    sel = np.arange(max(0, first - 1429), first)
    sel = sel[ok[sel]]
    if len(sel) == 0:
        return float("nan")
    return float(np.degrees(np.median(errors(q9[sel], truth[sel]).total)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--orientd", help="orientd binary (default $ORIENT_BUILD_DIR/orientd or build/orientd)")
    ap.add_argument("--data", default=str(REPO.parent / "shared" / "datasets" / "broad"))
    ap.add_argument("--cache", default=os.environ.get("ORIENT_CACHE", "/tmp/orient-bench-cache") + "/broad")
    ap.add_argument("--trials", help="comma-separated trial number prefixes (default: all)")
    ap.add_argument("--no-peers", action="store_true", help="Orient only (faster)")
    args = ap.parse_args(argv)

    orientd = find_orientd(args.orientd)
    if not orientd.exists():
        print(f"bench_broad: {orientd} not found; build it first (cmake --build build --target orientd)",
              file=sys.stderr)
        return 2
    if not args.no_peers and (msg := missing_peers("bench_broad")):
        print(msg, file=sys.stderr)
        return 2
    files = sorted(Path(args.data).glob("*.hdf5"))
    if args.trials:
        want = args.trials.split(",")
        files = [f for f in files if any(f.name.startswith(w) for w in want)]
    if not files:
        print(f"bench_broad: no BROAD trials in {args.data}", file=sys.stderr)
        return 2

    import h5py

    print("BROAD benchmark: Laidig, Caruso, Cereatti, Seel, \"BROAD - A Benchmark for Robust Inertial Orientation "
          "Estimation\", Data 6(7):72, 2021, doi:10.3390/data6070072")
    print("RMS errors in degrees over the moving samples (orient.evaluate.score); 9D: total / heading / "
          "inclination, 6D: inclination. One parameter set for all trials, causal filters only.")
    peers = [] if args.no_peers else [("VQF", run_vqf), ("Fusion", run_fusion), ("Madgwick", run_madgwick)]
    names = ["Orient"] + [p[0] for p in peers]
    hdr = f"{'trial':<34}" + "".join(f" | {n:^23}" for n in names)
    print(hdr)
    print(f"{'':<34}" + " | tot9  head9 inc9  inc6 " * len(names))
    table = {n: [] for n in names}
    checks = {n: [] for n in names}
    t_replay = []
    lat = {"Orient": [], "VQF": []}
    for f in files:
        csv = convert(f, Path(args.cache))
        with h5py.File(f, "r") as h:
            gyr, acc, mag = (np.asarray(h[k][()], dtype=float) for k in ("imu_gyr", "imu_acc", "imu_mag"))
            truth = np.asarray(h["opt_quat"][()], dtype=float)
            moving = np.asarray(h["movement"][()]).astype(bool)
            rate = float(np.asarray(h.attrs["sampling_rate"]).reshape(-1)[0])
        q9, dt9 = run_orientd(orientd, csv, "9d")
        q6, dt6 = run_orientd(orientd, csv, "6d")
        t_replay.append((len(gyr), dt9, dt6))
        results = {"Orient": (q9, q6)}
        for n, fn in peers:
            results[n] = fn(gyr, acc, mag, rate)
        if not args.no_peers:
            l9, l6 = (run_orientd(orientd, csv, m, "--latency", str(LATENCY))[0] for m in ("9d", "6d"))
            v9, v6 = run_vqf(gyr, acc, mag, rate, LATENCY)
            for n, (a9, a6) in (("Orient", (l9, l6)), ("VQF", (v9, v6))):
                s9, s6 = score(a9, truth, moving), score(a6, truth, moving)
                lat[n].append((s9.total_deg, s6.inclination_deg))
        row = f"{f.stem[:34]:<34}"
        for n in names:
            a9, a6 = results[n]
            s9, s6 = score(a9, truth, moving), score(a6, truth, moving)
            table[n].append((s9.total_deg, s9.heading_deg, s9.inclination_deg, s6.inclination_deg))
            checks[n].append(frame_check(a9, truth, moving))
            row += " | " + " ".join(f"{v:5.2f}" for v in table[n][-1]) + " "
        print(row, flush=True)
    print("-" * len(hdr))
    means = {n: np.mean(np.array(table[n]), axis=0) for n in names}
    print(f"{'MEAN (' + str(len(files)) + ' trials)':<34}" +
          "".join(" | " + " ".join(f"{v:5.2f}" for v in means[n]) + " " for n in names))
    print("frame check (median total error at rest before the first scored sample, deg; large = wrong frame): " +
          ", ".join(f"{n} {np.nanmax(checks[n]):.1f} max" for n in names))
    o = means["Orient"]
    if "VQF" in means:
        v = means["VQF"]
        r9, r6 = o[0] / v[0], o[3] / v[3]
        print(f"Orient / VQF: 9D total {r9:.3f}, 6D inclination {r6:.3f}   (target <= 0.85 each: "
              f"{'met' if r9 <= 0.85 else 'NOT met'} / {'met' if r6 <= 0.85 else 'NOT met'})")
    else:
        print(f"Orient / VQF reference figures ({VQF_9D_TOTAL} 9D total, {VQF_6D_INCL} 6D inclination): "
              f"9D {o[0] / VQF_9D_TOTAL:.3f}, 6D {o[3] / VQF_6D_INCL:.3f}")
    if lat["Orient"]:
        lo, lv = np.mean(lat["Orient"], axis=0), np.mean(lat["VQF"], axis=0)
        print(f"with the output predicted {1e3 * LATENCY:g} ms ahead (orientd --latency {LATENCY}; the same applied to "
              f"VQF's output): Orient 9D total {lo[0]:.2f}, 6D incl {lo[1]:.2f}; VQF {lv[0]:.2f}, {lv[1]:.2f}; "
              f"Orient+latency / VQF default {lo[0] / means['VQF'][0]:.3f}, {lo[1] / means['VQF'][3]:.3f}; "
              f"at equal latency {lo[0] / lv[0]:.3f}, {lo[1] / lv[1]:.3f}")
    n_tot = sum(t[0] for t in t_replay)
    print(f"orientd --replay wall time (process, parse and print included): "
          f"{1e3 * sum(t[1] for t in t_replay) / len(t_replay):.0f} ms per trial in 9D, "
          f"{1e3 * sum(t[2] for t in t_replay) / len(t_replay):.0f} ms in 6D (mean {n_tot / len(t_replay):.0f} samples)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
