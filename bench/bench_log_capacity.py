#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Capacity of ``orient log``: can it keep up with a device streaming full frames (ORIENTATION with euler, bias and
std, plus a SAMPLE with gyro, accelerometer and magnetometer, every sensor sample) at RATE, losing nothing, and at
what CPU cost? Target (issue 12): 8 kHz with 0 drops at <= 30 % of one core.

The device is the real ``orientd --imu sim --sim-part icm42688 --realtime`` on a pseudo-terminal (``--feeder
orientd``, the default when $ORIENT_BUILD_DIR/orientd or build/orientd exists), or a Python process writing
pre-encoded frames into a pty at the wall-clock rate (``--feeder python``; it is a separate process, so its
cost is not counted). ``orient log`` runs as its own process; its CPU time (user + system, from wait4) over its
wall time is the CPU figure. Printed: frames/s received, rows written, frames dropped (sequence gaps, and rows
missing from the file compared with what the device sent after the port was open) and CPU %.

    .venv/bin/python bench/bench_log_capacity.py [--rate 8000] [--seconds 5] [--feeder orientd|python]
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def make_trace(path: Path, rate: float, seconds: float) -> int:
    from orient.rotation import quat_conj, quat_from_axis_angle, quat_rotate
    from orient.trace import Trace, write_trace

    n = int(rate * seconds)
    t = np.arange(n) / rate
    axis = np.array([0.4, -0.3, 0.866])
    axis /= np.linalg.norm(axis)
    ang = 0.6 * np.sin(1.5 * t)
    q = quat_from_axis_angle(np.tile(axis, (n, 1)), ang)
    gyr = np.outer(0.9 * np.cos(1.5 * t), axis)
    qi = quat_conj(q)
    acc = quat_rotate(qi, np.tile([0, 0, 9.80665], (n, 1)))
    mag = quat_rotate(qi, np.tile([0.0, 20.0, -40.0], (n, 1)))
    write_trace(str(path), Trace(t, gyr, acc, mag, q, None, {"source": f"bench_log_capacity {rate:g} Hz"}))
    return n


