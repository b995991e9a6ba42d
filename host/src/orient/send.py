# SPDX-License-Identifier: MIT
"""``orient send``: send one device command (docs/PROTOCOL.md, COMMAND and REPLY) and print its reply.

Every command gets exactly one REPLY carrying the command's seq (``cmd_seq``); other frames arriving meanwhile
(orientation streaming on) are skipped. No reply within the timeout is a clear error, not a hang.
"""
from __future__ import annotations

import sys
import time
from typing import Optional, Sequence, TextIO

from orient import protocol as P
from orient.link import EndOfStream, Link, LinkError
from orient.protocol import Decoder, Encoder, Reply

# Names a person types, mapped to the protocol's command names.
ALIASES = {"reset": "reset_orientation", "zero": "zero_heading", "rate": "set_rate", "content": "set_content",
           "calibrate": "calibrate_gyro", "mounting": "set_mounting", "mount": "set_mounting",
           "calibration": "set_calibration", "mode": "set_mode", "version": "get_version", "config": "get_config",
           "status": "get_status"}
QUERY = ("get_version", "get_config", "get_status")


class NoReply(Exception):
    pass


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
        cmds = [P.command_args(n, values) for n in names]
    except ValueError as e:
        print(f"orient send: {e}", file=sys.stderr)
        link.close()
        return 2
    enc = Encoder(int(time.monotonic() * 1000) & 0xFFFF)
    dec = Decoder()
    rc = 0
    try:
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
