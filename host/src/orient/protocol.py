# SPDX-License-Identifier: MIT
"""Orient wire protocol, version 1 (docs/PROTOCOL.md): decoder, encoder and a vectorized bulk decoder.

Frames on the wire are ``COBS(packet) 0x00`` with ``packet = header body crc``; header ``version:u8 type:u8 seq:u16
timestamp_us:u64``, CRC-32 (zlib's) over header+body, little-endian throughout.

- :class:`Decoder` is incremental: ``feed(bytes) -> list[Message]`` for any chunking of the stream. It
  resynchronizes at every 0x00, counts every rejected frame by reason (:class:`Counters`) and tracks sequence
  numbers (gaps = dropped frames, duplicates, late = reordered frames). It never raises on input bytes.
- :func:`decode_bulk` / :func:`decode_orientation_array` decode a whole byte buffer with numpy: frames are split at
  the zeros, grouped by length, COBS is undone with a pointer chase over all frames of one length at once and the
  CRC is computed with one lookup table per byte position (CRC-32 is affine over GF(2), so the CRC of a fixed-length
  message is the XOR of per-position contributions). ORIENTATION and SAMPLE frames come back as numpy structured
  arrays, everything else as messages. It accepts exactly what :class:`Decoder` accepts and counts the same way.
- :class:`Encoder` builds frames (COMMAND for the host; the device-side messages for tests and simulations).

Quaternions are scalar first (w, x, y, z), body->world ENU; SI units (../shared/CONVENTIONS.md).
"""
from __future__ import annotations

import struct
import time
import zlib
from dataclasses import dataclass, field, fields
from functools import lru_cache
from typing import Iterable, Optional, Sequence, Tuple, Union

import numpy as np

VERSION = 1
HEADER_SIZE = 12
CRC_SIZE = 4
MIN_PACKET = HEADER_SIZE + CRC_SIZE
MAX_PACKET = 250
# PROTOCOL.md "Receiving", rule 1: more than 252 bytes between delimiters is oversize (251 for the largest
# packet plus one byte of slack for a non-canonical encoder).
MAX_ENCODED = 252
MAX_TEXT = 200

# Message types.
ORIENTATION = 0x01
SAMPLE = 0x02
STATUS = 0x03
COMMAND = 0x10
REPLY = 0x11
TEXT = 0x12
TYPE_NAMES = {ORIENTATION: "ORIENTATION", SAMPLE: "SAMPLE", STATUS: "STATUS", COMMAND: "COMMAND",
              REPLY: "REPLY", TEXT: "TEXT"}

# ORIENTATION content bits.
CONTENT_EULER = 1 << 0
CONTENT_BIAS = 1 << 1
CONTENT_UNCERTAINTY = 1 << 2
ORIENTATION_CONTENT_MASK = 0x07
# SAMPLE content bits.
SAMPLE_GYRO = 1 << 0
SAMPLE_ACC = 1 << 1
SAMPLE_MAG = 1 << 2
SAMPLE_CONTENT_MASK = 0x07

MODES = {0: "gyro", 1: "6d", 2: "9d"}
MODE_IDS = {v: k for k, v in MODES.items()}

# Estimator flags (same bits as ORIENT_AHRS_* in firmware/core/include/orient/ahrs.h).
FLAG_NAMES = ("initialized", "rest", "acc_rejected", "mag_rejected", "mag_used", "gap", "bad_input")

# Commands (PROTOCOL.md, COMMAND and REPLY).
CMD_START = 0x01
CMD_STOP = 0x02
CMD_SET_RATE = 0x03
CMD_SET_CONTENT = 0x04
CMD_RESET_ORIENTATION = 0x05
CMD_ZERO_HEADING = 0x06
CMD_CALIBRATE_GYRO = 0x07
CMD_SET_MOUNTING = 0x08
CMD_SET_CALIBRATION = 0x09
CMD_GET_VERSION = 0x0A
CMD_GET_CONFIG = 0x0B
CMD_SET_MODE = 0x0C
CMD_GET_STATUS = 0x0D
COMMAND_NAMES = {CMD_START: "START", CMD_STOP: "STOP", CMD_SET_RATE: "SET_RATE", CMD_SET_CONTENT: "SET_CONTENT",
                 CMD_RESET_ORIENTATION: "RESET_ORIENTATION", CMD_ZERO_HEADING: "ZERO_HEADING",
                 CMD_CALIBRATE_GYRO: "CALIBRATE_GYRO", CMD_SET_MOUNTING: "SET_MOUNTING",
                 CMD_SET_CALIBRATION: "SET_CALIBRATION", CMD_GET_VERSION: "GET_VERSION",
                 CMD_GET_CONFIG: "GET_CONFIG", CMD_SET_MODE: "SET_MODE", CMD_GET_STATUS: "GET_STATUS"}

REPLY_OK = 0
REPLY_STATUS_NAMES = {0: "OK", 1: "UNKNOWN_COMMAND", 2: "BAD_ARGUMENT", 3: "FAILED", 4: "BUSY"}

_HEADER = struct.Struct("<BBHQ")
_CRC = struct.Struct("<I")
_STATUS = struct.Struct("<IffIIIIIIIHBB3BB")
STATUS_BODY_SIZE = _STATUS.size  # 48
assert STATUS_BODY_SIZE == 48

# Sequence tracking: a frame at most this many numbers behind the newest is late (reordered); one further behind
# means the sender restarted its counter.
SEQ_WINDOW = 1024
# A frame repeating the seq and timestamp of one at most this many numbers behind the newest is a duplicate (a link
# that sent it twice). Further behind, the same seq and timestamp again is a sender that started over and sends
# what it sent before (a restarted device replaying a trace): a restart, not a duplicate to drop.
DUP_WINDOW = 64


def orientation_body_size(content: int) -> int:
    """ORIENTATION body length for a content byte (PROTOCOL.md: 20, +12 EULER, +12 BIAS, +8 UNCERTAINTY)."""
    return 20 + 12 * (content & 1) + 12 * ((content >> 1) & 1) + 8 * ((content >> 2) & 1)


def sample_body_size(content: int) -> int:
    """SAMPLE body length for a content byte: 2 + 12 per vector present."""
    return 2 + 12 * ((content & 1) + ((content >> 1) & 1) + ((content >> 2) & 1))


# --------------------------------------------------------------------------------------------------------------
# COBS (Cheshire & Baker, "Consistent Overhead Byte Stuffing", IEEE/ACM Trans. Networking 7(2), 1999)

