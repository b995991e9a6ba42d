# SPDX-License-Identifier: MIT
"""``orient send``: send one device command (docs/PROTOCOL.md, COMMAND and REPLY) and print its reply.

Every command gets exactly one REPLY carrying the command's seq (``cmd_seq``); other frames arriving meanwhile
(orientation streaming on) are skipped. No reply within the timeout is a clear error, not a hang.

Values are checked here before anything is sent, with the device's own limits (firmware/protocol command.h, the
same numbers; the device checks again): every number finite and representable as a float32; ``rate`` within
0.1 Hz .. the sensor rate (asked with GET_CONFIG first; if the device does not say, it decides); ``calibrate``
0.1 .. 60 s; ``mounting`` a unit quaternion within 1e-3; ``calibration`` offsets within +-1e4, the matrix's largest
entry within [1e-3, 1e3] and its Frobenius condition number ||M|| ||M^-1|| at most 1e4, computed in double on the
matrix scaled by its largest entry (so that 1e38 entries cannot overflow past the check). ``content all`` means
euler,bias,std, as ``orientd --content all``.
"""
from __future__ import annotations

import math
import struct
import sys
import time
from typing import List, Optional, Sequence, TextIO

from orient import protocol as P
from orient.link import EndOfStream, Link, LinkError
from orient.protocol import Decoder, Encoder, Reply

# Names a person types, mapped to the protocol's command names.
ALIASES = {"reset": "reset_orientation", "zero": "zero_heading", "rate": "set_rate", "content": "set_content",
           "calibrate": "calibrate_gyro", "mounting": "set_mounting", "mount": "set_mounting",
           "calibration": "set_calibration", "mode": "set_mode", "version": "get_version", "config": "get_config",
           "status": "get_status"}
QUERY = ("get_version", "get_config", "get_status")


# The device's limits (firmware/protocol/include/orient/command.h).
MIN_RATE_HZ = 0.1
CAL_OFFSET_MAX = 1.0e4
CAL_MATRIX_MAX = 1.0e3
CAL_MATRIX_MIN = 1.0e-3
CAL_COND_MAX = 1.0e4
CALIBRATE_S = (0.1, 60.0)
F32_MAX = 3.4028234663852886e38


class NoReply(Exception):
    pass


