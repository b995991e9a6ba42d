# SPDX-License-Identifier: MIT
"""``orient log``: record what a device sends to a CSV file that is never left half-written.

One row per device instant: an ORIENTATION and the SAMPLE of the same instant (same ``timestamp_us``) share a
row. Columns (SI units, radians; empty where the device did not send the value):

    t               time, s: the device timestamp (timestamp_us / 1e6), continued across device restarts (below)
    host_time       host receive time, s since the Unix epoch (when the read that brought the frame's last byte
                    returned)
    seq             frame sequence number (of the ORIENTATION frame, else of the SAMPLE)
    qw,qx,qy,qz     the device's orientation estimate, body->world ENU, scalar first
    roll,pitch,yaw  Euler angles, rad, R = Rz(yaw) Ry(pitch) Rx(roll) (sent, or computed from q)
    bias_gx..gz     estimated gyro bias, rad/s
    std_incl,std_heading  inclination (RMS of the tilt's magnitude, both axes) / heading standard deviation, rad
    flags,mode      estimator flags (ORIENT_AHRS_* bits) and mode (0 gyro, 1 6d, 2 9d)
    gx..gz ax..az mx..mz  calibrated samples in the body frame (rad/s, m/s^2, uT) from SAMPLE frames
    device_t        the device timestamp as sent, s (equals t in the first segment)
    host_mono       host receive time on the host's monotonic clock, s (never jumps; for gaps and restarts)
    segment         0 for the device session the log started in, +1 at each device restart
    invalid         0, or bits: 1 the quaternion was not a unit quaternion (NaN, inf, zero: qw..qz and the Euler
                    angles computed from it are left empty), 2 another value was not finite (left empty)

With SAMPLE frames the log is a trace (../shared/CONVENTIONS.md): t, gx..az (and mx..mz) are the trace columns,
the rest are ignored by trace readers -- except that qw..qz, which a trace reader takes as the truth, hold the
device's own estimate (the log's metadata says so, and ``orient eval`` refuses such a file as truth).

Device restarts (a device timestamp that falls back more than a late frame could, a sequence number that falls far
back, or a STATUS whose uptime went down) are handled explicitly. By default (``--on-restart continue``) the log
goes on in the same file, nothing received is dropped: the first row of the new device session starts a new
``segment``, ``device_t`` keeps the device's own time and ``t`` continues from the previous segment's last row by
the host's monotonic time between them (at least one sample step), so that the file stays one valid trace; the
restart is reported on stderr with its row. ``--on-restart stop`` ends the log at the restart instead (exit 7).
A row whose time falls back a little (a late frame within the sequence window) cannot be placed in a file written
in time order: it is counted, reported and makes the exit code 5.

Safety: rows go to ``FILE.part``, created new (``O_EXCL|O_NOFOLLOW``: never through a planted symlink, never over
another log's part file), with whole-line writes at least every half second; at the end (duration reached, end of
stream, pulled cable / closed pty, Ctrl-C or SIGTERM) the file is renamed to FILE. FILE must not exist (``--force``
overwrites it) and must not be a directory; both are checked before the port is opened. A full disk stops the log
with a clear message, keeps every complete row written so far and still renames.

Reading: a serial device is copied by a child process into a 1 MiB pipe (:class:`ForkReader`, Linux), elsewhere
by a thread (:class:`Reader`), so that decoding never keeps the port waiting; bytes are decoded in batches of at
most 50 ms with the vectorized decoder.

Every row goes through :meth:`Logger.output`, which hands a :class:`RowBlock` to each sink: the CSV
:class:`LogWriter` first, then any sink passed to :func:`run_log` (an object with ``write(block)`` and
``close()``).

Exit codes: see orient.link (EXIT_*) and docs/HOST.md.
"""
from __future__ import annotations

import datetime
import errno
import os
import signal
import struct
import sys
import time
from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np

from orient import link as L
from orient.link import EndOfStream, Link
from orient.protocol import SEQ_WINDOW, Decoder, Status, Text

COLUMNS = ("t", "host_time", "seq", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw", "bias_gx", "bias_gy",
           "bias_gz", "std_incl", "std_heading", "flags", "mode", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my",
           "mz", "device_t", "host_mono", "segment", "invalid")
FLUSH_PERIOD_S = 0.5
DECODE_PERIOD_S = 0.05      # bytes are decoded in batches at least this often (and every DECODE_BYTES)
DECODE_BYTES = 1 << 18
# After a read smaller than READ_GATHER_BYTES the reader waits READ_GATHER_S before the next one: fewer, larger reads
# (8 kHz full frames: 28-31 % of a core with 2 KiB / 1 ms, 18-23 % with these), far within the ~34 ms that a pty and
# orientd's send ring hold at 1 MB/s; a frame's host_time is late by at most READ_GATHER_S (docs/HOST.md).
READ_GATHER_BYTES = 8192
READ_GATHER_S = 0.003
LATE_US = 1_000_000         # a frame at most this far behind the newest (and within SEQ_WINDOW) is late, not a restart
QUAT_NORM_TOL = 1e-3        # as the trace reader's: a quaternion further from unit is not one
INVALID_QUAT = 1
INVALID_VALUE = 2