def cobs_encode(data: bytes) -> bytes:
    """COBS-encode ``data`` (no delimiter added). The result contains no zero byte."""
    out = bytearray()
    block = bytearray()
    full = False  # the last block was a full 254-byte run (code 0xFF, no zero implied after it)
    for b in data:
        if b == 0:
            out.append(len(block) + 1)
            out += block
            block.clear()
            full = False
        else:
            block.append(b)
            full = False
            if len(block) == 254:
                out.append(0xFF)
                out += block
                block.clear()
                full = True
    if not full:  # canonical: no empty block after a full run that ends the data
        out.append(len(block) + 1)
        out += block
    return bytes(out)


def cobs_decode(enc: bytes) -> Optional[bytes]:
    """Undo COBS on one frame (without its delimiter); None if it is not a valid encoding (a zero byte inside,
    or a block that runs past the end)."""
    if b"\0" in enc:
        return None
    out = bytearray()
    i = 0
    n = len(enc)
    while i < n:
        code = enc[i]
        if code == 0:
            return None
        j = i + code
        if j > n:
            return None
        out += enc[i + 1:j]
        if code != 0xFF and j < n:
            out.append(0)
        i = j
    return bytes(out)


# --------------------------------------------------------------------------------------------------------------
# Messages

@dataclass(frozen=True)
class Orientation:
    seq: int
    t_us: int
    content: int
    mode: int
    flags: int
    q: Tuple[float, float, float, float]
    euler: Optional[Tuple[float, float, float]] = None  # roll, pitch, yaw, rad
    bias: Optional[Tuple[float, float, float]] = None   # rad/s
    std: Optional[Tuple[float, float]] = None           # inclination, heading std, rad
    type = ORIENTATION

    @property
    def t(self) -> float:
        return self.t_us * 1e-6


@dataclass(frozen=True)
class Sample:
    seq: int
    t_us: int
    content: int
    gyr: Optional[Tuple[float, float, float]] = None  # rad/s
    acc: Optional[Tuple[float, float, float]] = None  # m/s^2
    mag: Optional[Tuple[float, float, float]] = None  # uT
    type = SAMPLE

    @property
    def t(self) -> float:
        return self.t_us * 1e-6


@dataclass(frozen=True)
class Status:
    seq: int
    t_us: int
    uptime_ms: int
    sample_rate_hz: float
    output_rate_hz: float
    samples: int
    dropped_samples: int
    missed_interrupts: int
    tx_dropped_frames: int
    cmd_crc_errors: int
    cmd_rejected: int
    bus_errors: int
    est_flags: int
    mode: int
    streaming: int
    fw_version: Tuple[int, int, int]
    type = STATUS

    @property
    def t(self) -> float:
        return self.t_us * 1e-6


@dataclass(frozen=True)
class Command:
    seq: int
    t_us: int
    cmd: int
    args: bytes
    type = COMMAND


@dataclass(frozen=True)
class Reply:
    seq: int
    t_us: int
    cmd: int
    status: int
    cmd_seq: int
    results: bytes
    type = REPLY

    @property
    def ok(self) -> bool:
        return self.status == REPLY_OK

    @property
    def status_name(self) -> str:
        return REPLY_STATUS_NAMES.get(self.status, f"status {self.status}")


@dataclass(frozen=True)
class Text:
    seq: int
    t_us: int
    text: str
    type = TEXT


Message = Union[Orientation, Sample, Status, Command, Reply, Text]


def _status_from(seq: int, t_us: int, body: bytes) -> Status:
    v = _STATUS.unpack(body)
    return Status(seq, t_us, *v[:13], tuple(v[13:16]))


def parse_reply_results(reply: Reply) -> dict:
    """The results of an OK reply as a dict (PROTOCOL.md table); raises ValueError if they have the wrong size."""
    r = reply.results
    cmd = reply.cmd
    if not reply.ok:
        return {}
    if cmd == CMD_SET_RATE:
        _need(r, 4, cmd)
        return {"hz": struct.unpack("<f", r)[0]}
    if cmd == CMD_CALIBRATE_GYRO:
        _need(r, 12, cmd)
        return {"bias": struct.unpack("<3f", r)}
    if cmd == CMD_GET_VERSION:
        _need(r, 20, cmd)
        return {"protocol": r[0], "fw": tuple(r[1:4]), "part": r[4:20].split(b"\0", 1)[0].decode("utf-8", "replace")}
    if cmd == CMD_GET_CONFIG:
        _need(r, 28, cmd)
        mode, content, samples, _res, rate, srate, qw, qx, qy, qz = struct.unpack("<BBBBff4f", r)
        return {"mode": mode, "content": content, "samples": samples, "rate_hz": rate, "sensor_rate_hz": srate,
                "mount_q": (qw, qx, qy, qz)}
    if cmd == CMD_GET_STATUS:
        _need(r, STATUS_BODY_SIZE, cmd)
        st = _status_from(reply.seq, reply.t_us, r)
        return {f.name: getattr(st, f.name) for f in fields(st) if f.name not in ("seq", "t_us")}
    if r:
        raise ValueError(f"reply to {COMMAND_NAMES.get(cmd, cmd)} carries {len(r)} unexpected result bytes")
    return {}


def _need(r: bytes, n: int, cmd: int) -> None:
    if len(r) != n:
        raise ValueError(f"reply to {COMMAND_NAMES.get(cmd, cmd)}: results are {len(r)} bytes, expected {n}")


# --------------------------------------------------------------------------------------------------------------
# Counters and sequence tracking

@dataclass
class Counters:
    """What a decoder saw. Rejected frames are counted once, by the first check they fail, in the order of
    PROTOCOL.md "Receiving" (oversize, bad COBS, packet length, CRC, version, type, body length)."""

    frames_ok: int = 0
    bad_cobs: int = 0
    bad_crc: int = 0
    bad_version: int = 0
    unknown_type: int = 0
    bad_length: int = 0        # shorter than 16 bytes, or body length not what type and content give
    oversize: int = 0          # longer than 253 bytes with delimiter; dropped undecoded
    garbage_bytes: int = 0     # bytes of every rejected frame (delimiters not counted)
    seq_gaps: int = 0          # times the sequence jumped forward by more than one
    dropped_frames: int = 0    # sequence numbers skipped and not (yet) received late
    duplicates: int = 0        # frames whose seq and timestamp were already received (dropped)
    reordered: int = 0         # frames that arrived after a later one (delivered)
    seq_resets: int = 0        # sequence fell back by more than SEQ_WINDOW: the sender restarted

    @property
    def rejected(self) -> int:
        return (self.bad_cobs + self.bad_crc + self.bad_version + self.unknown_type + self.bad_length
                + self.oversize)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


