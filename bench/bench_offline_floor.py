# SPDX-License-Identifier: MIT
"""BROAD's 6D floor for the offline estimate (issue 13): how much of offline Orient's and ``vqf.offlineVQF``'s 6D
inclination error on the twelve BROAD trials is the recording's own lag and tilt against its optical truth.

Per trial, for scoring only (nothing of it is in the estimator): the estimate shifted in time by the best constant
lag (-4..4 samples in quarter samples, slerped), then the best constant body-side rotation and world-side tilt
(5 parameters, Powell). Prints per trial and the means, plain / lag-aligned / lag+tilt-aligned, and the ratios.

    .venv/bin/python bench/bench_offline_floor.py [--orientd build/orientd]

Needs ../shared/datasets/broad, scipy and vqf (bench/requirements.txt). BROAD traces are converted into the
bench_families cache (/tmp/orient-bench-cache/broad) when missing.
"""
from __future__ import annotations

import argparse
import io
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--orientd", type=Path, default=ROOT / "build" / "orientd")
    ap.add_argument("--cache", type=Path, default=Path("/tmp/orient-bench-cache"))
    args = ap.parse_args(argv)
    try:
        import vqf
        from scipy.optimize import minimize
        from scipy.spatial.transform import Rotation as R, Slerp
    except ImportError as e:
        print(f"bench_offline_floor: {e} (pip install -r bench/requirements.txt scipy)", file=sys.stderr)
        return 2
    import bench_families as bf
    from orient.evaluate import errors
    from orient.trace import read_trace

    if not args.orientd.exists():
        print(f"bench_offline_floor: {args.orientd} is not built", file=sys.stderr)
        return 2
    trials = bf.list_trials(["broad"], args.cache, 1, False)
    if not trials:
        print(f"bench_offline_floor: no BROAD trials under {bf.DATA / 'broad'}", file=sys.stderr)
        return 2

    def to_r(q):
        return R.from_quat(np.column_stack([q[:, 1:4], q[:, 0]]))

    def to_q(r):
        x = r.as_quat()
        return np.column_stack([x[:, 3], x[:, :3]])

    def incl(q, tq, m):
        return float(np.sqrt(np.mean(np.degrees(errors(q[m], tq[m]).inclination) ** 2)))

    rows = []
    for trial in trials:
        bf.prepare(trial, args.cache)
        tr = read_trace(trial.path)
        m = tr.moving.astype(bool) & np.all(np.isfinite(tr.quat), axis=1)
        out = subprocess.run([str(args.orientd), "--replay", str(trial.path), "--mode", "6d", "--offline"],
                             capture_output=True, text=True, check=True).stdout
        qo = np.loadtxt(io.StringIO(out), delimiter=",", skiprows=1, usecols=(1, 2, 3, 4))
        ts = float(np.median(np.diff(tr.t)))
        qv = vqf.offlineVQF(np.ascontiguousarray(tr.gyr), np.ascontiguousarray(tr.acc), None, ts)["quat6D"]
        res = [trial.name[:30]]
        for q in (qo, qv):
            base = incl(q, tr.quat, m)
            sl = Slerp(tr.t, to_r(q))
            best = (base, 0.0)
            for lag in np.arange(-4, 4.01, 0.25) * ts:
                e = incl(to_q(sl(np.clip(tr.t + lag, tr.t[0], tr.t[-1]))), tr.quat, m)
                if e < best[0]:
                    best = (e, lag)
            rl = sl(np.clip(tr.t + best[1], tr.t[0], tr.t[-1]))

            def cost(p):
                c, w = R.from_rotvec(p[:3]), R.from_rotvec([p[3], p[4], 0.0])
                return incl(to_q(w * rl * c), tr.quat, m)

            r = minimize(cost, np.zeros(5), method="Powell", options={"xtol": 1e-5, "ftol": 1e-5, "maxfev": 3000})
            res += [base, best[1] * 1e3, best[0], float(r.fun)]
        rows.append(res)
        print("%-30s  orient %.3f lag %+5.1f ms %.3f +tilt %.3f | vqf %.3f lag %+5.1f ms %.3f +tilt %.3f"
              % tuple(res), flush=True)
    a = np.array([r[1:] for r in rows], dtype=float).mean(0)
    print("mean  orient %.3f -> lag %.3f -> lag+tilt %.3f | vqf offline %.3f -> %.3f -> %.3f"
          % (a[0], a[2], a[3], a[4], a[6], a[7]))
    print("ratio orient/vqf offline: plain %.3f, lag-aligned %.3f, lag+tilt-aligned %.3f"
          % (a[0] / a[4], a[2] / a[6], a[3] / a[7]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