# One printf format per row: %.6f for times (us), %.9g for the rest (exact for float32, plain digits for the
# integer columns); NaN prints as "nan", which becomes an empty field.
_FMT = ",".join(["%.6f", "%.6f"] + ["%.9g"] * 24 + ["%.6f", "%.6f", "%.9g", "%.9g"])
_NCOL = len(COLUMNS)
_COL = {c: i for i, c in enumerate(COLUMNS)}


class Stop(Exception):
    """Raised from the SIGTERM handler to end a log like Ctrl-C does."""


class OutputError(Exception):
    """The output path cannot be used; the message says why."""


def check_output(path: str, force: bool = False) -> None:
    """Refuse, before anything starts, an output that is a directory, an existing file without --force, or in a
    directory that does not exist."""
    if not path or path.endswith(os.sep) or os.path.isdir(path):
        raise OutputError(f"{path}: is a directory; -o takes the CSV file to write")
    if os.path.lexists(path) and not force:
        raise OutputError(f"{path} exists; give --force to overwrite it, or another name")
    d = os.path.dirname(path) or "."
    if not os.path.isdir(d):
        raise OutputError(f"{path}: directory {d} does not exist")
    if not os.access(d, os.W_OK | os.X_OK):
        raise OutputError(f"{path}: cannot write in {d} (permission denied)")


@dataclass
class RowBlock:
    """Rows handed to the sinks: ``values`` (N, len(COLUMNS)) float64, NaN where empty, in COLUMNS order;
    ``lines`` the same rows as CSV text."""

    columns: Sequence[str]
    values: np.ndarray
    lines: List[str]


class LogWriter:
    """Rows into ``path + '.part'``, whole lines only, renamed to ``path`` by :meth:`close`."""

    def __init__(self, path: str, source: str, force: bool = False):
        check_output(path, force)
        self.path = path
        self.force = force
        self.part = path + ".part"
        flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        try:
            self.fd = os.open(self.part, flags, 0o644)
        except FileExistsError:
            if not force:
                raise OutputError(f"{self.part} exists (a log that was cut short, or one running now); remove it, "
                                  f"or give --force to replace it") from None
            os.unlink(self.part)  # removes a symlink itself, never its target
            self.fd = os.open(self.part, flags, 0o644)
        self.lines: List[str] = []
        self.rows = 0
        self.written = 0  # bytes of complete lines on disk
        self.lines_on_disk = 0
        self.error: Optional[str] = None
        self.final_path = path
        self.last_flush = time.monotonic()
        now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        head = [f"# source: orient log of {source} started {now}", "# frame: ENU",
                "# quaternion: qw,qx,qy,qz are the device's own estimate, not ground truth",
                "# columns: t device time s (continued across device restarts, see segment and device_t), "
                "host_time host receive time s since the epoch (see orient.log)",
                ",".join(COLUMNS)]
        self.lines.extend(head)
        self.header_lines = len(head)
        self.flush()

    def add(self, fields: List[str]) -> None:
        self.add_lines([",".join(fields)])

    def add_lines(self, lines: List[str]) -> None:
        self.lines.extend(lines)
        self.rows += len(lines)
        if time.monotonic() - self.last_flush >= FLUSH_PERIOD_S:
            self.flush()

    def write(self, block: RowBlock) -> None:
        self.add_lines(block.lines)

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
        if self.force:
            os.replace(self.part, self.path)
            return
        # Never over a file that appeared meanwhile: link (fails if it exists), then drop the part name.
        try:
            os.link(self.part, self.path)
        except FileExistsError:
            self.final_path = self.part
            self.error = self.error or f"{self.path} appeared while logging; the log is kept in {self.part}"
            return
        except OSError:
            if os.path.lexists(self.path):
                self.final_path = self.part
                self.error = self.error or f"{self.path} appeared while logging; the log is kept in {self.part}"
                return
            os.replace(self.part, self.path)  # a file system without hard links
            return
        os.unlink(self.part)


def _empty(n: int, dtype) -> np.ndarray:
    return np.zeros(n, dtype=dtype)