_NEVER = np.uint64(0xFFFFFFFFFFFFFFFF)    # no frame with this seq expected yet (before the first, after a reset)
_MISSING = np.uint64(0xFFFFFFFFFFFFFFFE)  # skipped by a gap: counted as dropped until it arrives late
_NEVER_I = int(_NEVER)
_MISSING_I = int(_MISSING)


class SeqTracker:
    """Classifies each accepted frame by its seq (u16, wrapping) and timestamp.

    Rules, with ``d = (seq - head) mod 65536`` and ``b = (head - seq) mod 65536`` for the newest seq ``head``:
    same seq and timestamp as a frame received within the last DUP_WINDOW numbers: duplicate (dropped);
    else ``1 <= d < 32768``: forward (``d > 1`` is a gap of ``d - 1`` dropped frames); else ``b < SEQ_WINDOW`` and
    that seq not yet received: a late frame (reordered, delivered; one counted as dropped is uncounted); else
    (far behind, or a seq received before with another timestamp, or with the same one further back than DUP_WINDOW)
    the sender restarted: seq_resets, tracking starts
    over from this frame. Only duplicates are withheld; every other valid frame is delivered.
    """

    def __init__(self, counters: Counters):
        self.c = counters
        self.head: Optional[int] = None
        self.seen = np.full(65536, _NEVER, dtype=np.uint64)  # timestamp received per seq, or _NEVER/_MISSING

    def _restart(self, seq: int, t_us: int) -> None:
        self.seen.fill(_NEVER)
        self.head = seq
        self.seen[seq] = t_us

    def update(self, seq: int, t_us: int) -> bool:
        """Account for one frame; True if it is to be delivered (False for a duplicate)."""
        c = self.c
        if self.head is None:
            self._restart(seq, t_us)
            return True
        head = self.head
        d = (seq - head) & 0xFFFF
        b = (head - seq) & 0xFFFF
        prev = int(self.seen[seq])
        if b < DUP_WINDOW and prev == t_us:
            c.duplicates += 1
            return False
        if 1 <= d < 32768:
            if d > 1:
                c.seq_gaps += 1
                c.dropped_frames += d - 1
                self._mark_missing(head, d - 1)
            self.seen[seq] = t_us
            self.head = seq
            return True
        if b < SEQ_WINDOW and prev in (_MISSING_I, _NEVER_I):
            c.reordered += 1
            if prev == _MISSING_I:
                c.dropped_frames -= 1
            self.seen[seq] = t_us
            return True
        c.seq_resets += 1
        self._restart(seq, t_us)
        return True

    def _mark_missing(self, head: int, count: int) -> None:
        idx = (head + 1 + np.arange(count)) & 0xFFFF
        self.seen[idx] = _MISSING

    def update_many(self, seq: np.ndarray, t_us: np.ndarray) -> np.ndarray:
        """:meth:`update` over arrays in stream order; returns the deliver mask. Runs of consecutive seqs are
        handled with numpy, only the frames around an irregularity one by one."""
        n = len(seq)
        keep = np.ones(n, dtype=bool)
        if n == 0:
            return keep
        seq = seq.astype(np.int64)
        t_us = t_us.astype(np.uint64)
        # Candidate irregularities: a frame whose seq is not its predecessor's + 1.
        step = np.empty(n, dtype=np.int64)
        step[0] = -1 if self.head is None else (seq[0] - self.head) & 0xFFFF
        step[1:] = (seq[1:] - seq[:-1]) & 0xFFFF
        irregular = np.flatnonzero(step != 1)
        i = 0
        k = 0  # index into irregular
        n_irr = len(irregular)
        while i < n:
            while k < n_irr and irregular[k] < i:
                k += 1
            nxt = irregular[k] if k < n_irr else n
            if nxt > i:
                # Frames i..nxt-1 each follow their predecessor by one, and the predecessor of i is the head
                # (it was delivered as the newest, see below), so they are all in order.
                self.seen[seq[i:nxt]] = t_us[i:nxt]
                self.head = int(seq[nxt - 1])
                i = nxt
                continue
            # Frame i is irregular: one by one until a frame becomes the head again.
            while i < n:
                keep[i] = self.update(int(seq[i]), int(t_us[i]))
                became_head = keep[i] and self.head == int(seq[i])
                i += 1
                if became_head:
                    break
        return keep


# --------------------------------------------------------------------------------------------------------------
# Scalar decoding

@lru_cache(maxsize=None)
def _orientation_struct(content: int) -> struct.Struct:
    return struct.Struct("<BBH4f" + "3f" * (content & 1) + "3f" * ((content >> 1) & 1) + "2f" * ((content >> 2) & 1))


@lru_cache(maxsize=None)
def _sample_struct(content: int) -> struct.Struct:
    return struct.Struct("<BB" + "3f" * ((content & 1) + ((content >> 1) & 1) + ((content >> 2) & 1)))


def parse_packet(pkt: bytes) -> Union[Tuple[int, int, int, bytes], str]:
    """Check a decoded packet; returns (type, seq, t_us, body) or the name of the counter it fails."""
    if not MIN_PACKET <= len(pkt) <= MAX_PACKET:
        return "bad_length"
    if zlib.crc32(pkt[:-CRC_SIZE]) != _CRC.unpack_from(pkt, len(pkt) - CRC_SIZE)[0]:
        return "bad_crc"
    version, mtype, seq, t_us = _HEADER.unpack_from(pkt, 0)
    if version != VERSION:
        return "bad_version"
    if mtype not in TYPE_NAMES:
        return "unknown_type"
    body = pkt[HEADER_SIZE:-CRC_SIZE]
    if not _body_length_ok(mtype, body):
        return "bad_length"
    return mtype, seq, t_us, body


def _body_length_ok(mtype: int, body: bytes) -> bool:
    n = len(body)
    if mtype == ORIENTATION:
        return n >= 1 and not body[0] & ~ORIENTATION_CONTENT_MASK & 0xFF and n == orientation_body_size(body[0])
    if mtype == SAMPLE:
        return n >= 1 and not body[0] & ~SAMPLE_CONTENT_MASK & 0xFF and n == sample_body_size(body[0])
    if mtype == STATUS:
        return n == STATUS_BODY_SIZE
    if mtype == COMMAND:
        return n >= 1
    if mtype == REPLY:
        return n >= 4
    if mtype == TEXT:
        return n <= MAX_TEXT
    return False


