#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Benchmark 3 (issue 4): strapdown integration accuracy of `orientd --replay --mode gyro`.

Noise-free simulated motion (imusim, `noise_free=True`) for 60 s at 50, 100, 200 and 400 Hz: constant body rates up
to 2000 deg/s, classic coning, and random smooth motion. Each trace is replayed with the three integrators
(`--integrator euler|exp|exp-coning`) and scored against the exact truth: the final and the maximum angle between
estimate and truth, in degrees.

Gyro samples. What a gyro sample stands for decides which integrator is exact, so two kinds are used:
  * interval mean: the body rate averaged over the sample interval, (1/dt) * integral of w(t) over (t_k-1, t_k],
    which is what a MEMS gyro's decimation filter reports. Computed here by 8-point Gauss-Legendre quadrature of the
    simulator's closed-form body rate (Motion.body_rate), exact to double rounding for these smooth motions. The
    coning correction (Savage's two-sample algorithm) is meant for exactly these samples.
  * equivalent rate: imusim's default `gyro_model="average"`, the constant rate that carries one truth sample onto
    the next, log(q_k-1^-1 q_k)/dt. The exponential map integrates these exactly, for any motion, so its error is
    float rounding only; this is the check that the exp map is exact.
For a constant rate both kinds are the same number.

Float rounding bound: the core runs in float (eps = 1.19e-7); each step rounds the increment and the product at
about eps, so after N steps the error is at most about N*eps rad if every rounding adds up (it usually grows like
sqrt(N)*eps). The table prints err / (N*eps) for the exp map on equivalent-rate samples: <= 1 is "exact to float".

Usage: bench/bench_integration.py [--orientd PATH] [--duration S] [--rates 50,100,200,400]
(default orientd: $ORIENT_BUILD_DIR/orientd, else build/orientd)
"""
from __future__ import annotations

import argparse
import io
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
F32_EPS = float(np.finfo(np.float32).eps)
INTEGRATORS = ("euler", "exp", "exp-coning")

try:
    from imusim.generate import generate
    from imusim.motion import make_scenario
    from orient.rotation import quat_angle_between
    from orient.trace import Trace, write_trace
except ImportError as e:  # pragma: no cover - a setup problem, said plainly
    sys.exit(f"bench_integration: {e}; install the packages: .venv/bin/pip install -e host -e sim")

# (label, imusim scenario, params). Constant rates about a skew axis, so no axis is special.
SCENARIOS = [
    ("const 10 dps", "constant_rate", dict(dps=10.0, ax=1.0, ay=2.0, az=3.0)),
    ("const 100 dps", "constant_rate", dict(dps=100.0, ax=1.0, ay=2.0, az=3.0)),
    ("const 500 dps", "constant_rate", dict(dps=500.0, ax=1.0, ay=2.0, az=3.0)),
    ("const 2000 dps", "constant_rate", dict(dps=2000.0, ax=1.0, ay=2.0, az=3.0)),
    ("coning 10deg 2Hz", "coning", dict(cone_deg=10.0, freq_hz=2.0)),
    ("random 500 dps", "random", dict(max_dps=500.0)),
]

# Gauss-Legendre nodes/weights on [-1, 1] (8 points: exact for polynomials of degree 15).
GL_X, GL_W = np.polynomial.legendre.leggauss(8)


def interval_mean_rates(motion, t: np.ndarray, dt_first: float) -> np.ndarray:
    """(1/dt) * integral of the body rate over (t_k-1, t_k]; the first interval is [t_0 - dt_first, t_0]."""
    t_prev = np.concatenate([[t[0] - dt_first], t[:-1]])
    mid, half = 0.5 * (t + t_prev), 0.5 * (t - t_prev)
    nodes = mid[:, None] + half[:, None] * GL_X[None, :]
    w = motion.body_rate(nodes.reshape(-1)).reshape(len(t), len(GL_X), 3)
    return 0.5 * np.einsum("j,kjd->kd", GL_W, w)


def replay(orientd: Path, trace_path: Path, integrator: str) -> np.ndarray:
    proc = subprocess.run([str(orientd), "--replay", str(trace_path), "--mode", "gyro", "--integrator", integrator],
                          capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise RuntimeError(f"orientd --replay {trace_path.name} --integrator {integrator}: exit {proc.returncode}: "
                           f"{proc.stderr.strip()}")
    data = np.loadtxt(io.StringIO(proc.stdout), delimiter=",", skiprows=1, usecols=(1, 2, 3, 4), ndmin=2)
    return data


def errors_deg(q_est: np.ndarray, q_true: np.ndarray):
    e = quat_angle_between(q_est, q_true)
    return math.degrees(float(e[-1])), math.degrees(float(np.max(e))), float(np.max(e))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    default = Path(os.environ.get("ORIENT_BUILD_DIR", REPO / "build")) / "orientd"
    ap.add_argument("--orientd", type=Path, default=default)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--rates", default="50,100,200,400")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    if not os.access(args.orientd, os.X_OK):
        print(f"bench_integration: orientd not found at {args.orientd} (build first, or --orientd PATH)",
              file=sys.stderr)
        return 2
    rates = [float(r) for r in args.rates.split(",")]
    t0 = time.time()
    rows = []  # (label, rate, kind, {integrator: (final, max, max_rad)}, steps)
    with tempfile.TemporaryDirectory(prefix="orient-integ-") as tmp:
        for label, scen, params in SCENARIOS:
            for rate in rates:
                rng = np.random.default_rng(args.seed)
                motion = make_scenario(scen, args.duration, rng, **params)
                tr = generate(motion, rate_hz=rate, duration_s=args.duration, seed=args.seed, noise_free=True)
                kinds = [("equiv", tr.gyr)]
                if scen != "constant_rate":
                    kinds.insert(0, ("mean", interval_mean_rates(motion, tr.t, 1.0 / rate)))
                for kind, gyr in kinds:
                    path = Path(tmp) / f"{scen}_{int(rate)}_{kind}.csv"
                    write_trace(path, Trace(t=tr.t, gyr=gyr, acc=tr.acc, mag=None, quat=tr.quat, meta=tr.meta),
                                exact=True, source=f"bench_integration {label} {kind}")
                    res = {}
                    for integ in INTEGRATORS:
                        q = replay(args.orientd, path, integ)
                        if q.shape[0] != len(tr):
                            raise RuntimeError(f"{path.name}: {q.shape[0]} output rows for {len(tr)} samples")
                        res[integ] = errors_deg(q, tr.quat)
                    rows.append((label, rate, kind, res, len(tr) - 1))

    print(f"Integration error, --mode gyro, noise-free imusim motion, {args.duration:g} s "
          f"(orientd {args.orientd}; {time.time() - t0:.0f} s)")
    print("Gyro samples: mean = interval-average rate (what a decimating MEMS gyro reports); "
          "equiv = imusim's equivalent constant rate (exp map exact).")
    hdr = f"{'motion':<17} {'Hz':>4} {'gyro':<5}" + "".join(f" {i + ' final':>15} {i + ' max':>13}" for i in INTEGRATORS)
    print(hdr + f" {'exp max/(N eps)':>16}")
    for label, rate, kind, res, n in rows:
        line = f"{label:<17} {rate:>4.0f} {kind:<5}"
        for integ in INTEGRATORS:
            fin, mx, _ = res[integ]
            line += f" {fin:>15.3g} {mx:>13.3g}"
        # The rounding ratio only means something where the exp map is exact in exact arithmetic.
        line += f" {res['exp'][2] / (n * F32_EPS):>16.3g}" if kind == "equiv" else f" {'-':>16}"
        print(line)
    print("(errors in degrees; N = steps; exp max/(N eps) <= 1 means exact to float rounding)")

    # How the error scales with the sample rate: slope of log(max error) over log(rate), per integrator.
    print("\nScaling of the max error with the sample rate (fit err ~ rate^p over the rates above):")
    for label, _, _ in SCENARIOS:
        for kind in ("mean", "equiv"):
            sel = [r for r in rows if r[0] == label and r[2] == kind]
            if len(sel) < 2:
                continue
            x = np.log([r[1] for r in sel])
            parts = []
            for integ in INTEGRATORS:
                y = np.array([r[3][integ][2] for r in sel])
                steps = np.array([r[4] for r in sel], dtype=float)
                if np.all(y <= steps * F32_EPS):
                    parts.append(f"{integ} at float rounding")  # no truncation error left to fit
                elif np.all(y > 0):
                    parts.append(f"{integ} p={np.polyfit(x, np.log(y), 1)[0]:+.2f}")
            print(f"  {label:<17} {kind:<5} " + ", ".join(parts))
    print("(p = -2: the error falls 4x per doubling of the rate; 'at float rounding': every error <= N eps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
