# SPDX-License-Identifier: MIT
"""Speed and memory of Orient's CSV reader (orient.csvio, behind orient.read_trace / read_log), against
pandas.read_csv where pandas is installed, and the peak memory of ``orient eval`` and ``orient plot`` on a long log.
The reader's two paths are measured apart: the C block parser (firmware/app/csvparse.c in liborient_capi, found as
orient.Estimator finds it: $ORIENT_BUILD_DIR, orient/_capi, <checkout>/build) and the numpy path it falls back to
without the library (ORIENT_CSV_C=0); each row names the path that ran. The eval/plot figures use the default one.

    .venv/bin/python bench/bench_csv.py                  # 1 M-row trace; eval/plot on 1 h at 1 kHz (3.6 M rows)
    .venv/bin/python bench/bench_csv.py --rows 200000 --hours 0.1   # quick

Prints figures, asserts nothing (bench/README.md). Each measurement runs in a fresh Python process, so its peak
resident set size (ru_maxrss) is its own; "above baseline" subtracts the peak of a process that only imports numpy
and orient (plus pandas for the pandas row). tracemalloc's peak counts the bytes Python and numpy allocate while
reading (no interpreter, no shared libraries). The files are written once into --dir and reused (delete them to
regenerate). Exit status 0 when every command ran, 1 when one failed.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Optional

import numpy as np

HERE = Path(__file__).resolve().parent
LOG_COLUMNS = ("t", "host_time", "seq", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw", "bias_gx", "bias_gy",
               "bias_gz", "std_incl", "std_heading", "flags", "mode", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my",
               "mz")


def _truth(n: int, rate: float, seed: int):
    """A smooth rotation (about a wandering axis) sampled at rate, with sensor-like noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    ang = 0.5 * np.sin(0.05 * t)[:, None] * np.array([1.0, 0.3, 0.0]) + np.array([0.0, 0.0, 1.0]) * (0.02 * t)[:, None]
    half = np.linalg.norm(ang, axis=1, keepdims=True) / 2
    axis = ang / np.maximum(2 * half, 1e-12)
    q = np.concatenate([np.cos(half), np.sin(half) * axis], axis=1)
    return t, q, rng


def write_trace_file(path: Path, n: int, rate: float = 1000.0) -> None:
    from orient.trace import Trace, write_trace

    t, q, rng = _truth(n, rate, 1)
    mag = rng.normal(size=(n, 3)) * 0.3 + np.array([0.0, 20.0, -45.0])
    mag[np.arange(n) % 10 != 0] = np.nan  # a 100 Hz magnetometer: empty in between
    tr = Trace(t=t, gyr=rng.normal(size=(n, 3)) * 0.01, acc=rng.normal(size=(n, 3)) * 0.05 + [0, 0, 9.81],
               mag=mag, quat=q, moving=np.ones(n, bool), meta={"source": f"bench_csv synthetic, {n} rows"})
    write_trace(path, tr)


def write_log_file(path: Path, n: int, rate: float = 1000.0) -> None:
    """An ``orient log``-shaped CSV (its 26 columns, 9 significant digits) of an estimate 1 deg off the truth."""
    t, q, rng = _truth(n, rate, 1)
    from orient.rotation import quat_from_axis_angle, quat_mul, quat_to_rpy

    err = quat_from_axis_angle(np.array([0.0, 0.0, 1.0]), np.radians(1.0))
    head = ["# source: bench_csv synthetic orient log", "# frame: ENU", ",".join(LOG_COLUMNS)]
    fmt = ",".join(["%r", "%.17g", "%d"] + ["%.9g"] * 12 + ["%d", "%d"] + ["%.9g"] * 9)
    block = 1 << 15
    with open(path, "w", encoding="utf-8", newline="\n") as f:
        f.write("\n".join(head) + "\n")
        for k in range(0, n, block):
            m = min(block, n - k)
            qe = quat_mul(err, q[k:k + m])
            cols = [t[k:k + m, None], 1.7e9 + t[k:k + m, None], np.arange(k, k + m)[:, None], qe, quat_to_rpy(qe),
                    np.full((m, 3), 1e-3), np.full((m, 2), 0.01), np.full((m, 1), 17), np.full((m, 1), 2),
                    rng.normal(size=(m, 3)) * 0.01, rng.normal(size=(m, 3)) * 0.05 + [0, 0, 9.81],
                    rng.normal(size=(m, 3)) + [0, 20, -45]]
            vals = np.concatenate(cols, axis=1)
            f.write("\n".join([fmt] * m) % tuple(vals.ravel().tolist()) + "\n")


CHILD = r"""
import json, resource, sys, time, tracemalloc
what, path, trace = sys.argv[1], sys.argv[2], sys.argv[3]
import numpy as np
import orient.csvio
import orient.trace
if what.startswith("pandas"):
    import pandas as pd
res = {"parser": orient.csvio.backend()}
if what == "baseline" or what == "pandas-baseline":
    pass
else:
    use_tm = what.endswith("-tm")
    what = what.replace("-tm", "")
    if use_tm:
        tracemalloc.start()
    t0, c0 = time.perf_counter(), time.process_time()
    if what == "read_trace":
        n = len(orient.trace.read_trace(path))
    elif what == "read_log":
        n = len(orient.trace.read_log(path))
    elif what == "read_log_tq":
        n = len(orient.trace.read_log(path, columns=()))
    elif what == "pandas":
        n = len(pd.read_csv(path, comment="#"))
    res.update(rows=n, wall=time.perf_counter() - t0, cpu=time.process_time() - c0)
    if use_tm:
        res["tracemalloc_peak"] = tracemalloc.get_traced_memory()[1]
res["maxrss"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps(res))
"""