def message_from(mtype: int, seq: int, t_us: int, body: bytes) -> Message:
    """Build the message of a packet that passed :func:`parse_packet`."""
    if mtype == ORIENTATION:
        v = _orientation_struct(body[0]).unpack(body)
        content, mode, flags = v[0], v[1], v[2]
        q = v[3:7]
        i = 7
        euler = bias = std = None
        if content & CONTENT_EULER:
            euler = v[i:i + 3]
            i += 3
        if content & CONTENT_BIAS:
            bias = v[i:i + 3]
            i += 3
        if content & CONTENT_UNCERTAINTY:
            std = v[i:i + 2]
        return Orientation(seq, t_us, content, mode, flags, q, euler, bias, std)
    if mtype == SAMPLE:
        content = body[0]
        v = _sample_struct(content).unpack(body)
        i = 2
        vec = []
        for bit in (SAMPLE_GYRO, SAMPLE_ACC, SAMPLE_MAG):
            if content & bit:
                vec.append(v[i:i + 3])
                i += 3
            else:
                vec.append(None)
        return Sample(seq, t_us, content, *vec)
    if mtype == STATUS:
        return _status_from(seq, t_us, body)
    if mtype == COMMAND:
        return Command(seq, t_us, body[0], bytes(body[1:]))
    if mtype == REPLY:
        cmd, status, cmd_seq = struct.unpack_from("<BBH", body, 0)
        return Reply(seq, t_us, cmd, status, cmd_seq, bytes(body[4:]))
    return Text(seq, t_us, bytes(body).decode("utf-8", "replace"))


class Decoder:
    """Incremental stream decoder: ``feed`` any chunk of bytes, get the messages of the frames it completes."""

    def __init__(self) -> None:
        self.counters = Counters()
        self.seq = SeqTracker(self.counters)
        self._buf = bytearray()
        self._overflow = 0  # bytes dropped from an oversize frame still in progress

    def feed(self, data: Union[bytes, bytearray, memoryview]) -> list:
        out: list = []
        data = bytes(data)
        pos = 0
        n = len(data)
        c = self.counters
        while pos < n:
            z = data.find(b"\0", pos)
            if z < 0:
                self._append(data[pos:])
                break
            self._append(data[pos:z])
            pos = z + 1
            if self._overflow:
                c.oversize += 1
                c.garbage_bytes += self._overflow
                self._overflow = 0
                continue
            frame = bytes(self._buf)
            self._buf.clear()
            if frame:
                msg = self._frame(frame)
                if msg is not None:
                    out.append(msg)
        return out

    def _append(self, chunk: bytes) -> None:
        if self._overflow:
            self._overflow += len(chunk)
            return
        self._buf += chunk
        if len(self._buf) > MAX_ENCODED:
            # Never buffer more than one frame can hold: the rest of this frame is dropped as it arrives.
            self._overflow = len(self._buf)
            self._buf.clear()

    def _frame(self, frame: bytes) -> Optional[Message]:
        c = self.counters
        pkt = cobs_decode(frame)
        if pkt is None:
            c.bad_cobs += 1
            c.garbage_bytes += len(frame)
            return None
        r = parse_packet(pkt)
        if isinstance(r, str):
            setattr(c, r, getattr(c, r) + 1)
            c.garbage_bytes += len(frame)
            return None
        mtype, seq, t_us, body = r
        c.frames_ok += 1
        if not self.seq.update(seq, t_us):
            return None
        return message_from(mtype, seq, t_us, body)

    @property
    def pending(self) -> int:
        """Bytes of an unfinished frame held for the next feed."""
        return len(self._buf) + self._overflow

    # Bulk decoding with the same state (counters, sequence tracking, a partial frame carried between calls).
    def feed_bulk(self, data: Union[bytes, bytearray, memoryview, np.ndarray]) -> "BulkResult":
        """Like :meth:`feed`, vectorized: ORIENTATION and SAMPLE frames come back as structured arrays."""
        return _feed_bulk(self, data)


# --------------------------------------------------------------------------------------------------------------
# Encoding

def encode_frame(mtype: int, seq: int, t_us: int, body: bytes, version: int = VERSION) -> bytes:
    """One frame on the wire: COBS(header body crc) 0x00."""
    if not 0 <= seq <= 0xFFFF:
        raise ValueError(f"seq {seq} does not fit u16")
    if not 0 <= t_us < 1 << 64:
        raise ValueError(f"timestamp {t_us} us does not fit u64")
    pkt = _HEADER.pack(version, mtype, seq, t_us) + bytes(body)
    if len(pkt) + CRC_SIZE > MAX_PACKET:
        raise ValueError(f"packet of {len(pkt) + CRC_SIZE} bytes exceeds {MAX_PACKET}")
    pkt += _CRC.pack(zlib.crc32(pkt))
    return cobs_encode(pkt) + b"\0"


def _vec(v: Optional[Sequence[float]], n: int, what: str) -> bytes:
    if v is None:
        return b""
    v = tuple(float(x) for x in v)
    if len(v) != n:
        raise ValueError(f"{what} needs {n} values, got {len(v)}")
    return struct.pack(f"<{n}f", *v)


def orientation_body(q, euler=None, bias=None, std=None, mode: int = 2, flags: int = 1) -> bytes:
    content = (CONTENT_EULER if euler is not None else 0) | (CONTENT_BIAS if bias is not None else 0) | \
              (CONTENT_UNCERTAINTY if std is not None else 0)
    return (struct.pack("<BBH", content, mode, flags) + _vec(q, 4, "q") + _vec(euler, 3, "euler")
            + _vec(bias, 3, "bias") + _vec(std, 2, "std"))


def sample_body(gyr=None, acc=None, mag=None) -> bytes:
    content = (SAMPLE_GYRO if gyr is not None else 0) | (SAMPLE_ACC if acc is not None else 0) | \
              (SAMPLE_MAG if mag is not None else 0)
    return bytes([content, 0]) + _vec(gyr, 3, "gyr") + _vec(acc, 3, "acc") + _vec(mag, 3, "mag")


def status_body(uptime_ms=0, sample_rate_hz=0.0, output_rate_hz=0.0, samples=0, dropped_samples=0,
                missed_interrupts=0, tx_dropped_frames=0, cmd_crc_errors=0, cmd_rejected=0, bus_errors=0,
                est_flags=0, mode=2, streaming=1, fw_version=(0, 1, 0)) -> bytes:
    return _STATUS.pack(uptime_ms, sample_rate_hz, output_rate_hz, samples, dropped_samples, missed_interrupts,
                        tx_dropped_frames, cmd_crc_errors, cmd_rejected, bus_errors, est_flags, mode, streaming,
                        *fw_version, 0)


