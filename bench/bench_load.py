#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Load benchmark (issue 7, "Load"): ``orientd --imu sim`` streams 1 kHz orientation frames in real time into a
pseudo-terminal while the host tool ``orient log`` records them through pyserial, for ``--duration`` seconds
(600 = the issue's 10 minutes; default 60). Prints figures and asserts nothing (a benchmark, not a test):

- frames sent vs logged, and dropped frames two ways: sequence gaps counted by the host decoder (its summary
  line) and holes in the device's 1 ms timestamp grid (the simulated IMU samples on an exact grid, so every missing
  row is a lost frame); target zero;
- latency = host receive time - the frame's device timestamp, as a distribution (min/median/p99/p99.9/max, ms);
- RSS of both processes sampled from /proc/PID/status every ``--sample-every`` s (start, max, end, and the slope
  over the second half of the run: bounded means it does not grow), and their CPU load (user+system from
  /proc/PID/stat over the streaming window, % of one core).

How it is wired (so that nothing is lost before the host is ready): orientd starts ``--stopped``; ``orient log``
opens the pty (pyserial's open flushes what was queued); once its ``FILE.part`` exists the benchmark writes one
START command frame to the pty slave (writing does not consume what the logger reads), and streaming begins.
orientd ends when the trace ends (final STATUS and a "trace ... ended" TEXT frame, then it closes the pty after
the reader drained it); ``orient log`` then ends on "the port went away" and renames its file.

Clocks, measured rather than assumed: with ``--imu sim`` orientd stamps each frame with the simulated sample time
(the trace's t), paced against CLOCK_MONOTONIC; at start it says the mapping in a TEXT frame ("timestamps: trace
time; CLOCK_MONOTONIC_us = timestamp_us + OFFSET", which ``orient log`` prints as "device: ..."). ``orient log``
writes ``host_time`` from time.time() (the epoch), not time.monotonic(), so the benchmark takes time.time() -
time.monotonic() at START (and again at the end, to show it did not move: NTP slew would bend the figures) and
reports the absolute latency: CLOCK_MONOTONIC receive time minus CLOCK_MONOTONIC sample time (time.monotonic() is
CLOCK_MONOTONIC on Linux). Where orientd does not print the mapping, the figures fall back to latency above the
fastest frame of the run (offset = min(host_time - t)), and the table says which it shows. Either way the host's
receive time is when ``orient log`` got the bytes from read(), for every frame completed by that read.

Usage: .venv/bin/python bench/bench_load.py [--duration 600] [--rate 1000] [--content all] [--mode 9d]
           [--samples] [--sample-every 2] [--json FILE] [--keep DIR] [--orientd PATH]
orientd: --orientd, else $ORIENT_BUILD_DIR/orientd, else build/orientd. Needs the host and sim packages
(pip install -e host -e sim, as scripts/setup.sh does).
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CLK_TCK = os.sysconf("SC_CLK_TCK")


def find_orientd(arg):
    cands = [arg] if arg else [os.path.join(os.environ["ORIENT_BUILD_DIR"], "orientd")] \
        if os.environ.get("ORIENT_BUILD_DIR") else [str(ROOT / "build" / "orientd")]
    for c in cands:
        if c and os.access(c, os.X_OK):
            return c
    sys.exit(f"bench_load: orientd not found at {cands[0]} (build it, or pass --orientd / set ORIENT_BUILD_DIR)")


def proc_rss_kib(pid):
    """VmRSS of pid in KiB, or None once it has exited."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def proc_cpu_s(pid):
    """utime+stime of pid in s (fields 14, 15 of /proc/PID/stat, after the ')' of the command name)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            rest = f.read().rsplit(")", 1)[1].split()
        return (int(rest[11]) + int(rest[12])) / CLK_TCK
    except (OSError, IndexError, ValueError):
        return None


def rss_summary(samples):
    """samples: [(t, kib)] -> start/max/end KiB and the slope (KiB/min) of a line fitted over the second half."""
    if not samples:
        return None
    t = np.array([s[0] for s in samples], float)
    v = np.array([s[1] for s in samples], float)
    half = t >= t[0] + (t[-1] - t[0]) / 2
    slope = float(np.polyfit(t[half], v[half], 1)[0] * 60.0) if half.sum() >= 3 and np.ptp(t[half]) > 0 else None
    return {"start_kib": int(v[0]), "max_kib": int(v.max()), "end_kib": int(v[-1]),
            "slope_second_half_kib_per_min": slope, "samples": len(v)}


def read_log(path):
    """t, host_time, seq columns of an orient log (its header row names them)."""
    with open(path, encoding="utf-8") as f:
        lines = [ln for ln in f if not ln.startswith("#")]
    if not lines:
        return np.zeros(0), np.zeros(0), np.zeros(0, np.int64)
    header = lines[0].strip().split(",")
    it, ih, iseq = header.index("t"), header.index("host_time"), header.index("seq")
    rows = [ln.split(",", max(it, ih, iseq) + 1) for ln in lines[1:] if ln.strip()]
    t = np.array([float(r[it]) for r in rows])
    h = np.array([float(r[ih]) for r in rows])
    s = np.array([int(r[iseq]) for r in rows], np.int64)
    return t, h, s


def wait_for(cond, timeout, what, procs=()):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        for name, p, errf in procs:
            if p.poll() is not None:
                sys.exit(f"bench_load: {name} exited ({p.returncode}) while waiting for {what}:\n"
                         + Path(errf).read_text(errors="replace")[-2000:])
        time.sleep(0.01)
    sys.exit(f"bench_load: timed out after {timeout:g} s waiting for {what}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of streaming (default 60; 600 = issue 7)")
    ap.add_argument("--rate", type=float, default=1000.0, help="sensor = output rate in Hz (default 1000)")
    ap.add_argument("--content", default="all", help="orientd --content (default all: 70-byte frames)")
    ap.add_argument("--mode", default="9d", choices=("gyro", "6d", "9d"))
    ap.add_argument("--samples", action="store_true", help="also stream SAMPLE frames (orientd --samples)")
    ap.add_argument("--sample-every", type=float, default=2.0, help="RSS/CPU sampling period in s (default 2)")
    ap.add_argument("--json", help="write the summary here")
    ap.add_argument("--keep", help="keep the trace, the log and both stderr files in this folder")
    ap.add_argument("--orientd", help="orientd binary (default $ORIENT_BUILD_DIR/orientd or build/orientd)")
    args = ap.parse_args(argv)
    if not (args.duration > 0 and args.rate > 0 and args.sample_every > 0):
        ap.error("--duration, --rate and --sample-every must be positive")
    orientd = find_orientd(args.orientd)
    py = sys.executable
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="orient-bench-load."))
    work.mkdir(parents=True, exist_ok=True)
    procs = []
    try:
        return run(args, orientd, py, work, procs)
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)