class Logger:
    """Bulk-decoded frames -> rows in time order, with device restarts and invalid values handled (see module)."""

    def __init__(self, writer: LogWriter, on_restart: str = "continue", sinks: Sequence = (), err=None,
                 limit: Optional[int] = None):
        from orient import protocol as P

        self.P = P
        self.w = writer
        self.sinks = [writer] + list(sinks)
        self.on_restart = on_restart
        self.err = err or sys.stderr
        self.pend_o = _empty(0, P.ORIENTATION_DTYPE)  # the last instant of a batch waits for its partner frame
        self.pend_s = _empty(0, P.SAMPLE_DTYPE)
        self.pend_ot = np.zeros((0, 2))  # (wall, mono) arrival times of the held frames
        self.pend_st = np.zeros((0, 2))
        self.newest: Optional[int] = None     # newest device t_us written in this segment
        self.newest_seq = 0
        self.newest_out: Optional[int] = None  # newest t (output, us) written
        self.last_host_mono = 0.0
        self.last_step_us = 1
        self.offset_us = 0
        self.segment = 0
        self.restart_pending: Optional[str] = None
        self.restarts: List[str] = []
        self.stop_at_restart = False
        self.late = 0
        self.invalid_q = 0
        self.invalid_other = 0
        self.last_uptime: Optional[int] = None
        self.restarts_at_status = 0
        self.end_announced = False
        self.rows = 0
        self.limit = limit  # --count: rows after the first `limit` are not the log's

    # -- input ---------------------------------------------------------------------------------------------
    def feed(self, res, host_time: float, host_mono: float, times=None) -> None:
        """Take one BulkResult (orient.protocol.Decoder.feed_bulk) read at host_time / host_mono, or with
        ``times = (orientation, samples, messages)``: (N, 2) arrays of each frame's arrival (time.time(),
        time.monotonic()). Rows and STATUS frames are taken in stream order (a STATUS may say the device restarted
        from there on)."""
        o, oi, s, si = res.orientation, res.orientation_index, res.samples, res.samples_index
        if times is None:
            ot = np.tile((host_time, host_mono), (len(o), 1))
            st = np.tile((host_time, host_mono), (len(s), 1))
            mt = np.tile((host_time, host_mono), (len(res.messages), 1))
        else:
            ot, st, mt = times
        statuses = []
        for k, (m, ix) in enumerate(zip(res.messages, res.messages_index)):
            if isinstance(m, Text):
                print(f"device: {m.text}", file=self.err)
                if L.announces_end(m.text):
                    self.end_announced = True
            elif isinstance(m, Status):
                statuses.append((int(ix), m, float(mt[k, 0])))
        lo_o = lo_s = 0
        for ix, m, wall in statuses:
            hi_o = int(np.searchsorted(oi, ix))
            hi_s = int(np.searchsorted(si, ix))
            self._take(o[lo_o:hi_o], oi[lo_o:hi_o], ot[lo_o:hi_o], s[lo_s:hi_s], si[lo_s:hi_s], st[lo_s:hi_s])
            lo_o, lo_s = hi_o, hi_s
            self._status(m, wall)
        self._take(o[lo_o:], oi[lo_o:], ot[lo_o:], s[lo_s:], si[lo_s:], st[lo_s:])

    def _status(self, m: Status, host_time: float) -> None:
        up = int(m.uptime_ms)
        # An uptime that fell is a restart unless one was already seen since the previous STATUS (the rows of the
        # new session came first and their time or sequence number fell back).
        if self.last_uptime is not None and up + 1000 < self.last_uptime and self.newest is not None and \
                len(self.restarts) == self.restarts_at_status:
            self.restart_pending = f"STATUS uptime fell from {self.last_uptime / 1000:.3f} s to {up / 1000:.3f} s"
        self.last_uptime = up
        self.restarts_at_status = len(self.restarts)
        for sk in self.sinks:  # sinks that take STATUS frames too (orient.mqtt, orient.mcapio)
            if hasattr(sk, "status"):
                sk.status(host_time, m)

    def _take(self, o, oi, ot, s, si, st) -> None:
        if len(self.pend_o) or len(self.pend_s):
            o = np.concatenate([self.pend_o, o]) if len(self.pend_o) else o
            s = np.concatenate([self.pend_s, s]) if len(self.pend_s) else s
            oi = np.concatenate([np.full(len(self.pend_o), -2), oi])
            si = np.concatenate([np.full(len(self.pend_s), -2), si])
            ot = np.concatenate([self.pend_ot, ot])
            st = np.concatenate([self.pend_st, st])
            self.pend_o, self.pend_s = _empty(0, self.P.ORIENTATION_DTYPE), _empty(0, self.P.SAMPLE_DTYPE)
            self.pend_ot, self.pend_st = np.zeros((0, 2)), np.zeros((0, 2))
        self._rows(o, oi, ot, s, si, st, final=False)

    def finish(self) -> None:
        P = self.P
        o, s, ot, st = self.pend_o, self.pend_s, self.pend_ot, self.pend_st
        self.pend_o, self.pend_s = _empty(0, P.ORIENTATION_DTYPE), _empty(0, P.SAMPLE_DTYPE)
        self.pend_ot, self.pend_st = np.zeros((0, 2)), np.zeros((0, 2))
        if len(o) or len(s):
            self._rows(o, np.full(len(o), -2), ot, s, np.full(len(s), -2), st, final=True)

    # -- rows ----------------------------------------------------------------------------------------------
    def _rows(self, o, oi, ot, s, si, st, final: bool) -> None:
        no, ns = len(o), len(s)
        if no + ns == 0:
            return
        # Stream order of all frames; a row is a run of consecutive frames with the same timestamp.
        idx = np.concatenate([oi, si]).astype(np.int64)
        kind = np.concatenate([np.zeros(no, np.int8), np.ones(ns, np.int8)])
        pos = np.concatenate([np.arange(no), np.arange(ns)])
        tus = np.concatenate([o["t_us"], s["t_us"]]).astype(np.uint64)
        order = np.argsort(idx, kind="stable")
        kind, pos, tus = kind[order], pos[order], tus[order]
        n = len(tus)
        start = np.ones(n, dtype=bool)
        start[1:] = tus[1:] != tus[:-1]
        row_of = np.cumsum(start) - 1
        nrows = int(row_of[-1]) + 1
        o_row = np.full(nrows, -1, np.int64)
        s_row = np.full(nrows, -1, np.int64)
        ko = kind == 0
        o_row[row_of[ko]] = pos[ko]   # the last ORIENTATION of the instant (there is one)
        s_row[row_of[~ko]] = pos[~ko]
        last = nrows - 1
        if not final and not (o_row[last] >= 0 and s_row[last] >= 0):
            # The last instant may still get its partner frame in the next batch (or the link goes quiet: then
            # run_log writes it after DECODE_PERIOD_S).
            if o_row[last] >= 0:
                self.pend_o = o[o_row[last]:o_row[last] + 1].copy()
                self.pend_ot = ot[o_row[last]:o_row[last] + 1].copy()
            if s_row[last] >= 0:
                self.pend_s = s[s_row[last]:s_row[last] + 1].copy()
                self.pend_st = st[s_row[last]:s_row[last] + 1].copy()
            nrows -= 1
            o_row, s_row = o_row[:nrows], s_row[:nrows]
            if nrows == 0:
                return
        row_t = tus[start][:nrows].astype(np.int64)
        has_o = o_row >= 0
        seq = np.where(has_o, o["seq"][np.maximum(o_row, 0)] if no else 0,
                       s["seq"][np.maximum(s_row, 0)] if ns else 0).astype(np.int64)
        # A row arrived with its ORIENTATION frame (else its SAMPLE).
        when = np.where(has_o[:, None], ot[np.maximum(o_row, 0)] if no else 0.0,
                        st[np.maximum(s_row, 0)] if ns else 0.0)
        keep, seg, off = self._order(row_t, seq, when[:, 1])
        if not keep.any():
            return
        sel = np.flatnonzero(keep)
        if self.limit is not None:
            sel = sel[:max(0, self.limit - self.rows)]
            if not len(sel):
                return
        self._emit(o, s, o_row[sel], s_row[sel], row_t[sel], seq[sel], seg[sel], off[sel], when[sel, 0],
                   when[sel, 1])

    def _order(self, t: np.ndarray, seq: np.ndarray, mono: np.ndarray):
        """Rows in time order: keep mask, segment and t offset (us) per row; restarts start a segment. mono: each
        row's arrival on the host's monotonic clock."""
        n = len(t)
        keep = np.ones(n, dtype=bool)
        seg = np.empty(n, dtype=np.int64)
        off = np.empty(n, dtype=np.int64)
        i = 0
        while i < n:
            if self.stop_at_restart:
                keep[i:] = False
                break
            if self.restart_pending and self.newest is not None:
                self._restart(int(t[i]), int(seq[i]), float(mono[i]), self.restart_pending)
                continue
            if self.newest is None:
                self.newest = int(t[i]) - 1
                self.newest_seq = int(seq[i]) - 1
            sub = t[i:]
            prev = np.empty(len(sub), dtype=np.int64)
            prev[0] = self.newest
            if len(sub) > 1:
                prev[1:] = np.maximum.accumulate(sub[:-1])
                prev[1:] = np.maximum(prev[1:], self.newest)
            pseq = np.empty(len(sub), dtype=np.int64)
            pseq[0] = self.newest_seq
            pseq[1:] = seq[i:-1] if len(sub) > 1 else pseq[1:]
            seq_back = (pseq - seq[i:]) & 0xFFFF
            far_back = (seq_back >= SEQ_WINDOW) & (seq_back < 32768)
            bad = np.flatnonzero((sub <= prev) | far_back)
            j = i + int(bad[0]) if len(bad) else n
            if j > i:
                seg[i:j] = self.segment
                off[i:j] = self.offset_us
                if j - i > 1:
                    self.last_step_us = max(1, int(t[j - 1] - t[j - 2]))
                self.newest = int(t[j - 1])
                self.newest_seq = int(seq[j - 1])
                self.newest_out = self.newest + self.offset_us
                self.last_host_mono = float(mono[j - 1])
            if j == n:
                break
            back_us = self.newest - int(t[j])
            sb = (self.newest_seq - int(seq[j])) & 0xFFFF
            if back_us < 0 or back_us > LATE_US or sb >= SEQ_WINDOW:
                why = (f"the device time fell back from {self.newest / 1e6:.6f} s to {int(t[j]) / 1e6:.6f} s"
                       if back_us > 0 else f"the sequence number fell back from {self.newest_seq} to {int(seq[j])}")
                self._restart(int(t[j]), int(seq[j]), float(mono[j]), why)
                i = j
                continue
            keep[j] = False  # a late frame: its place in the file is already written
            self.late += 1
            seg[j] = self.segment
            off[j] = self.offset_us
            i = j + 1
        return keep, seg, off

    def _restart(self, t_new: int, seq_new: int, host_mono: float, why: str) -> None:
        self.restart_pending = None
        if self.newest is None:
            return
        row = self.rows + 1
        gap_us = int(round(max(0.0, host_mono - self.last_host_mono) * 1e6))
        out_prev = self.newest_out if self.newest_out is not None else self.newest + self.offset_us
        new_off = out_prev + max(gap_us, self.last_step_us, 1) - t_new
        self.segment += 1
        self.restarts.append(f"row {row}: segment {self.segment} ({why})")
        if self.on_restart == "stop":
            print(f"orient log: the device restarted at data row {row} ({why}); --on-restart stop: the log ends "
                  f"here", file=self.err)
            self.stop_at_restart = True
            return
        print(f"orient log: the device restarted ({why}): data row {row} starts segment {self.segment}; t goes on "
              f"from {out_prev / 1e6:.6f} s, device_t holds the device's own time", file=self.err)
        self.offset_us = new_off
        self.newest = t_new - 1
        self.newest_seq = seq_new - 1
        self.newest_out = None

    def _emit(self, o, s, o_row, s_row, t, seq, seg, off, host_time, host_mono) -> None:
        from orient.rotation import quat_to_rpy

        n = len(t)
        v = np.full((n, _NCOL), np.nan)
        v[:, 0] = (t + off) / 1e6
        v[:, 1] = host_time
        v[:, 2] = seq
        v[:, 26] = t / 1e6
        v[:, 27] = host_mono
        v[:, 28] = seg
        invalid = np.zeros(n, dtype=np.int64)
        ho = np.flatnonzero(o_row >= 0)
        if len(ho):
            rec = o[o_row[ho]]
            q = rec["q"].astype(np.float64)
            fin = np.isfinite(q).all(axis=1)
            norm = np.sqrt(np.where(fin[:, None], q, 0.0).__pow__(2).sum(axis=1))
            qok = fin & (np.abs(norm - 1.0) <= QUAT_NORM_TOL)
            bad_q = ~qok
            invalid[ho[bad_q]] |= INVALID_QUAT
            v[ho[qok], 3:7] = q[qok]
            eul = rec["euler"].astype(np.float64)
            sent = ~np.isnan(eul).all(axis=1)
            need = ~sent & qok
            if need.any():
                eul[need] = quat_to_rpy(q[need])
            v[ho, 7:10] = eul
            v[ho, 10:13] = rec["bias"]
            v[ho, 13:15] = rec["std"]
            v[ho, 15] = rec["flags"]
            v[ho, 16] = rec["mode"]
        hs = np.flatnonzero(s_row >= 0)
        if len(hs):
            rec = s[s_row[hs]]
            v[hs, 17:20] = rec["gyr"]
            v[hs, 20:23] = rec["acc"]
            v[hs, 23:26] = rec["mag"]
        inf = np.isinf(v[:, 7:26]).any(axis=1)
        if inf.any():
            invalid[inf] |= INVALID_VALUE
            sub = v[:, 7:26]
            sub[np.isinf(sub)] = np.nan
        v[:, 29] = invalid
        self.invalid_q += int(((invalid & INVALID_QUAT) != 0).sum())
        self.invalid_other += int(((invalid & INVALID_VALUE) != 0).sum())
        # One printf over the whole block (cheaper than one per row); NaN prints as "nan", which becomes empty.
        lines = (((_FMT + "\n") * n) % tuple(v.ravel().tolist())).replace("nan", "").split("\n")[:-1]
        self.rows += n
        self.output(RowBlock(COLUMNS, v, lines))

    def output(self, block: RowBlock) -> None:
        """The one place rows leave the logger: every sink gets every block."""
        for sink in self.sinks:
            sink.write(block)