def child(what: str, path: Path, trace: Path = Path("-"), env: Optional[dict] = None) -> dict:
    r = subprocess.run([sys.executable, "-c", CHILD, what, str(path), str(trace)], capture_output=True, text=True,
                       env=None if env is None else {**os.environ, **env})
    if r.returncode != 0:
        raise RuntimeError(f"{what} {path}: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def command_peak(argv: list) -> tuple:
    """(exit status, wall s, peak RSS bytes) of a command in a child process."""
    import resource

    code = ("import resource, subprocess, sys, time; t0 = time.perf_counter(); rc = subprocess.call(sys.argv[1:]); "
            "print(rc, time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024)")
    del resource
    r = subprocess.run([sys.executable, "-c", code] + argv, capture_output=True, text=True)
    rc, wall, rss = r.stdout.split()[-3:]
    return int(rc), float(wall), int(rss), r.stderr.strip()


def write_in_child(writer, path: Path, n: int) -> None:
    """Write a file in a child process: a peak RSS is inherited across fork and exec on Linux, so writing it here
    would raise every later child's figure to this process's peak."""
    code = (f"import sys; sys.path.insert(0, {str(HERE)!r}); import bench_csv; "
            f"bench_csv.{writer.__name__}(bench_csv.Path({str(path)!r}), {n})")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True)
    print(f"wrote {path} ({path.stat().st_size / 2**20:.0f} MiB) in {time.perf_counter() - t0:.1f} s")


def mib(b: float) -> str:
    return f"{b / 2**20:8.1f} MiB"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rows", type=int, default=1_000_000, help="rows of the trace for the reader figures")
    ap.add_argument("--hours", type=float, default=1.0, help="length of the 1 kHz log for eval/plot (0: skip)")
    ap.add_argument("--dir", default=os.path.join(tempfile.gettempdir(), "orient-bench-csv"),
                    help="where the generated files are kept")
    args = ap.parse_args(argv)
    d = Path(args.dir)
    d.mkdir(parents=True, exist_ok=True)
    failed = False
    trace = d / f"trace_{args.rows}.csv"
    if not trace.exists():
        write_in_child(write_trace_file, trace, args.rows)
    size = trace.stat().st_size
    print(f"machine: {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f} (figures scale with load)")
    print(f"trace: {args.rows} rows x 15 columns, {size / 2**20:.1f} MiB ({size / args.rows:.0f} B/row)")
    b0 = child("baseline", trace)
    base = b0["maxrss"]
    print(f"parser (default): {b0['parser']}")
    try:
        import pandas  # noqa: F401

        have_pandas = True
    except ImportError:
        have_pandas = False
        print("pandas is not installed: no comparison (.venv/bin/pip install pandas, for this benchmark only)")
    rows = [("read_trace", "read_trace", base, None), ("read_trace", "read_trace", base, {"ORIENT_CSV_C": "0"})]
    if have_pandas:
        rows.append(("pandas.read_csv", "pandas", child("pandas-baseline", trace)["maxrss"], None))
    print(f"{'reader':20s} {'rows/s':>12s} {'rows/CPU-s':>12s} {'RSS above baseline':>20s} {'tracemalloc peak':>18s}")
    for label, what, b, env in rows:
        try:
            r = child(what, trace, env=env)
            tm = child(what + "-tm", trace, env=env)
        except RuntimeError as e:
            print(f"{label:20s} failed: {e}")
            failed = True
            continue
        if what != "pandas":
            label = f"{label} [{r['parser'].split(' ')[0]}]"
        rss = r["maxrss"] - b
        print(f"{label:20s} {r['rows'] / r['wall']:12,.0f} {r['rows'] / r['cpu']:12,.0f} "
              f"{mib(rss)} ({rss / size:4.2f}x) {mib(tm['tracemalloc_peak'])} ({tm['tracemalloc_peak'] / size:4.2f}x)")
    if args.hours > 0:
        n = int(round(args.hours * 3600 * 1000))
        log = d / f"log_{n}.csv"
        tr_long = d / f"trace_{n}.csv"
        for p, writer in ((tr_long, write_trace_file), (log, write_log_file)):
            if not p.exists():
                write_in_child(writer, p, n)
        lsize = log.stat().st_size
        print(f"log: {n} rows x {len(LOG_COLUMNS)} columns (orient log), {lsize / 2**20:.1f} MiB; "
              f"trace {tr_long.stat().st_size / 2**20:.1f} MiB")
        for label, what in (("read_log (all)", "read_log"), ("read_log t,q", "read_log_tq")):
            r = child(what, log)
            label = f"{label} [{r['parser'].split(' ')[0]}]"
            print(f"{label:20s} {r['rows'] / r['wall']:12,.0f} rows/s {r['rows'] / r['cpu']:12,.0f} rows/CPU-s "
                  f"RSS above baseline {mib(r['maxrss'] - base)} ({(r['maxrss'] - base) / lsize:4.2f}x the file)")
        orient_cmd = [sys.executable, "-c", "import sys; from orient.cli import main; sys.exit(main())"]
        png = d / "plot.png"
        for label, argv in (("orient eval", orient_cmd + ["eval", str(log), str(tr_long), "--quiet"]),
                            ("orient eval -o", orient_cmd + ["eval", str(log), str(tr_long), "-o",
                                                              str(d / "eval.png"), "--quiet"]),
                            ("orient plot", orient_cmd + ["plot", str(log), "-o", str(png), "--quiet"])):
            rc, wall, rss, err = command_peak(argv)
            ok = "ok" if rc == 0 else f"FAILED (exit {rc}: {err.splitlines()[-1] if err else ''})"
            failed |= rc != 0
            print(f"{label:20s} {wall:7.1f} s, peak RSS {mib(rss)} (whole process) {ok}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
