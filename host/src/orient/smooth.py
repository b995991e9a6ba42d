# SPDX-License-Identifier: MIT
"""``orient smooth LOG_OR_TRACE -o OUT.csv``: the offline (forward-backward) estimate of a recording.

The input is a trace (../shared/CONVENTIONS.md) or an ``orient log`` CSV with raw samples (SAMPLE frames give it
the trace columns ``t, gx..az, mx..mz``); the estimate is the C core's ``orient_offline_run`` through
:meth:`orient.Estimator.offline_batch`, the same code as ``orientd --replay TRACE --offline``, and the output is
written in ``orientd --replay``'s format (``t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags``, its fixed-point
writer reproduced digit for digit). For a trace the two agree to rounding: in 6D they are the same file; in 9D the
C trace reader and numpy may round a field value to single precision differently, which moves the last digit.
Every row may use the samples after it: for recorded data, never live.
"""
from __future__ import annotations

import os
import sys
from typing import IO, Optional, Sequence

import numpy as np

HEADER = "t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags"


def _fixed(x: float, dec: int) -> str:
    """``orientd --replay``'s fixed-point writer (firmware/app/replay.c put_fixed), digit for digit: the same double
    arithmetic (x * 10^dec + 0.5, truncated), a '-' for any negative value, ``%.17g`` for NaN and |x| > 1e15."""
    if x != x or x > 1e15 or x < -1e15:
        return "%.17g" % x
    sign = ""
    if x < 0:
        sign = "-"
        x = -x
    p = 10 ** dec
    v = int(x * float(p) + 0.5)
    ip, fp = divmod(v, p)
    return f"{sign}{ip}.{fp:0{dec}d}" if dec > 0 else f"{sign}{ip}"


def _time(t: float) -> str:
    """replay.c put_time: 16 significant digits below 1e10 s, 17 above."""
    return ("%.16g" if abs(t) < 1e10 else "%.17g") % t


def write_rows(out: IO[str], t: np.ndarray, q: np.ndarray, bias: np.ndarray, incl_std: np.ndarray,
               heading_std: np.ndarray, flags: np.ndarray) -> None:
    """The replay format, header and one row per sample."""
    out.write(HEADER + "\n")
    lines = []
    for k in range(len(t)):
        v = (q[k, 0], q[k, 1], q[k, 2], q[k, 3], bias[k, 0], bias[k, 1], bias[k, 2], incl_std[k])
        lines.append(",".join([_time(float(t[k]))] + [_fixed(float(x), 9 if i < 4 else 7) for i, x in enumerate(v)]
                              + [_fixed(float(heading_std[k]), 7), str(int(flags[k]))]) + "\n")
        if len(lines) >= 10000:
            out.write("".join(lines))
            lines.clear()
    out.write("".join(lines))


def smooth(path: str, output: str, mode: str = "9d", settings: Optional[Sequence[str]] = None) -> int:
    """Read ``path``, write the offline estimate to ``output`` ('-' = stdout); returns the exit status."""
    from orient.estimator import Estimator, EstimatorUnavailable
    from orient.trace import TraceError, read_trace

    kw = {}
    for s in settings or ():
        name, sep, value = s.partition("=")
        if not sep or not name:
            print(f"orient smooth: --set {s!r}: expected NAME=VALUE", file=sys.stderr)
            return 2
        try:
            kw[name] = float(value)
        except ValueError:
            print(f"orient smooth: --set {s!r}: {value!r} is not a number", file=sys.stderr)
            return 2
    try:
        tr = read_trace(path)
    except TraceError as e:
        hint = ""
        if "gx" in str(e) or "column" in str(e):
            hint = " (a log needs raw samples: record it with SAMPLE frames, e.g. orient send content ... SAMPLES 1)"
        print(f"orient smooth: {e}{hint}", file=sys.stderr)
        return 1
    if len(tr) == 0:
        print(f"orient smooth: {path} has no samples", file=sys.stderr)
        return 1
    if mode == "9d" and (tr.mag is None or not np.isfinite(tr.mag).all(axis=1).any()):
        print(f"orient smooth: {path} has no magnetometer samples: use --mode 6d", file=sys.stderr)
        return 1
    try:
        est = Estimator(mode, **kw)
        q = est.offline_batch(tr.t, tr.gyr, tr.acc, tr.mag if mode == "9d" else None)
    except EstimatorUnavailable as e:
        print(f"orient smooth: {e}", file=sys.stderr)
        return 1
    except ValueError as e:
        print(f"orient smooth: {path}: {e}", file=sys.stderr)
        return 2 if "setting" in str(e) else 1
    if not np.isfinite(q).all():
        bad = int(np.flatnonzero(~np.isfinite(q).all(axis=1))[0])
        print(f"orient smooth: the estimate of row {bad} is not finite; nothing written", file=sys.stderr)
        return 1
    if output == "-":
        write_rows(sys.stdout, tr.t, q, est.bias, est.incl_std, est.heading_std, est.flags)
        sys.stdout.flush()
    else:
        part = output + ".part"
        try:
            with open(part, "w", encoding="utf-8", newline="\n") as f:
                write_rows(f, tr.t, q, est.bias, est.incl_std, est.heading_std, est.flags)
            os.replace(part, output)
        except OSError as e:
            print(f"orient smooth: {output}: {e.strerror or e}", file=sys.stderr)
            try:
                os.unlink(part)
            except OSError:
                pass
            return 1
        print(f"orient smooth: wrote {len(tr)} rows ({mode}, offline) to {output}", file=sys.stderr)
    return 0


__all__ = ["smooth", "write_rows", "HEADER"]
