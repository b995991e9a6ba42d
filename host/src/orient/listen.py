# SPDX-License-Identifier: MIT
"""``orient listen``: show decoded orientation live, with a status line.

On a terminal, one line is refreshed ten times a second (quaternion, roll/pitch/yaw in degrees, frame rate, dropped
frames, CRC errors, garbage bytes). Piped, every ORIENTATION frame is one CSV line on stdout
(``t,seq,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg``) and the status line goes to stderr once a second.
A frame whose quaternion is not a unit quaternion (NaN, inf, zero) is printed with empty quaternion and angle
fields, never with made-up angles, and counted. Exit codes: orient.link EXIT_* (docs/HOST.md).
"""
from __future__ import annotations

import math
import sys
import time
from typing import Optional

import numpy as np

from orient import link as L
from orient.link import EndOfStream, Link
from orient.protocol import Orientation, Text
from orient.session import Session


def _q_ok(q) -> bool:
    return all(math.isfinite(x) for x in q) and abs(math.sqrt(sum(x * x for x in q)) - 1.0) <= 1e-3


def _rpy_deg(m: Orientation) -> tuple:
    if m.euler is not None:
        rpy = m.euler
    else:
        from orient.rotation import quat_to_rpy

        rpy = quat_to_rpy(np.asarray(m.q, dtype=float))
    return tuple(math.degrees(float(a)) for a in rpy)


def run_listen(link: Link, duration: Optional[float] = None, count: Optional[int] = None, out=None,
               err=None, tty: Optional[bool] = None) -> int:
    out = out or sys.stdout
    err = err or sys.stderr
    tty = out.isatty() if tty is None else tty
    s = Session(link)
    t0 = time.monotonic()
    last_status = t0
    last_draw = t0 - 1.0
    latest: Optional[Orientation] = None
    n = 0
    invalid = 0
    reason = "done"
    ended = "complete"
    announced = False

    def draw() -> None:
        r, p, y = _rpy_deg(latest)
        q = latest.q
        print(f"\r\033[Kt {latest.t:10.3f} s  q {q[0]:+.4f} {q[1]:+.4f} {q[2]:+.4f} {q[3]:+.4f}  "
              f"roll {r:+7.2f} pitch {p:+7.2f} yaw {y:+7.2f} deg | {s.status_line()}", end="", file=out, flush=True)
    if not tty:
        print("t,seq,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg", file=out)
    try:
        while True:
            if duration is not None and time.monotonic() - t0 >= duration:
                break
            if count is not None and n >= count:
                break
            try:
                got = s.poll()
            except EndOfStream as e:
                reason = str(e)
                if link.kind == "port" and not announced:
                    ended = "cut"
                break
            for _, m in got:
                if isinstance(m, Text):
                    print(f"device: {m.text}", file=err)
                    announced = announced or L.announces_end(m.text)
                if not isinstance(m, Orientation):
                    continue
                n += 1
                if not _q_ok(m.q):
                    invalid += 1
                    if not tty:
                        print(f"{m.t:.6f},{m.seq},,,,,,,", file=out)
                    continue
                latest = m
                if not tty:
                    r, p, y = _rpy_deg(m)
                    print(f"{m.t:.6f},{m.seq},{m.q[0]:.6f},{m.q[1]:.6f},{m.q[2]:.6f},{m.q[3]:.6f},"
                          f"{r:.3f},{p:.3f},{y:.3f}", file=out)
                if count is not None and n >= count:
                    break
            now = time.monotonic()
            if tty and latest is not None and now - last_draw >= 0.1:
                last_draw = now
                draw()
            elif not tty and now - last_status >= 1.0:
                last_status = now
                print(s.status_line(), file=err, flush=True)
    except KeyboardInterrupt:
        reason = "interrupted"
        if duration is not None or count is not None:
            ended = "cut"
    finally:
        link.close()
    if tty:
        if latest is not None:
            draw()  # the final state
        print(file=out)
    msg = f"orient listen: {reason}; {s.status_line().strip()}"
    if invalid:
        msg += f"; {invalid} frames with an invalid quaternion (NaN, inf, zero: fields left empty)"
    print(msg, file=err)
    c = s.decoder.counters
    if c.frames_ok == 0 and (c.garbage_bytes or s.decoder.pending):
        print(f"orient listen: {link.name}: bytes but no valid Orient frame: not the binary protocol (device in "
              f"--format text? wrong --baud?)", file=err)
        return L.EXIT_NOT_PROTOCOL
    if ended == "cut":
        print(f"orient listen: cut short ({reason})", file=err)
        return L.EXIT_CUT_SHORT
    if c.dropped_frames:
        return L.EXIT_DATA_LOST
    return L.EXIT_OK