def _f32(x: float) -> float:
    """x as the device will see it (float32; a finite x within float32's range)."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def _numbers(name: str, values: Sequence[str]) -> List[float]:
    """Finite numbers that fit float32, rounded to float32 as they go on the wire."""
    out = []
    for v in values:
        try:
            x = float(v)
        except ValueError:
            raise ValueError(f"{name}: {v!r} is not a number") from None
        if not math.isfinite(x):
            raise ValueError(f"{name}: {v} is not a finite number")
        if abs(x) > F32_MAX:
            raise ValueError(f"{name}: {v} does not fit the protocol's float32 (at most {F32_MAX:.3g})")
        out.append(_f32(x))
    return out


CONTENT_ITEMS = {"euler": P.CONTENT_EULER, "bias": P.CONTENT_BIAS, "std": P.CONTENT_UNCERTAINTY,
                 "uncertainty": P.CONTENT_UNCERTAINTY, "all": P.ORIENTATION_CONTENT_MASK}


def content_bits(text: str) -> int:
    """ORIENTATION content bits from 'euler,bias,std', 'all' or 'none' (case-insensitive; the same rules as
    orientd --content and tests/vectors/protocol/command_limits.txt). Raises ValueError."""
    items = [p.strip().lower() for p in text.split(",")]
    if items == ["none"]:
        return 0
    bits = 0
    for it in items:
        if it not in CONTENT_ITEMS:
            why = "an empty item" if not it else ("none only alone" if it == "none" else f"unknown item {it!r}")
            raise ValueError(f"content {text!r}: {why} (euler, bias, std, all, none)")
        bits |= CONTENT_ITEMS[it]
    return bits


def rate_problem(sensor_hz: Optional[float], hz: float) -> Optional[str]:
    """Why SET_RATE hz would be refused (float32 compares, as orient_cmd_rate_problem), or None."""
    if not math.isfinite(hz) or not hz > 0:
        return "the rate must be a positive finite number of Hz"
    if abs(hz) > F32_MAX:
        return "the rate does not fit the protocol's float32"
    h = _f32(hz)
    if h < _f32(MIN_RATE_HZ):
        return f"below the lowest output rate, {MIN_RATE_HZ:g} Hz (the stream would look dead)"
    if sensor_hz is not None and h > _f32(sensor_hz):
        return f"above the device's sensor rate {sensor_hz:g} Hz (the output is the sensor rate / N)"
    return None


def calibration_problem(offset: Sequence[float], matrix: Sequence[float]) -> Optional[str]:
    """Why a calibration (offset[3], row-major matrix[9]) would be refused by the device, or None. In double, on
    the matrix scaled by its largest entry (the same test as orient_cmd_calib_problem in firmware/protocol)."""
    if not all(math.isfinite(x) for x in list(offset) + list(matrix)):
        return "calibration values must be finite"
    if any(abs(x) > CAL_OFFSET_MAX for x in offset):
        return f"calibration offset beyond +-{CAL_OFFSET_MAX:g}"
    s = max(abs(x) for x in matrix)
    if s > CAL_MATRIX_MAX:
        return f"calibration matrix entry beyond +-{CAL_MATRIX_MAX:g} (a sensor's scale is near 1)"
    if s < CAL_MATRIX_MIN:
        return f"calibration matrix is zero or all its entries are below {CAL_MATRIX_MIN:g}"
    m = [x / s for x in matrix]
    cof = [m[4] * m[8] - m[5] * m[7], m[5] * m[6] - m[3] * m[8], m[3] * m[7] - m[4] * m[6],
           m[2] * m[7] - m[1] * m[8], m[0] * m[8] - m[2] * m[6], m[1] * m[6] - m[0] * m[7],
           m[1] * m[5] - m[2] * m[4], m[2] * m[3] - m[0] * m[5], m[0] * m[4] - m[1] * m[3]]
    det = m[0] * cof[0] + m[1] * cof[1] + m[2] * cof[2]
    fro2 = sum(x * x for x in m)
    adj2 = sum(x * x for x in cof)
    if not abs(det) * CAL_COND_MAX >= math.sqrt(fro2 * adj2):
        return f"calibration matrix is singular or nearly so (condition number above {CAL_COND_MAX:g})"
    return None


def check_values(key: str, values: Sequence[str]) -> List[str]:
    """Values of a command checked against the device's limits; returns them (``content all`` spelled out).
    Raises ValueError saying what is wrong."""
    vals = list(values)
    if key == "set_rate" and len(vals) == 1:
        try:
            hz = float(vals[0])
        except ValueError:
            raise ValueError(f"rate: {vals[0]!r} is not a number") from None
        why = rate_problem(None, hz)
        if why:
            raise ValueError(f"rate {vals[0]} Hz: {why}")
    elif key == "calibrate_gyro" and len(vals) == 1:
        (sec,) = _numbers("calibrate", vals)
        if not CALIBRATE_S[0] <= sec <= CALIBRATE_S[1]:
            raise ValueError(f"calibrate {vals[0]} s: the window is {CALIBRATE_S[0]:g} .. {CALIBRATE_S[1]:g} s")
    elif key == "set_mounting" and len(vals) == 4:
        q = _numbers("mounting", vals)
        n = math.sqrt(sum(x * x for x in q))
        if abs(n - 1.0) > 1e-3:
            raise ValueError(f"mounting: |q| = {n:.6g}, not a unit quaternion (within 1e-3)")
    elif key == "set_calibration" and len(vals) == 13:
        x = _numbers("calibration", vals[1:])
        why = calibration_problem(x[:3], x[3:])
        if why:
            raise ValueError(f"calibration {vals[0]}: {why}")
    elif key == "set_content" and vals:
        bits = content_bits(vals[0])
        names = [n for n, b in (("euler", P.CONTENT_EULER), ("bias", P.CONTENT_BIAS),
                                ("std", P.CONTENT_UNCERTAINTY)) if bits & b]
        vals[0] = ",".join(names) or "none"
    return vals


def transact(link: Link, cmd: int, args: bytes, timeout: float, encoder: Encoder,
             decoder: Optional[Decoder] = None) -> Reply:
    """Send a command and wait for its reply; raises NoReply with a clear message after ``timeout`` seconds."""
    decoder = decoder or Decoder()
    seq = encoder.seq
    link.write(encoder.command(cmd, args))
    deadline = time.monotonic() + timeout
    name = P.COMMAND_NAMES.get(cmd, f"0x{cmd:02x}")
    while time.monotonic() < deadline:
        try:
            data = link.read()
        except EndOfStream as e:
            raise NoReply(f"no reply to {name}: {e}") from None
        for m in decoder.feed(data):
            if isinstance(m, Reply) and m.cmd_seq == seq and m.cmd == cmd:
                return m
    c = decoder.counters
    heard = (f"heard {c.frames_ok} other frames" if c.frames_ok else
             "heard no valid frame at all (wrong port or baud rate, or the device is in text mode?)")
    raise NoReply(f"no reply to {name} (seq {seq}) from {link.name} within {timeout:g} s; {heard}")


def format_reply(r: Reply) -> str:
    name = P.COMMAND_NAMES.get(r.cmd, f"0x{r.cmd:02x}")
    lines = [f"{name}: {r.status_name}"]
    if r.ok:
        try:
            res = P.parse_reply_results(r)
        except ValueError as e:
            lines.append(f"  (malformed results: {e})")
            res = {}
        for k, v in res.items():
            if isinstance(v, float):
                v = f"{v:.9g}"
            elif isinstance(v, tuple):
                v = " ".join(f"{x:.9g}" if isinstance(x, float) else str(x) for x in v)
            lines.append(f"  {k}: {v}")
    return "\n".join(lines)


def run_send(link: Link, command: str, values: Sequence[str], timeout: Optional[float] = None,
             out: Optional[TextIO] = None) -> int:
    """Exit code: 0 every reply OK, 1 a reply with an error status, 2 bad command line or a link that cannot
    send (a file), 3 no reply."""
    out = out or sys.stdout
    key = command.strip().lower().replace("-", "_")
    key = ALIASES.get(key, key)
    names = QUERY if key == "query" else (key,)
    try:
        if key == "query" and values:
            raise ValueError("query takes no values")
        values = check_values(key, values)
        cmds = [P.command_args(n, values) for n in names]
    except (ValueError, OverflowError) as e:
        print(f"orient send: {e}", file=sys.stderr)
        link.close()
        return 2
    enc = Encoder(int(time.monotonic() * 1000) & 0xFFFF)
    dec = Decoder()
    rc = 0
    try:
        if key == "set_rate":
            # The upper limit is the device's sensor rate: ask for it (a device that does not say decides itself).
            hz = float(values[0])
            try:
                cfg = P.parse_reply_results(transact(link, P.CMD_GET_CONFIG, b"", 2.0 if timeout is None else timeout,
                                                     enc, dec))
            except (NoReply, LinkError, ValueError):
                cfg = {}
            srate = cfg.get("sensor_rate_hz")
            why = rate_problem(srate, hz) if srate else None
            if why:
                print(f"orient send: rate {values[0]} Hz: {why}", file=sys.stderr)
                return 2
        for cmd, args in cmds:
            t = timeout
            if t is None:
                # CALIBRATE_GYRO replies when the calibration is done.
                t = 2.0 + (float(values[0]) if cmd == P.CMD_CALIBRATE_GYRO else 0.0)
            try:
                r = transact(link, cmd, args, t, enc, dec)
            except NoReply as e:
                print(f"orient send: {e}", file=sys.stderr)
                return 3
            except LinkError as e:
                print(f"orient send: {e}", file=sys.stderr)
                return 2
            print(format_reply(r), file=out)
            if not r.ok:
                rc = 1
    finally:
        link.close()
    return rc