def reply_body(cmd: int, status: int, cmd_seq: int, results: bytes = b"") -> bytes:
    return struct.pack("<BBH", cmd, status, cmd_seq) + bytes(results)


class Encoder:
    """Builds frames with a running sequence number (one Encoder per sender)."""

    def __init__(self, seq: int = 0) -> None:
        self.seq = seq & 0xFFFF

    def frame(self, mtype: int, t_us: int, body: bytes) -> bytes:
        f = encode_frame(mtype, self.seq, t_us, body)
        self.seq = (self.seq + 1) & 0xFFFF
        return f

    def orientation(self, t_us: int, q, euler=None, bias=None, std=None, mode: int = 2, flags: int = 1) -> bytes:
        return self.frame(ORIENTATION, t_us, orientation_body(q, euler, bias, std, mode, flags))

    def sample(self, t_us: int, gyr=None, acc=None, mag=None) -> bytes:
        return self.frame(SAMPLE, t_us, sample_body(gyr, acc, mag))

    def status(self, t_us: int, **kw) -> bytes:
        return self.frame(STATUS, t_us, status_body(**kw))

    def reply(self, t_us: int, cmd: int, status: int, cmd_seq: int, results: bytes = b"") -> bytes:
        return self.frame(REPLY, t_us, reply_body(cmd, status, cmd_seq, results))

    def text(self, t_us: int, text: str) -> bytes:
        b = text.encode("utf-8")
        if len(b) > MAX_TEXT:
            raise ValueError(f"text of {len(b)} bytes exceeds {MAX_TEXT}")
        return self.frame(TEXT, t_us, b)

    def command(self, cmd: int, args: bytes = b"", t_us: Optional[int] = None) -> bytes:
        """A COMMAND frame; its seq (before the call: ``self.seq``) comes back in the REPLY as ``cmd_seq``."""
        if t_us is None:
            t_us = time.monotonic_ns() // 1000
        return self.frame(COMMAND, t_us, bytes([cmd]) + bytes(args))


def command_args(name: str, values: Sequence[str] = ()) -> Tuple[int, bytes]:
    """Command id and argument bytes from a name and text values (as typed on the command line).

    Raises ValueError naming the command and the problem for an unknown name or bad values."""
    key = name.strip().upper().replace("-", "_")
    ids = {v: k for k, v in COMMAND_NAMES.items()}
    if key not in ids:
        raise ValueError(f"unknown command {name!r}; known: {', '.join(n.lower() for n in ids)}")
    cmd = ids[key]
    vals = list(values)

    def floats(n: int) -> list:
        if len(vals) != n:
            raise ValueError(f"{key.lower()} takes {n} number(s), got {len(vals)}")
        try:
            return [float(v) for v in vals]
        except ValueError as e:
            raise ValueError(f"{key.lower()}: {e}") from None

    if cmd in (CMD_START, CMD_STOP, CMD_RESET_ORIENTATION, CMD_ZERO_HEADING, CMD_GET_VERSION, CMD_GET_CONFIG,
               CMD_GET_STATUS):
        floats(0)
        return cmd, b""
    if cmd == CMD_SET_RATE:
        return cmd, struct.pack("<f", *floats(1))
    if cmd == CMD_CALIBRATE_GYRO:
        return cmd, struct.pack("<f", *floats(1))
    if cmd == CMD_SET_MOUNTING:
        return cmd, struct.pack("<4f", *floats(4))
    if cmd == CMD_SET_MODE:
        if len(vals) != 1:
            raise ValueError("set_mode takes one of gyro, 6d, 9d")
        m = vals[0].lower()
        if m not in MODE_IDS:
            raise ValueError(f"set_mode: unknown mode {vals[0]!r} (gyro, 6d, 9d)")
        return cmd, bytes([MODE_IDS[m]])
    if cmd == CMD_SET_CONTENT:
        # set_content [euler,bias,std|none] [samples 0/1] [status_period_ms]
        if not 1 <= len(vals) <= 3:
            raise ValueError("set_content takes CONTENT (e.g. euler,bias,std or none) [SAMPLES 0|1] [STATUS_MS]")
        bits = 0
        for part in vals[0].lower().split(","):
            part = part.strip()
            if part in ("", "none", "q"):
                continue
            bit = {"euler": CONTENT_EULER, "bias": CONTENT_BIAS, "std": CONTENT_UNCERTAINTY}.get(part)
            if bit is None:
                raise ValueError(f"set_content: unknown content {part!r} (euler, bias, std)")
            bits |= bit
        try:
            samples = int(vals[1]) if len(vals) > 1 else 0
            period = int(vals[2]) if len(vals) > 2 else 1000
        except ValueError as e:
            raise ValueError(f"set_content: {e}") from None
        if samples not in (0, 1) or not 0 <= period <= 0xFFFF:
            raise ValueError("set_content: SAMPLES is 0 or 1 and STATUS_MS 0..65535")
        return cmd, struct.pack("<BBH", bits, samples, period)
    if cmd == CMD_SET_CALIBRATION:
        if len(vals) != 13:
            raise ValueError("set_calibration takes SENSOR (gyro|acc|mag) then 3 offsets and 9 matrix values")
        sensor = {"gyro": 0, "acc": 1, "mag": 2}.get(vals[0].lower())
        if sensor is None:
            raise ValueError(f"set_calibration: unknown sensor {vals[0]!r} (gyro, acc, mag)")
        vals = vals[1:]
        return cmd, bytes([sensor]) + struct.pack("<12f", *floats(12))
    raise AssertionError(cmd)  # every command id is handled above


# --------------------------------------------------------------------------------------------------------------
# Vectorized bulk decoding

ORIENTATION_DTYPE = np.dtype([("seq", "<u2"), ("t_us", "<u8"), ("content", "u1"), ("mode", "u1"),
                              ("flags", "<u2"), ("q", "<f4", (4,)), ("euler", "<f4", (3,)), ("bias", "<f4", (3,)),
                              ("std", "<f4", (2,))])
SAMPLE_DTYPE = np.dtype([("seq", "<u2"), ("t_us", "<u8"), ("content", "u1"), ("gyr", "<f4", (3,)),
                         ("acc", "<f4", (3,)), ("mag", "<f4", (3,))])