class Reader:
    """Reads the link in a thread of its own, so that decoding and writing never keep the port waiting (a pty or
    USB serial buffer holds only some tens of milliseconds at megabytes per second). ``take(timeout)`` returns the
    bytes read so far and their arrival marks, ``[(end offset, time.time(), time.monotonic()), ...]`` one per
    read; the end of the stream (or any exception of read()) is re-raised by take() once the bytes before it were
    taken."""

    MAX_QUEUED = 8 << 20  # a file is read no further ahead than this

    def __init__(self, link: Link):
        import threading

        self.link = link
        self.chunks: List[tuple] = []  # (bytes, wall, mono)
        self.queued = 0
        self.end: Optional[BaseException] = None
        self.cv = threading.Condition()
        self.stopping = False
        self.thread = threading.Thread(target=self._run, name="orient-log-reader", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        link, cv = self.link, self.cv
        try:
            while not self.stopping:
                data = link.read()
                if not data:
                    continue
                mark = (time.time(), time.monotonic())
                with cv:
                    self.chunks.append((data,) + mark)
                    self.queued += len(data)
                    if self.queued >= DECODE_BYTES:
                        cv.notify()
                    while self.queued >= self.MAX_QUEUED and not self.stopping:
                        cv.wait(0.1)
                if len(data) < READ_GATHER_BYTES:
                    time.sleep(READ_GATHER_S)  # let a trickle gather: fewer, larger reads (far within the buffers)
        except BaseException as e:  # EndOfStream, and whatever a test link raises (KeyboardInterrupt)
            with cv:
                self.end = e
                cv.notify()

    def take(self, timeout: float):
        with self.cv:
            if not self.chunks and self.end is None:
                self.cv.wait(timeout)
            if self.chunks:
                chunks = list(self.chunks)
                self.chunks.clear()
                self.queued = 0
                self.cv.notify()
                return _join(chunks)
            if self.end is not None:
                raise self.end
            return b"", []

    def stop(self) -> None:
        with self.cv:
            self.stopping = True
            self.cv.notify_all()
        self.thread.join(timeout=2.0)


class ForkReader:
    """Reads a device node in a child process that copies it into a pipe of up to 1 MiB (about a second of 8 kHz
    full frames): the port is served within microseconds whatever this process does (decoding, writing, waiting
    for the interpreter lock), and a pause of this process is absorbed by the pipe instead of overflowing the
    port's few tens of kilobytes. Linux only (fork, F_SETPIPE_SZ); the same interface as :class:`Reader`.

    The child does nothing but select/read/write; each read goes on the pipe as a record, ``wall:f64 mono:f64
    length:u32`` then the bytes, so that every frame keeps the time it arrived at. It ends with the port (exit 10
    end of file, 11 hang-up, 12 read error) or when this process goes away (its pipe breaks, or the parent
    changes)."""

    PIPE_BYTES = 1 << 20
    ENDS = {10: "the port went away (end of file on the device)",
            11: "the port went away (hang-up: device unplugged or closed)", 12: "read failed"}

    def __init__(self, link: Link):
        import fcntl

        self.link = link
        fd = link.fd
        r, w = os.pipe()
        try:
            fcntl.fcntl(w, getattr(fcntl, "F_SETPIPE_SZ", 1031), self.PIPE_BYTES)
        except OSError:
            pass  # a smaller pipe (its default 64 KiB) still beats the port's buffer
        parent = os.getpid()
        import warnings

        with warnings.catch_warnings():
            # Python 3.12+ warns about fork in a process with threads (tests run the logger in one): the child
            # only selects, reads and writes file descriptors, and glibc's fork resets the allocator's locks.
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
        if pid == 0:  # the child: copy until the port or the parent goes away
            code = 1
            try:
                # Only the port and the pipe: another end of the port held here (a pty master in a test, a
                # file) must not stay open in the child, or the port would never hang up.
                keep = {0, 1, 2, fd, w}
                try:
                    fds = [int(x) for x in os.listdir("/proc/self/fd")]
                except OSError:
                    fds = list(range(3, 1024))
                for k in fds:
                    if k not in keep:
                        try:
                            os.close(k)
                        except OSError:
                            pass
                try:
                    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
                    signal.signal(signal.SIGTERM, signal.SIG_DFL)
                except ValueError:
                    pass  # (forked from a thread that Python does not take as the main one)
                code = _copy_port(fd, w, parent)
            finally:
                os._exit(code)
        os.close(w)
        self.pid = pid
        self.r = r
        self.pbuf = bytearray()           # pipe bytes not yet parsed into records
        self.chunks: List[tuple] = []     # (bytes, wall, mono) parsed, not yet taken
        self.end: Optional[BaseException] = None
        self.done = False

    def _reap(self, block: bool) -> None:
        if self.done:
            return
        try:
            pid, status = os.waitpid(self.pid, 0 if block else os.WNOHANG)
        except ChildProcessError:
            pid, status = self.pid, 0
        if pid == 0:
            return
        self.done = True
        code = os.waitstatus_to_exitcode(status)
        why = self.ENDS.get(code, f"the port reader ended ({code})")
        self.end = EndOfStream(f"{self.link.name}: {why}")

    def _parse(self, data: bytes) -> None:
        pb = self.pbuf
        pb += data
        k = 0
        n = len(pb)
        while n - k >= _REC.size:
            wall, mono, m = _REC.unpack_from(pb, k)
            if n - k - _REC.size < m:
                break
            self.chunks.append((bytes(pb[k + _REC.size:k + _REC.size + m]), wall, mono))
            k += _REC.size + m
        del pb[:k]

    def _read_pipe(self, timeout: float) -> bool:
        """Read what the pipe has within timeout into self.chunks; False at its end (the child is gone)."""
        import select

        r, _, _ = select.select([self.r], [], [], timeout)
        if not r:
            return True
        data = os.read(self.r, 4 << 20)
        if not data:
            return False
        self._parse(data)
        return True

    def _closed(self) -> None:
        os.close(self.r)
        self.r = -1
        self._reap(block=True)
        if self.end is None:
            self.end = EndOfStream(f"{self.link.name}: the port reader ended")

    def take(self, timeout: float):
        """What the pipe brings within `timeout` s (early at DECODE_BYTES): bytes and marks, as Reader.take."""
        deadline = time.monotonic() + timeout
        while self.r >= 0 and sum(len(c[0]) for c in self.chunks) < DECODE_BYTES:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            if not self._read_pipe(left):
                self._closed()
        if self.chunks:
            chunks = list(self.chunks)
            self.chunks.clear()
            return _join(chunks)
        if self.r < 0 and self.end is not None:
            raise self.end
        return b"", []

    def stop(self) -> None:
        """End the child and keep what it had copied: the pipe is read to its end."""
        if not self.done:
            try:
                os.kill(self.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        if self.r >= 0:
            try:
                while True:
                    data = os.read(self.r, 4 << 20)
                    if not data:
                        break
                    self._parse(data)
            except OSError:
                pass
            os.close(self.r)
            self.r = -1
        self._reap(block=True)
        self.end = None  # stopped on purpose: not an end of stream


_REC = struct.Struct("<ddI")


def _join(chunks: List[tuple]):
    """(bytes, [(end offset, wall, mono), ...]) of chunks (bytes, wall, mono)."""
    marks = []
    end = 0
    for data, wall, mono in chunks:
        end += len(data)
        marks.append((end, wall, mono))
    return b"".join(c[0] for c in chunks), marks


def _copy_port(fd: int, w: int, parent: int) -> int:
    """The ForkReader child's loop: port -> pipe."""
    import select

    while True:
        try:
            r, _, _ = select.select([fd], [], [], 0.5)
        except (InterruptedError, KeyboardInterrupt):
            continue
        except OSError:
            return 12
        if os.getppid() != parent:
            return 0
        if not r:
            continue
        try:
            data = os.read(fd, 1 << 16)
        except BlockingIOError:
            continue
        except OSError as e:
            return 11 if e.errno == errno.EIO else 12
        if not data:
            return 10
        got = len(data)
        data = _REC.pack(time.time(), time.monotonic(), got) + data
        try:
            while data:
                data = data[os.write(w, data):]
        except OSError:  # the parent went away (EPIPE)
            return 0
        if got < READ_GATHER_BYTES:
            # A trickle: let it gather (fewer, larger reads, and the CPU left to the device's side on a busy
            # machine); a frame's arrival time is then late by at most READ_GATHER_S.
            time.sleep(READ_GATHER_S)


def _reader_for(link: Link):
    """A ForkReader for a device node on Linux, else the thread Reader."""
    if isinstance(getattr(link, "fd", None), int) and link.kind == "port" and sys.platform.startswith("linux") \
            and hasattr(os, "fork") and os.environ.get("ORIENT_LOG_READER") != "thread":
        try:
            return ForkReader(link)
        except OSError:
            pass
    return Reader(link)


def run_log(link: Link, path: str, duration: Optional[float] = None, count: Optional[int] = None,
            status_every: float = 1.0, quiet: bool = False, force: bool = False, on_restart: str = "continue",
            sinks: Sequence = (), writer_class=None) -> int:
    """Log until duration/count/end of stream/Ctrl-C. Returns the exit code (orient.link EXIT_*).
    ``writer_class`` replaces LogWriter (orient.mcapio.McapLogWriter for --format mcap)."""
    try:
        writer = (writer_class or LogWriter)(path, link.name, force)
    except OutputError as e:
        print(f"orient log: {e}", file=sys.stderr)
        link.close()
        return L.EXIT_ERROR
    except OSError as e:
        print(f"orient log: cannot create {path}.part: {e.strerror or e}", file=sys.stderr)
        link.close()
        return L.EXIT_ERROR
    dec = Decoder()
    logger = Logger(writer, on_restart, sinks, limit=count)
    t0 = time.monotonic()
    last_status = t0
    reason = "done"
    ended = None   # "complete" / "cut" / "stopped"
    old_term = None
    tty = sys.stderr.isatty()
    nbytes = 0
    head = b""
    buf = bytearray()
    marks: list = []  # (end offset in buf, wall, mono) per read
    last_decode = t0
    frames_t0, frames_n0, rate = t0, 0, 0.0

    def on_term(signum, frame):
        raise Stop()

    def add(data: bytes, mk: list) -> None:
        nonlocal nbytes, head
        if len(head) < 48:
            head += data[:48 - len(head)]
        base = len(buf)
        marks.extend((base + e, w, m) for e, w, m in mk)
        buf.extend(data)
        nbytes += len(data)

    def decode() -> None:
        nonlocal buf, marks, last_decode
        last_decode = time.monotonic()
        if not buf:
            return
        data, mk = bytes(buf), marks
        buf, marks = bytearray(), []
        held = dec.pending
        res = dec.feed_bulk(data)
        logger.feed(res, time.time(), last_decode, _frame_times(data, held, mk, res))

    try:
        old_term = signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not the main thread (tests may run the logger in a thread)
        old_term = None
    old_switch = sys.getswitchinterval()
    sys.setswitchinterval(min(old_switch, 0.001))  # the reader thread gets the GIL back within 1 ms
    reader = _reader_for(link)
    try:
        while True:
            now = time.monotonic()
            if duration is not None and now - t0 >= duration:
                reason = f"duration of {duration:g} s reached"
                ended = "complete"
                break
            if count is not None and logger.rows >= count:
                reason = f"{count} rows logged"
                ended = "complete"
                break
            if logger.stop_at_restart:
                reason = "the device restarted"
                ended = "restart"
                break
            try:
                data, mk = reader.take(DECODE_PERIOD_S)
            except EndOfStream as e:
                reason = str(e)
                decode()  # what came before the end (it may announce the end)
                ended = "complete" if (link.kind != "port" or logger.end_announced) else "cut"
                break
            if not data:
                logger.finish()  # the link is quiet: the instant held for its partner frame is complete
            else:
                add(data, mk)
            now = time.monotonic()
            if buf:
                decode()
                if nbytes >= L.NOT_PROTOCOL_BYTES and dec.counters.frames_ok == 0 and \
                        dec.pending + dec.counters.garbage_bytes >= L.NOT_PROTOCOL_BYTES:
                    reason = "no valid frame"
                    ended = "not_protocol"
                    break
            if writer.error:
                break
            if now - writer.last_flush >= FLUSH_PERIOD_S:
                writer.flush()
            if not quiet and now - last_status >= status_every:
                last_status = now
                c = dec.counters
                if now - frames_t0 >= 1.0:
                    rate = (c.frames_ok - frames_n0) / (now - frames_t0)
                    frames_t0, frames_n0 = now, c.frames_ok
                line = (f"{logger.rows} rows  {rate:7.1f} frames/s  dropped {c.dropped_frames}  CRC errors "
                        f"{c.bad_crc}  garbage {c.garbage_bytes} B")
                if tty:
                    print(f"\r\033[K{line}", end="", file=sys.stderr, flush=True)
                else:
                    print(line, file=sys.stderr, flush=True)
    except (KeyboardInterrupt, Stop):
        reason = "interrupted"
        ended = "complete" if duration is None and count is None else "cut"
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
        reader.stop()
        sys.setswitchinterval(old_switch)
        try:
            try:
                add(*reader.take(0))
            except BaseException:
                pass  # the end was already seen, or the log was stopped: what was read is in buf
            decode()
            logger.finish()
        finally:
            writer.close()
            for sk in sinks:
                try:
                    sk.close()
                except Exception as e:  # a sink's failure must not lose the file
                    print(f"orient log: closing {type(sk).__name__} failed: {e}", file=sys.stderr)
            link.close()
    c = dec.counters
    if not quiet and tty:
        print(file=sys.stderr)
    where = writer.final_path
    msg = (f"orient log: {reason}; {writer.rows_on_disk} rows in {where} ({c.frames_ok} frames, dropped "
           f"{c.dropped_frames}, CRC errors {c.bad_crc}, other bad frames {c.rejected - c.bad_crc}, garbage "
           f"{c.garbage_bytes} B); {nbytes} B read")
    if logger.segment:
        msg += f"; {logger.segment} device restart(s): " + "; ".join(logger.restarts)
    if logger.late:
        msg += f"; {logger.late} late rows (behind rows already written) not written"
    if logger.invalid_q or logger.invalid_other:
        msg += (f"; {logger.invalid_q} rows with an invalid quaternion and {logger.invalid_other} with a non-finite "
                f"value (left empty, flagged in column invalid)")
    print(msg, file=sys.stderr)
    if writer.error:
        print(f"orient log: {writer.error}; the rows written so far are kept in {where}", file=sys.stderr)
        return L.EXIT_ERROR
    if nbytes and c.frames_ok == 0:
        print(f"orient log: {not_protocol_text(link.name, nbytes, dec, head)}", file=sys.stderr)
        return L.EXIT_NOT_PROTOCOL
    if ended == "restart":
        return L.EXIT_RESTART
    if ended == "cut":
        print(f"orient log: cut short ({reason}) before the requested "
              f"{'duration' if duration is not None else ('count' if count is not None else 'end')}; "
              f"the rows received are kept", file=sys.stderr)
        return L.EXIT_CUT_SHORT
    if c.dropped_frames or logger.late:
        print(f"orient log: data lost: {c.dropped_frames} frames missing by sequence number, {logger.late} late "
              f"rows not written", file=sys.stderr)
        return L.EXIT_DATA_LOST
    return L.EXIT_OK


def _frame_times(data: bytes, held: int, marks: list, res):
    """(orientation, samples, messages) arrival times, (N, 2) arrays of (wall, mono), of the frames of ``res`` =
    ``Decoder.feed_bulk(data)``: a frame arrived with the read that brought its delimiter. ``held``: the decoder's
    pending bytes before the call (then its first frame, index -1, completes the held one and the others are counted
    from the second delimiter on, as orient.protocol._feed_bulk does). None without marks."""
    if not marks:
        return None
    z = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == 0)
    if not len(z):
        return None
    ends = np.fromiter((m[0] for m in marks), dtype=np.int64, count=len(marks))
    tm = np.array([(m[1], m[2]) for m in marks], dtype=np.float64)
    shift = 1 if held else 0

    def at(ix) -> np.ndarray:
        ix = np.asarray(ix, dtype=np.int64)
        k = np.clip(np.where(ix < 0, 0, ix + shift), 0, len(z) - 1)
        c = np.clip(np.searchsorted(ends, z[k], side="right"), 0, len(tm) - 1)
        return tm[c]

    return at(res.orientation_index), at(res.samples_index), at(res.messages_index)


def not_protocol_text(name: str, nbytes: int, dec: Decoder, head: bytes) -> str:
    """Why a stream of bytes without one valid frame is not the protocol, and what to check."""
    c = dec.counters
    delim = "not one frame delimiter (0x00)" if c.garbage_bytes == 0 and not c.oversize and dec.pending == nbytes \
        else f"{c.rejected} rejected frames"
    text = head.decode("ascii", "replace")
    printable = sum(ch.isprintable() or ch in "\r\n\t" for ch in text) >= 0.9 * max(1, len(text))
    if printable:
        looks = f"it looks like text ({text.strip()[:40]!r}...): is the device in --format text?"
    else:
        looks = "is the baud rate right (--baud, default 921600) and is this the Orient device?"
    return f"{name}: {nbytes} bytes but no valid Orient frame in them ({delim}); {looks}"