def python_feeder(link: Path, rate: float, seconds: float) -> subprocess.Popen:
    """A child process that opens a pty, links its slave at `link` and writes full frames at `rate` in real time."""
    code = r"""
import os, sys, time, tty
import numpy as np
from orient import protocol as P
link, rate, seconds = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
n = int(rate * seconds)
enc = P.Encoder(0)
frames = []
for i in range(n):
    t = 1_000_000 + int(round(i * 1e6 / rate))
    frames.append(enc.sample(t, (0.01, 0.02, 0.03), (0.1, 0.2, 9.8), (20.0, 1.0, -40.0))
                  + enc.orientation(t, (1.0, 0.0, 0.0, 0.0), euler=(0, 0, 0), bias=(1e-3, 0, 0), std=(0.01, 0.1)))
m, s = os.openpty()
tty.setraw(s)
os.symlink(os.ttyname(s), link)
print("ready", flush=True)
sys.stdin.readline()  # the bench says when the logger has the port open
t0 = time.monotonic()
i = 0
while i < n:
    due = min(n, int((time.monotonic() - t0) * rate) + 1)
    if due > i:
        os.write(m, b"".join(frames[i:due]))
        i = due
    else:
        time.sleep(0.0005)
time.sleep(0.5)
print(n, flush=True)
os.close(m)
"""
    p = subprocess.Popen([sys.executable, "-c", code, str(link), str(rate), str(seconds)], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    return p


def startup_cpu(tmp: Path) -> float:
    """CPU seconds of `orient log` on a one-frame capture: the fixed cost of start-up, imports and exit."""
    from orient import protocol as P

    cap = tmp / "one.bin"
    cap.write_bytes(P.Encoder(0).orientation(1000, (1.0, 0.0, 0.0, 0.0)))
    p = subprocess.Popen([sys.executable, "-m", "orient.cli", "log", "-i", str(cap), "-o", str(tmp / "one.csv"),
                          "-q"], stderr=subprocess.DEVNULL)
    _, _, ru = os.wait4(p.pid, 0)
    return ru.ru_utime + ru.ru_stime


def inprocess_cpu(rate: float, seconds: float = 1.0) -> float:
    """CPU seconds that decoding and formatting `seconds` of full frames at `rate` take in this process (no port,
    no thread, rows to a null sink): the logger's own work, apart from reading and start-up."""
    from orient import log as LG
    from orient import protocol as P

    enc = P.Encoder(0)
    n = int(rate * seconds)
    data = b"".join(enc.orientation(1_000_000 + int(i * 1e6 / rate), (1.0, 0, 0, 0), euler=(0, 0, 0),
                                    bias=(1e-3, 0, 0), std=(0.01, 0.1))
                    + enc.sample(1_000_000 + int(i * 1e6 / rate), (0.01, 0.02, 0.03), (0.1, 0.2, 9.8),
                                 (20.0, 1.0, -40.0)) for i in range(n))

    class Null:
        def write(self, block):
            pass

    dec = P.Decoder()
    lg = LG.Logger(Null(), err=open(os.devnull, "w"))
    step = max(1, len(data) // int(20 * seconds))  # 50 ms batches, as orient log decodes them
    c0 = time.process_time()
    for k in range(0, len(data), step):
        lg.feed(dec.feed_bulk(data[k:k + step]), time.time(), time.monotonic())
    lg.finish()
    return time.process_time() - c0


def wait_path(path: Path, timeout: float, proc=None) -> None:
    end = time.monotonic() + timeout
    while not os.path.lexists(path):
        if proc is not None and proc.poll() is not None:
            raise SystemExit(f"bench: the device process exited early ({proc.returncode})")
        if time.monotonic() > end:
            raise SystemExit(f"bench: no {path} after {timeout:g} s")
        time.sleep(0.005)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rate", type=float, default=8000.0)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--feeder", choices=("orientd", "python"))
    ap.add_argument("--orientd", default=os.path.join(os.environ.get("ORIENT_BUILD_DIR", str(ROOT / "build")),
                                                      "orientd"))
    a = ap.parse_args()
    feeder = a.feeder or ("orientd" if os.path.exists(a.orientd) else "python")
    with tempfile.TemporaryDirectory(prefix="bench_log_") as tmp:
        tmp = Path(tmp)
        link = tmp / "dev.pty"
        out = tmp / "log.csv"
        dev = None
        if feeder == "orientd":
            trace = tmp / "trace.csv"
            n_sent = make_trace(trace, a.rate, a.seconds)
            dev = subprocess.Popen([a.orientd, "--imu", "sim", "--sim-part", "icm42688", "--trace", str(trace),
                                    "--realtime", "--port", "pty", "--pty-link", str(link), "--content", "all",
                                    "--samples", "--mode", "9d", "--stopped"],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            wait_path(link, 20, dev)
        else:
            dev = python_feeder(link, a.rate, a.seconds)
            n_sent = int(a.rate * a.seconds)
        part = Path(str(out) + ".part")
        t0 = time.monotonic()
        log = subprocess.Popen([sys.executable, "-m", "orient.cli", "log", "--port", str(link), "-o", str(out), "-q",
                                "--duration", str(a.seconds + 30)], stderr=subprocess.PIPE, text=True)
        wait_path(part, 20, log)
        t_open = time.monotonic()  # the port is open once the .part file exists
        if feeder == "python":
            dev.stdin.write("go\n")
            dev.stdin.flush()
        else:
            # orientd started --stopped: START now that the logger holds the port. Written straight to the pty
            # (a write takes none of the logger's bytes); the trace's time ran meanwhile, so the rows expected are
            # those whose time is after this moment (below).
            from orient import protocol as P

            fd = os.open(os.path.realpath(link), os.O_WRONLY | os.O_NOCTTY)
            os.write(fd, b"\0" + P.Encoder(seq=1).command(P.CMD_START))
            os.close(fd)
            t_open = time.monotonic()
        _, status, ru = os.wait4(log.pid, 0)
        wall = time.monotonic() - t0
        log.returncode = os.waitstatus_to_exitcode(status)
        err = log.stderr.read()
        dev.wait(timeout=30)
        dev_err = dev.stderr.read().decode(errors="replace") if feeder == "orientd" else ""
        cpu = ru.ru_utime + ru.ru_stime
        from orient.trace import read_trace

        try:
            tr = read_trace(str(out))
            rows = len(tr)
            logged_t = tr.t
        except Exception as e:  # the figure is what matters here; say why the file did not read
            print(f"bench: cannot read the log: {e}", file=sys.stderr)
            rows, logged_t = 0, np.zeros(0)
        if feeder == "orientd":
            # Every sample whose frames left orientd after the port was open must be in the log: orientd says how
            # its timestamps map to CLOCK_MONOTONIC (a frame leaves at or after its sample's time).
            m = re.search(r"CLOCK_MONOTONIC_us = timestamp_us \+ (-?\d+)", dev_err)
            if not m:
                raise SystemExit(f"bench: orientd did not print its clock offset: {dev_err[-500:]}")
            t_trace = np.arange(n_sent) / a.rate
            expected = np.rint(t_trace[t_trace * 1e6 + int(m.group(1)) >= t_open * 1e6] * a.rate).astype(int)
        else:
            expected = np.arange(n_sent)
            logged_t = (logged_t - 1.0)  # the python feeder starts at t = 1 s
        got = set(np.rint(logged_t * a.rate).astype(int).tolist())
        lost = [k for k in expected.tolist() if k not in got]
        missing = len(lost)
        if lost:
            runs = np.split(np.asarray(lost), np.flatnonzero(np.diff(lost) != 1) + 1)
            print("  missing rows at trace t (s): " + ", ".join(
                f"{r[0] / a.rate:.4f}" + (f"..{r[-1] / a.rate:.4f}" if len(r) > 1 else "") for r in runs[:8])
                + (" ..." if len(runs) > 8 else "") + f" (expected from t {expected[0] / a.rate:.4f})")
        m = re.search(r"dropped (\d+)", err)
        seq_dropped = int(m.group(1)) if m else -1
        print(f"feeder {feeder}, rate {a.rate:g} Hz, {a.seconds:g} s, full frames (ORIENTATION euler+bias+std "
              f"and SAMPLE gyro+acc+mag: 2 frames per sample)")
        last = err.strip().splitlines()[-1] if err.strip() else ""
        print(f"  orient log exit {log.returncode}; {last}")
        stream_s = max(1e-9, wall - (t_open - t0))
        print(f"  frames/s logged: {2 * rows / stream_s:.0f} over the {stream_s:.2f} s from start to the logger's end "
              f"(the device sends {2 * a.rate:.0f}); rows {rows}; "
              f"sent after the port was open {len(expected)}, missing from the log {missing}; "
              f"sequence gaps (dropped frames) {seq_dropped}")
        print(f"  CPU of orient log: {cpu:.2f} s user+sys over {wall:.2f} s = {100 * cpu / wall:.1f} % of one core "
              f"(start-up, imports and exit included)")
        base = startup_cpu(tmp)
        print(f"  of which start-up and exit (orient log of a 1-frame file): {base:.2f} s; the rest over the "
              f"{a.seconds:g} s of streaming: {100 * max(0.0, cpu - base) / a.seconds:.1f} % of one core")
        work = min(inprocess_cpu(a.rate) for _ in range(3))
        print(f"  decoding and formatting alone (in this process, best of 3): {100 * work:.1f} % of one core per "
              f"second of stream")
        return 0 if missing == 0 and seq_dropped == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