@dataclass
class BulkResult:
    """Bulk-decoded frames in stream order: ORIENTATION and SAMPLE as structured arrays (NaN where a field is
    not in the frame), everything else as messages; ``counters`` are the decoder's (cumulative)."""

    orientation: np.ndarray
    samples: np.ndarray
    messages: list
    counters: Counters
    orientation_index: np.ndarray = field(repr=False, default=None)  # stream position (frame number) per row
    samples_index: np.ndarray = field(repr=False, default=None)
    messages_index: np.ndarray = field(repr=False, default=None)


_CRC_TABLE = None
_CHUNK = 1 << 15  # frames per vectorized pass


def _crc_table() -> np.ndarray:
    global _CRC_TABLE
    if _CRC_TABLE is None:
        t = np.arange(256, dtype=np.uint32)
        for _ in range(8):
            t = np.where(t & 1, (t >> np.uint32(1)) ^ np.uint32(0xEDB88320), t >> np.uint32(1)).astype(np.uint32)
        _CRC_TABLE = t
    return _CRC_TABLE


@lru_cache(maxsize=None)
def _crc_position_tables(m: int) -> Tuple[np.ndarray, int]:
    """Tables T (m, 256) and constant c0 with crc32(msg) == c0 ^ XOR_j T[j, msg[j]] for every m-byte message.

    The CRC register update is linear over GF(2) apart from the init/final XOR, so a byte's contribution depends
    only on its value and on how many bytes follow it: the last byte contributes table[b], and each further byte
    after it passes that through one zero-byte register step c -> table[c & 0xff] ^ (c >> 8)."""
    table = _crc_table()
    out = np.empty((m, 256), dtype=np.uint32)
    c = table.copy()
    for j in range(m - 1, -1, -1):
        out[j] = c
        c = table[c & np.uint32(0xFF)] ^ (c >> np.uint32(8))
    return out, zlib.crc32(bytes(m))