def run(args, orientd, py, work, procs):
    from orient import protocol as P

    # 1. A trace at the rate, a little longer than the window: ~1 s of it passes before START.
    lead = 1.5
    trace = work / "trace.csv"
    t0 = time.monotonic()
    subprocess.run([py, "-m", "imusim.cli", "generate", "random", "--rate", f"{args.rate:g}", "--duration",
                    f"{args.duration + lead:g}", "--seed", "7", "-o", str(trace)], check=True,
                   stderr=subprocess.DEVNULL)
    gen_s = time.monotonic() - t0
    nrows = sum(1 for ln in open(trace) if ln[:1].isdigit())

    # 2. orientd, stopped until the logger is ready.
    link = work / "pty"
    d_err = work / "orientd.err"
    cmd = [orientd, "--imu", "sim", "--trace", str(trace), "--realtime", "--port", "pty", "--pty-link", str(link),
           "--content", args.content, "--mode", args.mode, "--stopped"]
    if args.samples:
        cmd.append("--samples")
    dproc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=open(d_err, "w"))
    procs.append(dproc)
    wait_for(link.is_symlink, 20, "orientd's pty link", [("orientd", dproc, d_err)])
    slave = os.path.realpath(link)

    # 3. orient log on the pty through pyserial (the real command, in its own process).
    log = work / "log.csv"
    l_err = work / "log.err"
    lproc = subprocess.Popen([py, "-m", "orient.cli", "log", "--port", slave, "-o", str(log),
                              "--duration", f"{args.duration + 60:g}"],
                             stdout=subprocess.DEVNULL, stderr=open(l_err, "w"))
    procs.append(lproc)
    wait_for(lambda: Path(str(log) + ".part").exists(), 60, "orient log to open the port",
             [("orient log", lproc, l_err), ("orientd", dproc, d_err)])
    clock_pair0 = (time.time(), time.monotonic())

    # 4. START: one command frame written to the slave (orientd reads it on the master side).
    fd = os.open(slave, os.O_WRONLY | os.O_NOCTTY)
    os.write(fd, b"\0" + P.Encoder(seq=1).command(P.CMD_START))
    os.close(fd)
    start_wall = time.monotonic()
    cpu0 = {"orientd": proc_cpu_s(dproc.pid), "orient log": proc_cpu_s(lproc.pid)}
    rss = {"orientd": [], "orient log": []}
    cpu_last = dict(cpu0)
    last_wall = start_wall

    # 5. Sample RSS/CPU until the logger ends (orientd ends first, at the trace's end).
    limit = start_wall + args.duration + 90
    next_sample = start_wall
    while lproc.poll() is None:
        now = time.monotonic()
        if now > limit:
            print("bench_load: orient log did not end 90 s after the trace should have; stopping it", file=sys.stderr)
            lproc.terminate()
            break
        if now >= next_sample:
            next_sample += args.sample_every
            for name, p in (("orientd", dproc), ("orient log", lproc)):
                r, c = proc_rss_kib(p.pid), proc_cpu_s(p.pid)
                if r is not None and c is not None and p.poll() is None:
                    rss[name].append((now - start_wall, r))
                    cpu_last[name] = c
        if dproc.poll() is None:
            last_wall = now
        time.sleep(min(0.05, max(0.0, next_sample - time.monotonic())))
    lproc.wait(30)
    dproc.wait(30)
    clock_pair1 = (time.time(), time.monotonic())
    stream_wall = last_wall - start_wall

    # 6. What the host logged.
    t, host, seq = read_log(log)
    l_text = l_err.read_text(errors="replace")
    d_text = d_err.read_text(errors="replace")
    summary_line = next((ln for ln in l_text.splitlines() if ln.startswith("orient log:")), "")
    m = re.search(r"\((\d+) frames, dropped (\d+), CRC errors (\d+), other bad frames (\d+), garbage (\d+) B\)",
                  summary_line)
    frames_ok, seq_dropped, crc, other, garbage = (int(x) for x in m.groups()) if m else (None,) * 5
    ended_seen = re.search(r"^device: trace .* ended", l_text, re.M) is not None
    # orientd (where it has it) says how its trace-time stamps map to CLOCK_MONOTONIC, in a TEXT frame.
    mo = re.search(r"CLOCK_MONOTONIC_us = timestamp_us \+ (-?\d+)", l_text + d_text)
    mono_offset_us = int(mo.group(1)) if mo else None
    epoch_minus_mono = clock_pair0[0] - clock_pair0[1]
    dt = 1.0 / args.rate
    if len(t) >= 2:
        steps = np.rint(np.diff(t) / dt).astype(np.int64)
        grid_holes = int(np.sum(np.maximum(steps - 1, 0)))
        sent_window = int(np.rint((t[-1] - t[0]) / dt)) + 1
        lat = host - t
        rel_ms = (lat - lat.min()) * 1e3
        q = np.percentile(rel_ms, [50, 99, 99.9])
        latency = {"min_ms": 0.0, "median_ms": float(q[0]), "p99_ms": float(q[1]), "p999_ms": float(q[2]),
                   "max_ms": float(rel_ms.max()), "mean_ms": float(rel_ms.mean()),
                   "over_10ms": int(np.sum(rel_ms > 10)), "over_100ms": int(np.sum(rel_ms > 100)),
                   "reference": "latency above the fastest frame of the run (offset = min(host_time - t))"}
        if mono_offset_us is not None:
            # Absolute: host receive time on CLOCK_MONOTONIC (host_time is the epoch: less the epoch-monotonic
            # offset measured at START) minus the frame's time on CLOCK_MONOTONIC (timestamp + orientd's offset).
            abs_ms = ((host - epoch_minus_mono) - (t + mono_offset_us * 1e-6)) * 1e3
            qa = np.percentile(abs_ms, [50, 99, 99.9])
            latency.update({"reference": "absolute: CLOCK_MONOTONIC receive minus CLOCK_MONOTONIC sample time",
                            "min_ms": float(abs_ms.min()), "median_ms": float(qa[0]), "p99_ms": float(qa[1]),
                            "p999_ms": float(qa[2]), "max_ms": float(abs_ms.max()), "mean_ms": float(abs_ms.mean()),
                            "over_10ms": int(np.sum(abs_ms > 10)), "over_100ms": int(np.sum(abs_ms > 100)),
                            "above_fastest_median_ms": float(q[0]), "above_fastest_max_ms": float(rel_ms.max())})
            rel_ms = abs_ms
        # Per minute of the run (p99, max): a tail that sits in a few minutes is other load on the machine.
        minute = ((t - t[0]) // 60).astype(int)
        latency["by_minute_p99_max_ms"] = [[int(k), float(np.percentile(rel_ms[minute == k], 99)),
                                            float(rel_ms[minute == k].max())] for k in np.unique(minute)]
        seq_steps = np.diff(seq) % 65536
    else:
        grid_holes, sent_window, latency, seq_steps = None, None, None, np.zeros(0)
    drift_us = ((clock_pair1[0] - clock_pair1[1]) - (clock_pair0[0] - clock_pair0[1])) * 1e6
    cpu = {}
    for name, p in (("orientd", dproc), ("orient log", lproc)):
        if cpu0[name] is not None and stream_wall > 0:
            cpu[name] = 100.0 * (cpu_last[name] - cpu0[name]) / max(
                1e-9, (rss[name][-1][0] if rss[name] else stream_wall))
    res = {
        "config": {"duration_s": args.duration, "rate_hz": args.rate, "content": args.content, "mode": args.mode,
                   "samples": args.samples, "orientd": orientd, "trace_rows": nrows, "trace_generation_s": gen_s},
        "machine": {"cpus": os.cpu_count(), "loadavg": os.getloadavg()},
        "exit": {"orientd": dproc.returncode, "orient_log": lproc.returncode},
        "stream_wall_s": stream_wall,
        "stream_device_s": float(t[-1] - t[0]) if len(t) >= 2 else None,
        "first_logged_seq": int(seq[0]) if len(seq) else None,
        "frames": {"sent_in_window": sent_window, "logged_rows": int(len(t)), "host_frames_ok": frames_ok,
                   "dropped_seq_gaps": seq_dropped, "dropped_timestamp_holes": grid_holes,
                   "crc_errors": crc, "other_bad_frames": other, "garbage_bytes": garbage,
                   "end_of_trace_text_received": ended_seen,
                   "seq_steps_between_rows": {str(k): int(v) for k, v in
                                              zip(*np.unique(seq_steps, return_counts=True))}},
        "latency": latency,
        "clock_epoch_minus_monotonic_change_us": drift_us,
        "rss": {k: rss_summary(v) for k, v in rss.items()},
        "rss_samples": {k: v for k, v in rss.items()},
        "cpu_percent_of_one_core": cpu,
        "host_summary_line": summary_line,
        "orientd_stderr_tail": d_text.strip().splitlines()[-3:],
    }
    print_table(res)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
        print(f"bench_load: wrote {args.json}")
    return 0


def print_table(r):
    c, fr, lat = r["config"], r["frames"], r["latency"]
    print(f"orientd --imu sim --realtime -> pty -> orient log (pyserial): {c['rate_hz']:g} Hz, content "
          f"{c['content']}, mode {c['mode']}{', samples' if c['samples'] else ''}; "
          f"{r['stream_device_s'] or 0:.1f} s streamed; {r['machine']['cpus']} CPUs shared, load average at the end "
          f"{r['machine']['loadavg'][0]:.2f}")
    print(f"  exit codes: orientd {r['exit']['orientd']}, orient log {r['exit']['orient_log']}; "
          f"end-of-trace TEXT received: {'yes' if fr['end_of_trace_text_received'] else 'NO'}")
    print(f"  {'frames sent (timestamp grid, first..last logged)':<52} {fr['sent_in_window']}")
    print(f"  {'rows logged':<52} {fr['logged_rows']}  (first seq {r['first_logged_seq']})")
    print(f"  {'dropped: host decoder sequence gaps':<52} {fr['dropped_seq_gaps']}")
    print(f"  {'dropped: holes in the device timestamp grid':<52} {fr['dropped_timestamp_holes']}")
    print(f"  {'CRC errors / other bad frames / garbage bytes':<52} {fr['crc_errors']} / {fr['other_bad_frames']} "
          f"/ {fr['garbage_bytes']}")
    if lat:
        what = ("latency (CLOCK_MONOTONIC receive - sample time)" if lat["reference"].startswith("absolute")
                else "latency above the fastest frame")
        print(f"  {what}, ms: min {lat['min_ms']:.3f}  median {lat['median_ms']:.3f}  p99 {lat['p99_ms']:.3f}  "
              f"p99.9 {lat['p999_ms']:.3f}  max {lat['max_ms']:.3f}  (>10 ms: {lat['over_10ms']}, "
              f">100 ms: {lat['over_100ms']})")
    if lat and len(lat["by_minute_p99_max_ms"]) > 1:
        print("  per minute, p99/max ms: " + "  ".join(f"{k}: {p:.1f}/{m:.1f}" for k, p, m in
                                                       lat["by_minute_p99_max_ms"]))
    print(f"  time.time() - time.monotonic() moved by {r['clock_epoch_minus_monotonic_change_us']:.1f} µs "
          f"during the run")
    print(f"  {'process':<12} {'RSS start':>10} {'max':>10} {'end':>10} {'slope 2nd half':>16} {'CPU':>8}")
    for name in ("orientd", "orient log"):
        s = r["rss"][name]
        cpu = r["cpu_percent_of_one_core"].get(name)
        if s:
            slope = s["slope_second_half_kib_per_min"]
            print(f"  {name:<12} {s['start_kib']:>7} KiB {s['max_kib']:>6} KiB {s['end_kib']:>6} KiB "
                  f"{'n/a' if slope is None else f'{slope:+.1f} KiB/min':>16} "
                  f"{'n/a' if cpu is None else f'{cpu:.1f} %':>8}")
    print(f"  (orientd's RSS holds the whole trace, {c['trace_rows']} rows, loaded at start; CPU in % of one core, "
          f"user+system)")


if __name__ == "__main__":
    sys.exit(main())
