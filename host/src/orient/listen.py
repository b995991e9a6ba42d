# SPDX-License-Identifier: MIT
"""``orient listen``: show decoded orientation live, with a status line.

On a terminal, one line is refreshed ten times a second (quaternion, roll/pitch/yaw in degrees, frame rate, dropped
frames, CRC errors, garbage bytes). Piped, every ORIENTATION frame is one CSV line on stdout
(``t,seq,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg``) and the status line goes to stderr once a second.
"""
from __future__ import annotations

import math
import sys
import time
from typing import Optional

import numpy as np

from orient.link import EndOfStream, Link
from orient.protocol import Orientation, Text
from orient.session import Session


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
    reason = "done"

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
                break
            for _, m in got:
                if isinstance(m, Text):
                    print(f"device: {m.text}", file=err)
                if not isinstance(m, Orientation):
                    continue
                n += 1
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
    finally:
        link.close()
    if tty:
        if latest is not None:
            draw()  # the final state
        print(file=out)
    print(f"orient listen: {reason}; {s.status_line().strip()}", file=err)
    return 0