@lru_cache(maxsize=8)
def _crc_pair_tables(m: int) -> np.ndarray:
    """Like _crc_position_tables for the m // 2 leading byte pairs read as little-endian u16 (64 Ki entries each)."""
    tables, _ = _crc_position_tables(m)
    v = np.arange(65536)
    return np.stack([tables[2 * k][v & 0xFF] ^ tables[2 * k + 1][v >> 8] for k in range(m // 2)])


def _crc_rows(pk: np.ndarray, m: int) -> np.ndarray:
    """CRC-32 of the first m bytes of each row of pk (n, >=m) uint8: one table lookup per byte (or byte pair, for
    many rows of a short length) and column, over columns made contiguous first."""
    n = len(pk)
    tables, c0 = _crc_position_tables(m)
    crc = np.full(n, c0, dtype=np.uint32)
    tmp = np.empty(n, dtype=np.uint32)
    j = 0
    if n >= 4096 and 2 <= m <= 64:
        pairs = _crc_pair_tables(m)
        words = np.ascontiguousarray(np.ascontiguousarray(pk[:, :m // 2 * 2]).view("<u2").T)
        for k in range(m // 2):
            np.take(pairs[k], words[k], out=tmp)
            crc ^= tmp
        j = m // 2 * 2
    if j < m:
        cols = np.ascontiguousarray(pk[:, j:m].T)
        for k in range(m - j):
            np.take(tables[j + k], cols[k], out=tmp)
            crc ^= tmp
    return crc


def _cobs_decode_rows(enc: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """COBS-decode n frames of the same length L (n, L) at once; returns (packets (n, L-1), valid (n,)).

    Only frames up to MAX_ENCODED bytes come here, so a valid frame never holds a 0xFF code (that would need 254
    data bytes after it) and decodes to exactly L-1 bytes: each code byte but the first stands for a zero. The
    pointer chase runs over all frames at once, one step per code byte, on the frames not yet at their end."""
    n, L = enc.shape
    flat = enc.reshape(-1)
    base = np.arange(n, dtype=np.int64) * L
    p = enc[:, 0].astype(np.int64)   # position of the next code byte, per frame
    zero_pos = []                    # flat positions in the packet array that are zeros
    active = np.flatnonzero(p < L)
    while len(active):
        pa = p[active]
        zero_pos.append(active * (L - 1) + (pa - 1))
        nxt = pa + flat[base[active] + pa]
        p[active] = nxt
        active = active[nxt < L]
    valid = p == L
    pk = enc[:, 1:].copy()
    if zero_pos:
        pk.reshape(-1)[np.concatenate(zero_pos)] = 0
    return pk, valid


def _le(pk: np.ndarray, off: int, nbytes: int, dtype) -> np.ndarray:
    return np.ascontiguousarray(pk[:, off:off + nbytes]).view(dtype).reshape(len(pk), -1)


def _feed_bulk(dec: Decoder, data) -> BulkResult:
    c = dec.counters
    if isinstance(data, np.ndarray):
        if data.dtype != np.uint8:
            raise TypeError(f"feed_bulk takes bytes or a uint8 array, not a {data.dtype} array")
        data = data.tobytes()
    else:
        data = bytes(data)
    # Complete what the decoder holds with the scalar path, so chunk boundaries are invisible.
    first_zero = data.find(b"\0")
    head_msgs: list = []
    if dec.pending and first_zero >= 0:
        head_msgs = dec.feed(data[:first_zero + 1])
        data = data[first_zero + 1:]
    elif first_zero < 0:
        head_msgs = dec.feed(data)
        data = b""
    buf = np.frombuffer(data, dtype=np.uint8)
    zeros = np.flatnonzero(buf == 0)
    tail = data[zeros[-1] + 1:] if len(zeros) else data
    starts = np.empty(len(zeros), dtype=np.int64)
    if len(zeros):
        starts[0] = 0
        starts[1:] = zeros[:-1] + 1
    lens = zeros - starts
    over = lens > MAX_ENCODED
    c.oversize += int(over.sum())
    c.garbage_bytes += int(lens[over].sum())
    lens_c = np.minimum(lens, MAX_ENCODED + 1).astype(np.uint16)
    counts = np.bincount(lens_c, minlength=MAX_ENCODED + 2)
    groups = [int(L) for L in np.flatnonzero(counts[1:MAX_ENCODED + 1]) + 1]
    if len(groups) == 1:
        order = np.flatnonzero(lens_c == groups[0])
        bounds = {groups[0]: (0, len(order))}
    else:
        order = np.argsort(lens_c, kind="stable")
        cum = np.concatenate([[0], np.cumsum(counts)])
        bounds = {L: (int(cum[L]), int(cum[L + 1])) for L in groups}

    acc_idx, acc_seq, acc_t = [], [], []
    o_parts, o_idx, s_parts, s_idx, m_parts = [], [], [], [], []
    for L in groups:
        lo, hi = bounds[L]
        windows = np.lib.stride_tricks.sliding_window_view(buf, L)
        # Chunks of frames small enough to stay in cache through the column passes below.
        for clo in range(lo, hi, _CHUNK):
            fidx = order[clo:min(hi, clo + _CHUNK)]
            enc = windows[starts[fidx]]
            pk, ok = _cobs_decode_rows(enc)
            bad = int((~ok).sum())
            c.bad_cobs += bad
            c.garbage_bytes += bad * L
            if not ok.all():
                pk, fidx = pk[ok], fidx[ok]
            P = L - 1
            n = len(pk)
            if n == 0:
                continue
            if not MIN_PACKET <= P <= MAX_PACKET:
                c.bad_length += n
                c.garbage_bytes += n * L
                continue
            crc = _crc_rows(pk, P - CRC_SIZE)
            good = crc == _le(pk, P - CRC_SIZE, 4, "<u4")[:, 0]
            c.bad_crc += int(n - good.sum())
            version, mtype = pk[:, 0], pk[:, 1]
            vbad = good & (version != VERSION)
            c.bad_version += int(vbad.sum())
            good &= ~vbad
            known = np.isin(mtype, list(TYPE_NAMES))
            c.unknown_type += int((good & ~known).sum())
            good &= known
            body = P - MIN_PACKET
            content = pk[:, HEADER_SIZE] if body >= 1 else np.zeros(n, np.uint8)
            o_ok = (mtype == ORIENTATION) & ((content & ~np.uint8(ORIENTATION_CONTENT_MASK)) == 0)
            o_ok &= (20 + 12 * (content & 1) + 12 * ((content >> 1) & 1) + 8 * ((content >> 2) & 1)) == body
            s_ok = (mtype == SAMPLE) & ((content & ~np.uint8(SAMPLE_CONTENT_MASK)) == 0)
            s_ok &= (2 + 12 * ((content & 1) + ((content >> 1) & 1) + ((content >> 2) & 1))) == body
            other_ok = {STATUS: body == STATUS_BODY_SIZE, COMMAND: body >= 1, REPLY: body >= 4, TEXT: body <= MAX_TEXT}
            len_ok = o_ok | s_ok
            for t, okt in other_ok.items():
                if okt:
                    len_ok |= mtype == t
            c.bad_length += int((good & ~len_ok).sum())
            good &= len_ok
            c.garbage_bytes += int(n - good.sum()) * L
            if body < 1:
                o_ok = s_ok = np.zeros(n, dtype=bool)
            o_ok &= good
            s_ok &= good
            rest = good & ~o_ok & ~s_ok
            all_good = bool(good.all())
            g = slice(None) if all_good else np.flatnonzero(good)
            acc_idx.append(fidx[g])
            acc_seq.append(_le(pk, 2, 2, "<u2")[g, 0])
            acc_t.append(_le(pk, 4, 8, "<u8")[g, 0])
            if o_ok.any():
                every = all_good and bool(o_ok.all())
                o_parts.append(_orientation_rows(pk if every else pk[o_ok]))
                o_idx.append(fidx if every else fidx[o_ok])
            if s_ok.any():
                every = all_good and bool(s_ok.all())
                s_parts.append(_sample_rows(pk if every else pk[s_ok]))
                s_idx.append(fidx if every else fidx[s_ok])
            for i in np.flatnonzero(rest):
                b = pk[i].tobytes()
                mt, sq, tu = b[1], int.from_bytes(b[2:4], "little"), int.from_bytes(b[4:12], "little")
                m_parts.append((int(fidx[i]), message_from(mt, sq, tu, b[HEADER_SIZE:-CRC_SIZE])))

    # Sequence tracking over all accepted frames in stream order; duplicates are dropped.
    if acc_idx:
        a_idx = np.concatenate(acc_idx)
        a_seq = np.concatenate(acc_seq)
        a_t = np.concatenate(acc_t)
        if len(a_idx) > 1 and not np.all(a_idx[1:] > a_idx[:-1]):
            srt = np.argsort(a_idx, kind="stable")
            a_idx, a_seq, a_t = a_idx[srt], a_seq[srt], a_t[srt]
        c.frames_ok += len(a_idx)
        keep = dec.seq.update_many(a_seq, a_t)
        dropped = a_idx[~keep]
    else:
        dropped = np.zeros(0, dtype=np.int64)

    def assemble(parts, idx, dtype):
        if not parts:
            return np.zeros(0, dtype=dtype), np.zeros(0, dtype=np.int64)
        arr = np.concatenate(parts) if len(parts) > 1 else parts[0]
        ix = np.concatenate(idx) if len(idx) > 1 else idx[0]
        if len(ix) > 1 and not np.all(ix[1:] > ix[:-1]):
            srt = np.argsort(ix, kind="stable")
            arr, ix = arr[srt], ix[srt]
        if len(dropped):
            k = ~np.isin(ix, dropped)
            arr, ix = arr[k], ix[k]
        return arr, ix

    orient_arr, orient_ix = assemble(o_parts, o_idx, ORIENTATION_DTYPE)
    sample_arr, sample_ix = assemble(s_parts, s_idx, SAMPLE_DTYPE)
    m_parts.sort(key=lambda p: p[0])
    dropped_set = set(dropped.tolist())
    m_parts = [p for p in m_parts if p[0] not in dropped_set]
    messages = [m for _, m in m_parts]
    m_ix = np.array([i for i, _ in m_parts], dtype=np.int64)

    if head_msgs:
        # Frames completed from the carried-over partial frame come first (index -1).
        orient_h = [m for m in head_msgs if isinstance(m, Orientation)]
        sample_h = [m for m in head_msgs if isinstance(m, Sample)]
        other_h = [m for m in head_msgs if not isinstance(m, (Orientation, Sample))]
        if orient_h:
            orient_arr = np.concatenate([orientation_array(orient_h), orient_arr])
            orient_ix = np.concatenate([np.full(len(orient_h), -1), orient_ix])
        if sample_h:
            sample_arr = np.concatenate([sample_array(sample_h), sample_arr])
            sample_ix = np.concatenate([np.full(len(sample_h), -1), sample_ix])
        messages = other_h + messages
        m_ix = np.concatenate([np.full(len(other_h), -1), m_ix]).astype(np.int64)
    if tail:
        dec._append(tail)
    return BulkResult(orient_arr, sample_arr, messages, c, orient_ix, sample_ix, m_ix)


def _orientation_rows(pk: np.ndarray) -> np.ndarray:
    """Structured rows from accepted ORIENTATION packets of one length (so one content value)."""
    n = len(pk)
    out = np.empty(n, dtype=ORIENTATION_DTYPE)
    out["seq"] = _le(pk, 2, 2, "<u2")[:, 0]
    out["t_us"] = _le(pk, 4, 8, "<u8")[:, 0]
    content = pk[:, 12]
    out["content"] = content
    out["mode"] = pk[:, 13]
    out["flags"] = _le(pk, 14, 2, "<u2")[:, 0]
    out["q"] = _le(pk, 16, 16, "<f4")
    for name in ("euler", "bias", "std"):
        out[name] = np.nan
    # Every row of one packet length has the same content value except for layouts of equal size
    # (EULER alone and BIAS alone are both 12 bytes), so place fields per distinct content value.
    cvs = [int(content[0])] if n and content.min() == content.max() else np.unique(content)
    for cv in cvs:
        rows = slice(None) if len(cvs) == 1 else np.flatnonzero(content == cv)
        sub = pk[rows]
        off = 32
        for bit, name, k in ((CONTENT_EULER, "euler", 3), (CONTENT_BIAS, "bias", 3),
                             (CONTENT_UNCERTAINTY, "std", 2)):
            if cv & bit:
                out[name][rows] = _le(sub, off, 4 * k, "<f4")
                off += 4 * k
    return out


def _sample_rows(pk: np.ndarray) -> np.ndarray:
    n = len(pk)
    out = np.empty(n, dtype=SAMPLE_DTYPE)
    out["seq"] = _le(pk, 2, 2, "<u2")[:, 0]
    out["t_us"] = _le(pk, 4, 8, "<u8")[:, 0]
    content = pk[:, 12]
    out["content"] = content
    for name in ("gyr", "acc", "mag"):
        out[name] = np.nan
    cvs = [int(content[0])] if n and content.min() == content.max() else np.unique(content)
    for cv in cvs:
        rows = slice(None) if len(cvs) == 1 else np.flatnonzero(content == cv)
        sub = pk[rows]
        off = 14
        for bit, name in ((SAMPLE_GYRO, "gyr"), (SAMPLE_ACC, "acc"), (SAMPLE_MAG, "mag")):
            if cv & bit:
                out[name][rows] = _le(sub, off, 12, "<f4")
                off += 12
    return out


def orientation_array(msgs: Iterable[Orientation]) -> np.ndarray:
    """Structured array (ORIENTATION_DTYPE) from Orientation messages."""
    msgs = list(msgs)
    out = np.zeros(len(msgs), dtype=ORIENTATION_DTYPE)
    for i, m in enumerate(msgs):
        out[i] = (m.seq, m.t_us, m.content, m.mode, m.flags, m.q, m.euler or (np.nan,) * 3,
                  m.bias or (np.nan,) * 3, m.std or (np.nan,) * 2)
    return out


def sample_array(msgs: Iterable[Sample]) -> np.ndarray:
    msgs = list(msgs)
    out = np.zeros(len(msgs), dtype=SAMPLE_DTYPE)
    nan3 = (np.nan,) * 3
    for i, m in enumerate(msgs):
        out[i] = (m.seq, m.t_us, m.content, m.gyr or nan3, m.acc or nan3, m.mag or nan3)
    return out


def decode_bulk(buffer) -> BulkResult:
    """Decode a whole captured byte stream (bytes, memoryview or uint8 array) with numpy."""
    return Decoder().feed_bulk(buffer)


def decode_orientation_array(buffer) -> np.ndarray:
    """The ORIENTATION frames of a byte buffer as a structured array (ORIENTATION_DTYPE), in stream order."""
    return decode_bulk(buffer).orientation


def encode_orientation_array(arr: np.ndarray, version: int = VERSION) -> bytes:
    """Frames for a structured ORIENTATION_DTYPE array, all of one content value, vectorized (COBS included).

    Used to generate large streams for benchmarks and tests; :class:`Encoder` is the reference it is tested
    against."""
    n = len(arr)
    if n == 0:
        return b""
    content = int(arr["content"][0])
    if np.any(arr["content"] != content) or content & ~ORIENTATION_CONTENT_MASK:
        raise ValueError("encode_orientation_array needs one valid content value for all rows")
    chunk = 1 << 16
    if n > chunk:
        return b"".join(encode_orientation_array(arr[i:i + chunk], version) for i in range(0, n, chunk))
    body = orientation_body_size(content)
    P = MIN_PACKET + body
    pk = np.zeros((n, P), dtype=np.uint8)
    pk[:, 0] = version
    pk[:, 1] = ORIENTATION
    pk[:, 2:4] = arr["seq"].astype("<u2").view(np.uint8).reshape(n, 2)
    pk[:, 4:12] = arr["t_us"].astype("<u8").view(np.uint8).reshape(n, 8)
    pk[:, 12] = content
    pk[:, 13] = arr["mode"]
    pk[:, 14:16] = arr["flags"].astype("<u2").view(np.uint8).reshape(n, 2)
    vals = [arr["q"].astype("<f4")]
    for bit, name in ((CONTENT_EULER, "euler"), (CONTENT_BIAS, "bias"), (CONTENT_UNCERTAINTY, "std")):
        if content & bit:
            vals.append(arr[name].astype("<f4"))
    fl = np.ascontiguousarray(np.concatenate(vals, axis=1))
    pk[:, 16:P - 4] = fl.view(np.uint8).reshape(n, -1)
    crc = _crc_rows(pk, P - 4)
    pk[:, P - 4:] = crc.astype("<u4").view(np.uint8).reshape(n, 4)
    # COBS for packets shorter than 254 bytes: the code byte before each block is the distance to the next zero
    # (or to the end).
    cols = np.arange(P, dtype=np.uint8)
    nz = np.where(pk == 0, cols, np.uint8(P))
    nxt = np.minimum.accumulate(nz[:, ::-1], axis=1)[:, ::-1]  # next zero at or after each column
    after = np.empty_like(nxt)  # next zero strictly after each column
    after[:, :-1] = nxt[:, 1:]
    after[:, -1] = P
    enc = np.empty((n, P + 2), dtype=np.uint8)
    enc[:, 0] = nxt[:, 0] + 1
    enc[:, 1:P + 1] = np.where(pk == 0, after - cols, pk)
    enc[:, P + 1] = 0
    return enc.tobytes()
