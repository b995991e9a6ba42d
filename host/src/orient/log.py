# SPDX-License-Identifier: MIT
"""``orient log``: record what a device sends to a CSV file that is never left half-written.

One row per device timestamp: an ORIENTATION and the SAMPLE of the same instant (same ``timestamp_us``) share a
row. Columns (SI units, radians; empty where the device did not send the value):

    t               device timestamp, s (the frame's timestamp_us / 1e6: the sample time)
    host_time       host receive time, s since the Unix epoch (when the bytes were read)
    seq             frame sequence number (of the ORIENTATION frame, else of the SAMPLE)
    qw,qx,qy,qz     the device's orientation estimate, body->world ENU, scalar first
    roll,pitch,yaw  Euler angles, rad, R = Rz(yaw) Ry(pitch) Rx(roll) (sent, or computed from q)
    bias_gx..gz     estimated gyro bias, rad/s
    std_incl,std_heading  inclination / heading standard deviation, rad
    flags,mode      estimator flags (ORIENT_AHRS_* bits) and mode (0 gyro, 1 6d, 2 9d)
    gx..gz ax..az mx..mz  calibrated samples in the body frame (rad/s, m/s^2, uT) from SAMPLE frames

With SAMPLE frames the log is a trace (../shared/CONVENTIONS.md): t, gx..az (and mx..mz) are the trace columns,
the rest are ignored by trace readers -- except that qw..qz, which a trace reader takes as the truth, hold the
device's own estimate (the log's metadata says so). A row whose t does not increase (a late frame, a device
restart) is not written, and is counted in the summary, so that the file stays a valid trace.

Safety: rows go to ``FILE.part`` with whole-line writes at least every second; at the end (duration reached,
end of stream, pulled cable / closed pty, Ctrl-C or SIGTERM) the file is renamed to FILE. A full disk stops the
log with a clear message, keeps every complete row written so far and still renames.
"""
from __future__ import annotations

import datetime
import errno
import math
import os
import signal
import sys
import time
from typing import List, Optional

import numpy as np

from orient.link import EndOfStream, Link
from orient.protocol import Orientation, Sample, Text
from orient.session import Session

COLUMNS = ("t", "host_time", "seq", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw", "bias_gx", "bias_gy",
           "bias_gz", "std_incl", "std_heading", "flags", "mode", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my",
           "mz")
FLUSH_PERIOD_S = 0.5


class Stop(Exception):
    """Raised from the SIGTERM handler to end a log like Ctrl-C does."""


def _f(v: Optional[float]) -> str:
    if v is None or not math.isfinite(v):
        return ""
    return f"{v:.9g}"


def _vec(v) -> List[str]:
    return [_f(x) for x in v] if v is not None else ["", "", ""]


def _rpy(q) -> tuple:
    from orient.rotation import quat_to_rpy

    return tuple(float(x) for x in quat_to_rpy(np.asarray(q, dtype=float)))


class LogWriter:
    """Rows into ``path + '.part'``, whole lines only, renamed to ``path`` by :meth:`close`."""

    def __init__(self, path: str, source: str):
        self.path = path
        self.part = path + ".part"
        self.fd = os.open(self.part, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self.lines: List[str] = []
        self.rows = 0
        self.written = 0  # bytes of complete lines on disk
        self.lines_on_disk = 0
        self.error: Optional[str] = None
        self.last_flush = time.monotonic()
        now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        head = [f"# source: orient log of {source} started {now}", "# frame: ENU",
                "# quaternion: qw,qx,qy,qz are the device's own estimate, not ground truth",
                "# columns: t device time s, host_time host receive time s since the epoch (see orient.log)",
                ",".join(COLUMNS)]
        self.lines.extend(head)
        self.header_lines = len(head)
        self.flush()

    def add(self, fields: List[str]) -> None:
        self.lines.append(",".join(fields))
        self.rows += 1
        if time.monotonic() - self.last_flush >= FLUSH_PERIOD_S:
            self.flush()

    def flush(self) -> None:
        self.last_flush = time.monotonic()
        if not self.lines or self.error:
            return
        data = ("\n".join(self.lines) + "\n").encode("utf-8")
        self.lines.clear()
        done = 0
        try:
            while done < len(data):
                done += os.write(self.fd, data[done:])
        except OSError as e:
            self._keep_complete_lines(data, done)
            reason = "the disk is full" if e.errno in (errno.ENOSPC, errno.EDQUOT) else (e.strerror or str(e))
            self.error = f"writing {self.part} failed: {reason}; the log stops here"
            return
        except BaseException:
            # Ctrl-C / SIGTERM between two partial writes: cut back to the last complete line, then stop.
            self._keep_complete_lines(data, done)
            raise
        self.written += done
        self.lines_on_disk += data.count(b"\n")

    def _keep_complete_lines(self, data: bytes, done: int) -> None:
        """After a write that stopped after `done` bytes of `data`: cut the file back to the last complete line."""
        keep = data[:done].rfind(b"\n") + 1
        try:
            os.ftruncate(self.fd, self.written + keep)
            os.lseek(self.fd, self.written + keep, os.SEEK_SET)
        except OSError:
            pass
        self.written += keep
        self.lines_on_disk += data[:keep].count(b"\n")

    @property
    def rows_on_disk(self) -> int:
        return max(0, self.lines_on_disk - self.header_lines)

    def close(self) -> None:
        self.flush()
        os.close(self.fd)
        os.replace(self.part, self.path)


class Logger:
    def __init__(self, session: Session, writer: LogWriter):
        self.s = session
        self.w = writer
        self.pending: Optional[dict] = None
        self.last_t_us: Optional[int] = None
        self.out_of_order = 0

    def handle(self, host_t: float, m) -> None:
        if isinstance(m, Text):
            print(f"device: {m.text}", file=sys.stderr)
            return
        if not isinstance(m, (Orientation, Sample)):
            return
        p = self.pending
        if p is not None and p["t_us"] != m.t_us:
            self.emit()
            p = None
        if p is None:
            p = self.pending = {"t_us": m.t_us, "host": host_t, "o": None, "s": None}
        if isinstance(m, Orientation):
            p["o"] = m
        else:
            p["s"] = m

    def emit(self) -> None:
        p = self.pending
        self.pending = None
        if p is None:
            return
        if self.last_t_us is not None and p["t_us"] <= self.last_t_us:
            self.out_of_order += 1
            return
        self.last_t_us = p["t_us"]
        o, s = p["o"], p["s"]
        row = [f"{p['t_us'] / 1e6:.6f}", f"{p['host']:.6f}", str((o or s).seq)]
        if o is not None:
            row += [_f(x) for x in o.q]
            row += [_f(x) for x in (o.euler if o.euler is not None else _rpy(o.q))]
            row += _vec(o.bias)
            row += [_f(x) for x in o.std] if o.std is not None else ["", ""]
            row += [str(o.flags), str(o.mode)]
        else:
            row += [""] * 14
        if s is not None:
            row += _vec(s.gyr) + _vec(s.acc) + _vec(s.mag)
        else:
            row += [""] * 9
        self.w.add(row)


def run_log(link: Link, path: str, duration: Optional[float] = None, count: Optional[int] = None,
            status_every: float = 1.0, quiet: bool = False) -> int:
    """Log until duration/count/end of stream/Ctrl-C. Returns the exit code (0 clean end, 1 write error)."""
    try:
        writer = LogWriter(path, link.name)
    except OSError as e:
        print(f"orient log: cannot create {path}.part: {e.strerror or e}", file=sys.stderr)
        return 1
    session = Session(link)
    logger = Logger(session, writer)
    t0 = time.monotonic()
    last_status = t0
    reason = "done"
    old_term = None
    tty = sys.stderr.isatty()

    def on_term(signum, frame):
        raise Stop()

    try:
        old_term = signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not the main thread (tests may run the logger in a thread)
        old_term = None
    try:
        while True:
            if duration is not None and time.monotonic() - t0 >= duration:
                reason = f"duration of {duration:g} s reached"
                break
            if count is not None and writer.rows >= count:
                reason = f"{count} rows logged"
                break
            try:
                for host_t, m in session.poll():
                    logger.handle(host_t, m)
            except EndOfStream as e:
                reason = str(e)
                break
            if writer.error:
                break
            now = time.monotonic()
            if now - writer.last_flush >= FLUSH_PERIOD_S:
                writer.flush()
            if not quiet and now - last_status >= status_every:
                last_status = now
                line = f"{writer.rows} rows  {session.status_line()}"
                if tty:
                    print(f"\r\033[K{line}", end="", file=sys.stderr, flush=True)
                else:
                    print(line, file=sys.stderr, flush=True)
    except (KeyboardInterrupt, Stop):
        reason = "interrupted"
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        logger.emit()
        writer.close()
        link.close()
    c = session.decoder.counters
    if not quiet and tty:
        print(file=sys.stderr)
    msg = (f"orient log: {reason}; {writer.rows_on_disk} rows in {path} ({c.frames_ok} frames, dropped {c.dropped_frames}, "
           f"CRC errors {c.bad_crc}, other bad frames {c.rejected - c.bad_crc}, garbage {c.garbage_bytes} B)")
    if logger.out_of_order:
        msg += f"; {logger.out_of_order} rows out of time order not written"
    print(msg, file=sys.stderr)
    if writer.error:
        print(f"orient log: {writer.error}; the rows written so far are kept in {path}", file=sys.stderr)
        return 1
    return 0
