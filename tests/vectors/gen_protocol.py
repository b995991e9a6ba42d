#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Generate the shared wire-protocol test vectors in tests/vectors/protocol/ (docs/PROTOCOL.md).

An INDEPENDENT oracle: it uses only the standard library (struct, zlib.crc32 and a tiny COBS written here), never
the C protocol code or the host decoder (orient.protocol); both of those are tested against its output.
Deterministic (fixed seed): running it again gives byte-identical files.

    python3 tests/vectors/gen_protocol.py            # rewrite the files
    python3 tests/vectors/gen_protocol.py --check    # exit 1 if the files on disk differ from what it generates

Files (the format is repeated at the top of each file):
  cobs.txt     COBS encode/decode and CRC-32 cases (incl. the 254-byte run edge cases).
  frames.txt   one valid frame per line with its decoded fields (every message type and content combination).
  streams.txt  byte streams (garbage, resync, every rejection reason) with the frames a decoder must accept and
               the counters it must end with.
"""
import os
import random
import struct
import sys
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
OUTDIR = os.path.join(HERE, "protocol")

VERSION = 1
HEADER = struct.Struct("<BBHQ")  # version, type, seq, timestamp_us
MAX_PACKET = 250
MAX_ENCODED = 252  # the most bytes a frame may have between delimiters (COBS of 250 bytes is 251)

T_ORIENTATION, T_SAMPLE, T_STATUS, T_COMMAND, T_REPLY, T_TEXT = 0x01, 0x02, 0x03, 0x10, 0x11, 0x12
TYPE_NAMES = {T_ORIENTATION: "orientation", T_SAMPLE: "sample", T_STATUS: "status",
              T_COMMAND: "command", T_REPLY: "reply", T_TEXT: "text"}
STATUS = struct.Struct("<IffIIIIIIIHBB3BB")
assert STATUS.size == 48
COUNTERS = ["ok", "bad_cobs", "bad_crc", "bad_version", "unknown_type", "bad_length", "oversize",
            "garbage_bytes"]


# ---------------------------------------------------------------------------------------------- COBS, CRC
def cobs_encode(data):
    """COBS (Cheshire & Baker 1999), canonical form: a 254-byte run that ends the data gets no trailing 0x01."""
    out = bytearray()
    block = bytearray()
    for i, b in enumerate(data):
        if b == 0:
            out.append(len(block) + 1)
            out += block
            block.clear()
        else:
            block.append(b)
            if len(block) == 254:
                out.append(0xFF)
                out += block
                block.clear()
                if i == len(data) - 1:
                    return bytes(out)
    out.append(len(block) + 1)
    out += block
    return bytes(out)


def cobs_decode(enc):
    """Decode one frame (no delimiter). Raises ValueError on a zero byte or a block that runs past the end."""
    if not enc:
        raise ValueError("empty")
    out = bytearray()
    i, n = 0, len(enc)
    while i < n:
        code = enc[i]
        if code == 0 or i + code > n:
            raise ValueError("bad COBS")
        block = enc[i + 1:i + code]
        if 0 in block:
            raise ValueError("bad COBS")
        out += block
        i += code
        if code != 0xFF and i < n:
            out.append(0)
    return bytes(out)


def crc32(data):
    return zlib.crc32(data) & 0xFFFFFFFF


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


# ---------------------------------------------------------------------------------------------- messages
def packet(mtype, seq, ts, body, version=VERSION, crc_xor=0):
    p = HEADER.pack(version, mtype, seq, ts) + body
    return p + struct.pack("<I", crc32(p) ^ crc_xor)


def frame(mtype, seq, ts, body, **kw):
    return cobs_encode(packet(mtype, seq, ts, body, **kw)) + b"\x00"


def body_orientation(content, mode, flags, q, euler=None, bias=None, std=None):
    b = struct.pack("<BBH4f", content, mode, flags, *q)
    if content & 1:
        b += struct.pack("<3f", *euler)
    if content & 2:
        b += struct.pack("<3f", *bias)
    if content & 4:
        b += struct.pack("<2f", *std)
    return b


def body_sample(content, gyr=None, acc=None, mag=None):
    b = struct.pack("<BB", content, 0)
    for bit, v in ((1, gyr), (2, acc), (4, mag)):
        if content & bit:
            b += struct.pack("<3f", *v)
    return b


def fmt_f(v):
    return ",".join("%.9g" % f32(x) for x in v)


def fmt_hex(b):
    return b.hex() if b else "-"


# ---------------------------------------------------------------------------------------------- reference decoder
def body_ok(mtype, body):
    """True when the body has exactly the layout its type (and content bits) give."""
    n = len(body)
    if mtype == T_ORIENTATION:
        if n < 1 or body[0] & ~7:
            return False
        c = body[0]
        return n == 20 + 12 * (c & 1) + 12 * ((c >> 1) & 1) + 8 * ((c >> 2) & 1)
    if mtype == T_SAMPLE:
        if n < 1 or body[0] & ~7:
            return False
        return n == 2 + 12 * bin(body[0]).count("1")
    if mtype == T_STATUS:
        return n == 48
    if mtype == T_COMMAND:
        return n >= 1
    if mtype == T_REPLY:
        return n >= 4
    if mtype == T_TEXT:
        return n <= 200
    return False


def check_frame(enc):
    """Classify one frame (bytes between delimiters, non-empty): ('ok', packet) or (reason, None).
    The order of the checks is part of the protocol (docs/PROTOCOL.md, "Receiving")."""
    if len(enc) > MAX_ENCODED:
        return "oversize", None
    try:
        p = cobs_decode(enc)
    except ValueError:
        return "bad_cobs", None
    if len(p) < HEADER.size + 4 or len(p) > MAX_PACKET:
        return "bad_length", None
    if struct.unpack("<I", p[-4:])[0] != crc32(p[:-4]):
        return "bad_crc", None
    if p[0] != VERSION:
        return "bad_version", None
    if p[1] not in TYPE_NAMES:
        return "unknown_type", None
    if not body_ok(p[1], p[HEADER.size:-4]):
        return "bad_length", None
    return "ok", p


def decode_stream(stream):
    counters = dict.fromkeys(COUNTERS, 0)
    accepted = []
    for enc in stream.split(b"\x00")[:-1]:  # the tail after the last delimiter is still pending
        if not enc:
            continue
        reason, p = check_frame(enc)
        counters[reason] += 1
        if p is None:
            counters["garbage_bytes"] += len(enc)
        else:
            accepted.append(HEADER.unpack(p[:HEADER.size])[2])
    return accepted, counters


def fields(p):
    """The decoded fields of a valid packet, as key=value text."""
    version, mtype, seq, ts = HEADER.unpack(p[:HEADER.size])
    body = p[HEADER.size:-4]
    out = ["version=%d" % version, "type=%d" % mtype, "seq=%d" % seq, "ts=%d" % ts]
    if mtype == T_ORIENTATION:
        content, mode, flags = struct.unpack("<BBH", body[:4])
        out += ["content=%d" % content, "mode=%d" % mode, "flags=%d" % flags,
                "q=" + fmt_f(struct.unpack("<4f", body[4:20]))]
        off = 20
        for bit, name, k in ((1, "euler", 3), (2, "bias", 3), (4, "std", 2)):
            if content & bit:
                out.append(name + "=" + fmt_f(struct.unpack("<%df" % k, body[off:off + 4 * k])))
                off += 4 * k
    elif mtype == T_SAMPLE:
        content = body[0]
        out.append("content=%d" % content)
        off = 2
        for bit, name in ((1, "gyr"), (2, "acc"), (4, "mag")):
            if content & bit:
                out.append(name + "=" + fmt_f(struct.unpack("<3f", body[off:off + 12])))
                off += 12
    elif mtype == T_STATUS:
        v = STATUS.unpack(body)
        names = ["uptime_ms", "sample_rate_hz", "output_rate_hz", "samples", "dropped_samples",
                 "missed_interrupts", "tx_dropped_frames", "cmd_crc_errors", "cmd_rejected", "bus_errors",
                 "est_flags", "mode", "streaming"]
        for i, name in enumerate(names):
            out.append("%s=%s" % (name, fmt_f([v[i]]) if name.endswith("_hz") else "%d" % v[i]))
        out.append("fw_version=%d,%d,%d" % v[13:16])
    elif mtype == T_COMMAND:
        out += ["cmd=%d" % body[0], "args=" + fmt_hex(body[1:])]
    elif mtype == T_REPLY:
        cmd, status, cmd_seq = struct.unpack("<BBH", body[:4])
        out += ["cmd=%d" % cmd, "status=%d" % status, "cmd_seq=%d" % cmd_seq, "data=" + fmt_hex(body[4:])]
    elif mtype == T_TEXT:
        out.append("text=" + fmt_hex(body))
    return " ".join(out)


# ---------------------------------------------------------------------------------------------- cases
def rand_quat(rng):
    q = [rng.gauss(0, 1) for _ in range(4)]
    n = sum(x * x for x in q) ** 0.5
    return [f32(x / n) for x in q]


def rand_vec(rng, k, scale):
    return [f32(rng.uniform(-scale, scale)) for _ in range(k)]


def status_body(rng, **over):
    v = dict(uptime_ms=rng.randrange(1 << 32), sample_rate_hz=f32(rng.uniform(90, 1100)),
             output_rate_hz=f32(rng.choice([100.0, 200.0, 1000.0])), samples=rng.randrange(1 << 32),
             dropped_samples=rng.randrange(1000), missed_interrupts=rng.randrange(1000),
             tx_dropped_frames=rng.randrange(1 << 20), cmd_crc_errors=rng.randrange(100),
             cmd_rejected=rng.randrange(100), bus_errors=rng.randrange(100), est_flags=rng.randrange(128),
             mode=rng.randrange(3), streaming=rng.randrange(2), fw=(0, 1, 0))
    v.update(over)
    return STATUS.pack(v["uptime_ms"], v["sample_rate_hz"], v["output_rate_hz"], v["samples"],
                       v["dropped_samples"], v["missed_interrupts"], v["tx_dropped_frames"], v["cmd_crc_errors"],
                       v["cmd_rejected"], v["bus_errors"], v["est_flags"], v["mode"], v["streaming"],
                       *v["fw"], 0)


def frame_cases(rng):
    """(name, type, seq, ts, body) of valid frames."""
    cases = []
    seq = 0
    ts = 1_000_000

    def add(name, mtype, body, s=None, t=None):
        nonlocal seq, ts
        cases.append((name, mtype, seq if s is None else s, ts if t is None else t, body))
        seq += 1
        ts += 1000

    add("identity_quat_only", T_ORIENTATION, body_orientation(0, 1, 1, [1, 0, 0, 0]), s=0, t=0)
    for content in range(8):
        for mode in range(3):
            q = rand_quat(rng)
            add("content%d_mode%d" % (content, mode), T_ORIENTATION,
                body_orientation(content, mode, rng.randrange(128), q, rand_vec(rng, 3, 3.14159),
                                 rand_vec(rng, 3, 0.05), [f32(abs(x)) for x in rand_vec(rng, 2, 0.1)]))
    add("negative_w_and_exact_values", T_ORIENTATION,
        body_orientation(7, 2, 0x7F, [-0.5, 0.5, -0.5, 0.5], [0.25, -1.5, 3.0], [0.001, -0.002, 0.0],
                         [0.0078125, 0.125]))
    add("seq_wrap_max", T_ORIENTATION, body_orientation(0, 0, 0, rand_quat(rng)), s=65535)
    add("seq_wrapped_zero", T_ORIENTATION, body_orientation(0, 0, 0, rand_quat(rng)), s=0)
    add("ts_large", T_ORIENTATION, body_orientation(1, 1, 3, rand_quat(rng), rand_vec(rng, 3, 3)),
        t=(1 << 63) + 12345)
    # A frame whose packet has no zero byte at all (COBS then adds only its one overhead byte).
    for s in range(0x0101, 0xFFFF):
        b = body_orientation(0, 1, 0x0101, [f32(0.6), f32(0.48), f32(-0.64), f32(0.0001)])
        p = packet(T_ORIENTATION, s, 0x0102030405060708, b)
        if 0 not in p:
            add("no_zero_bytes", T_ORIENTATION, b, s=s, t=0x0102030405060708)
            break
    # Payload full of zero bytes (every float 0.0: each becomes a COBS block of its own).
    add("all_zero_floats", T_ORIENTATION, body_orientation(7, 0, 0, [0, 0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0]))
    for content in range(8):
        add("sample_content%d" % content, T_SAMPLE,
            body_sample(content, rand_vec(rng, 3, 34.9), rand_vec(rng, 3, 156.9), rand_vec(rng, 3, 4900)))
    add("sample_rest_level", T_SAMPLE, body_sample(3, [0, 0, 0], [0, 0, f32(9.80665)]))
    add("status_random", T_STATUS, status_body(rng))
    add("status_zero", T_STATUS, status_body(rng, uptime_ms=0, sample_rate_hz=0.0, output_rate_hz=0.0, samples=0,
                                             dropped_samples=0, missed_interrupts=0, tx_dropped_frames=0,
                                             cmd_crc_errors=0, cmd_rejected=0, bus_errors=0, est_flags=0, mode=0,
                                             streaming=0))
    add("status_max", T_STATUS, status_body(rng, uptime_ms=0xFFFFFFFF, samples=0xFFFFFFFF,
                                            tx_dropped_frames=0xFFFFFFFF, est_flags=0xFFFF, mode=2, streaming=1,
                                            fw=(255, 254, 253)))
    commands = [
        ("start", b"\x01"), ("stop", b"\x02"), ("set_rate", b"\x03" + struct.pack("<f", 200.0)),
        ("set_content", b"\x04" + struct.pack("<BBH", 7, 1, 1000)), ("reset_orientation", b"\x05"),
        ("zero_heading", b"\x06"), ("calibrate_gyro", b"\x07" + struct.pack("<f", 2.5)),
        ("set_mounting", b"\x08" + struct.pack("<4f", f32(0.70710677), 0, 0, f32(0.70710677))),
        ("set_calibration", b"\x09" + struct.pack("<B3f9f", 1, 0.1, -0.2, 0.3, 1.01, 0.002, 0, 0, 0.99, 0, 0, 0,
                                                   1.0)),
        ("get_version", b"\x0a"), ("get_config", b"\x0b"), ("set_mode", b"\x0c\x02"), ("get_status", b"\x0d"),
        ("unknown_cmd", b"\x7f\x01\x02"), ("set_rate_short_args", b"\x03\x00"),
    ]
    for name, body in commands:
        add("command_" + name, T_COMMAND, body)
    add("reply_ok_no_data", T_REPLY, struct.pack("<BBH", 1, 0, 7))
    add("reply_set_rate", T_REPLY, struct.pack("<BBHf", 3, 0, 0x1234, 200.0))
    add("reply_unknown", T_REPLY, struct.pack("<BBH", 0x7F, 1, 65535))
    add("reply_bad_argument", T_REPLY, struct.pack("<BBH", 3, 2, 9))
    add("reply_get_version", T_REPLY, struct.pack("<BBHB3B16s", 0x0A, 0, 3, 1, 0, 1, 0, b"mpu9250"))
    add("reply_get_config", T_REPLY, struct.pack("<BBHBBBBff4f", 0x0B, 0, 4, 1, 7, 1, 0, 100.0, 1000.0, 1, 0, 0, 0))
    add("reply_get_status", T_REPLY, struct.pack("<BBH", 0x0D, 0, 5) + status_body(rng))
    add("reply_calibrate_gyro", T_REPLY, struct.pack("<BBH3f", 7, 0, 6, f32(0.0012), f32(-0.0031), f32(0.0005)))
    add("text_empty", T_TEXT, b"")
    add("text_ascii", T_TEXT, b"orientd 0.1.0: imu mpu9250 at 0x68, 1000 Hz")
    add("text_utf8", T_TEXT, "bias 0.01 \u00b0/s, field 48 \u00b5T \u2713".encode("utf-8"))
    add("text_max_200", T_TEXT, bytes(rng.randrange(0x20, 0x7F) for _ in range(200)))
    return cases


def cobs_cases(rng):
    runs = {
        "empty": b"", "one_zero": b"\x00", "two_zeros": b"\x00\x00", "one_byte": b"\x11",
        "zero_x_zero": b"\x00\x11\x00", "x_zero": b"\x11\x22\x00\x33", "trailing_zero": b"\x11\x22\x33\x00",
        "run253": bytes(range(1, 254)), "run254": bytes(range(1, 255)),
        "run255": bytes(range(1, 256)), "zero_run254": b"\x00" + bytes(range(1, 255)),
        "run254_zero": bytes(range(1, 255)) + b"\x00", "run254_zero_x": bytes(range(1, 255)) + b"\x00\x01",
        "run508": bytes((i % 255) + 1 for i in range(508)), "run509": bytes((i % 255) + 1 for i in range(509)),
        "run254_run254_zero": bytes(range(1, 255)) * 2 + b"\x00",
        "all_zero_300": bytes(300),
    }
    for i in range(12):
        n = rng.randrange(1, 600)
        runs["random%d_len%d" % (i, n)] = bytes(rng.choice([0, 0, rng.randrange(1, 256)]) for _ in range(n))
    bad = {
        "code_past_end": b"\x05\x11\x22",
        "code_past_end_after_block": b"\x02\x11\x04\x22",
        "ff_block_short": b"\xff" + bytes(range(1, 100)),
        "zero_code": b"\x02\x11\x00\x22",
        "zero_in_block": b"\x04\x11\x00\x22",
    }
    crc = [("empty", b""), ("check_123456789", b"123456789"), ("one_zero", b"\x00"),
           ("ff_x4", b"\xff\xff\xff\xff"), ("quick_fox", b"The quick brown fox jumps over the lazy dog")]
    for i in range(6):
        n = rng.randrange(1, 300)
        crc.append(("random%d_len%d" % (i, n), bytes(rng.randrange(256) for _ in range(n))))
    return runs, bad, crc


def stream_cases(rng, valid):
    """(name, stream bytes, expected accepted seqs, expected counters)."""
    f = [frame(t, s, ts, b) for (_, t, s, ts, b) in valid]
    seqs = [s for (_, _, s, _, _) in valid]
    out = []

    def add(name, stream, accepted, **counts):
        c = dict.fromkeys(COUNTERS, 0)
        c.update(counts)
        c["ok"] = len(accepted)
        got_acc, got_c = decode_stream(stream)
        assert got_acc == accepted and got_c == c, (name, got_acc, got_c, accepted, c)
        out.append((name, stream, accepted, c))

    add("three_frames", f[1] + f[2] + f[3], seqs[1:4])
    add("leading_and_repeated_delimiters", b"\x00" + f[1] + b"\x00\x00" + f[2] + b"\x00", seqs[1:3])
    g = bytes(rng.randrange(1, 256) for _ in range(17))
    rg, _ = check_frame(g)
    add("garbage_then_delimiter_then_frames", g + b"\x00" + f[4] + f[5], seqs[4:6],
        **{rg: 1, "garbage_bytes": 17})
    # A receiver that starts mid-frame: the tail of a frame runs into the next one up to its delimiter.
    tail = f[6][len(f[6]) // 2:-1]
    merged = tail + f[7][:-1]
    reason, _ = check_frame(merged)
    add("starts_mid_frame", tail + f[7] + f[8], seqs[8:9], **{reason: 1, "garbage_bytes": len(merged)})
    g2 = bytes(rng.randrange(1, 256) for _ in range(40))
    r2, _ = check_frame(g2)
    add("garbage_between_frames", f[9] + b"\x00" + g2 + b"\x00" + f[10], [seqs[9], seqs[10]],
        **{r2: 1, "garbage_bytes": 40})
    add("zero_garbage_between_frames", f[9] + bytes(9) + f[10], [seqs[9], seqs[10]])
    bad_crc = frame(*valid[11][1:], crc_xor=0x00000100)
    add("bad_crc", f[10] + bad_crc + f[12], [seqs[10], seqs[12]], bad_crc=1, garbage_bytes=len(bad_crc) - 1)
    # One payload byte flipped on the wire (COBS still valid: the flipped byte stays non-zero).
    enc = bytearray(f[13])
    enc[8] = enc[8] ^ 0x40 if enc[8] ^ 0x40 else enc[8] ^ 0x41
    r, _ = check_frame(bytes(enc[:-1]))
    assert r in ("bad_crc", "bad_cobs")
    add("flipped_payload_byte", bytes(enc) + f[14], [seqs[14]], **{r: 1, "garbage_bytes": len(enc) - 1})
    trunc = f[15][:len(f[15]) // 2]
    r, _ = check_frame(trunc)
    add("truncated_frame", trunc + b"\x00" + f[16], [seqs[16]], **{r: 1, "garbage_bytes": len(trunc)})
    add("truncated_to_header", cobs_encode(packet(*valid[17][1:])[:12]) + b"\x00" + f[18], [seqs[18]],
        bad_length=1, garbage_bytes=len(cobs_encode(packet(*valid[17][1:])[:12])))
    v2 = frame(*valid[19][1:], version=2)
    add("wrong_version", v2 + f[20], [seqs[20]], bad_version=1, garbage_bytes=len(v2) - 1)
    v0 = frame(*valid[21][1:], version=0)
    add("version_zero", v0 + f[22], [seqs[22]], bad_version=1, garbage_bytes=len(v0) - 1)
    u = frame(0x7F, 100, 5, b"\x01\x02\x03")
    u2 = frame(0x04, 101, 5, b"")
    add("unknown_types", f[23] + u + u2 + f[24], [seqs[23], seqs[24]], unknown_type=2,
        garbage_bytes=len(u) + len(u2) - 2)
    bl = [frame(T_ORIENTATION, 200, 7, body_orientation(0, 1, 0, [1, 0, 0, 0]) + b"\x00" * 12),  # missing EULER
          frame(T_ORIENTATION, 201, 7, body_orientation(1, 1, 0, [1, 0, 0, 0], [0, 0, 0])[:-4]),  # short EULER
          frame(T_ORIENTATION, 202, 7, bytes([0x08]) + body_orientation(0, 1, 0, [1, 0, 0, 0])[1:]),  # bit3
          frame(T_SAMPLE, 203, 7, body_sample(3, [1, 2, 3], [4, 5, 6])[:-1]),
          frame(T_SAMPLE, 204, 7, bytes([0x10, 0])),  # reserved content bit
          frame(T_STATUS, 205, 7, status_body(rng)[:47]),
          frame(T_STATUS, 206, 7, status_body(rng) + b"\x00"),
          frame(T_COMMAND, 207, 7, b""),
          frame(T_REPLY, 208, 7, b"\x01\x00\x05"),
          frame(T_TEXT, 209, 7, b"x" * 201),
          frame(T_ORIENTATION, 210, 7, b"")]
    add("bad_lengths", f[25] + b"".join(bl) + f[26], [seqs[25], seqs[26]], bad_length=len(bl),
        garbage_bytes=sum(len(x) - 1 for x in bl))
    short = cobs_encode(b"\x01\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00")  # 15 bytes
    add("packet_15_bytes", short + b"\x00" + f[27], [seqs[27]], bad_length=1, garbage_bytes=len(short))
    big = bytes(rng.randrange(1, 256) for _ in range(300))
    add("oversize_300", f[28] + big + b"\x00" + f[29], [seqs[28], seqs[29]], oversize=1, garbage_bytes=300)
    # 253 bytes between delimiters: one more than any valid frame can have.
    b253 = bytes(rng.randrange(1, 256) for _ in range(253))
    add("oversize_253", b253 + b"\x00" + f[30], [seqs[30]], oversize=1, garbage_bytes=253)
    # A 251-byte packet (1 too long for any type) COBS-encodes to at most 252 bytes: not oversize, bad length.
    p251 = cobs_encode(packet(T_TEXT, 300, 1, bytes(235)))
    assert len(p251) <= MAX_ENCODED
    add("packet_251_bytes", p251 + b"\x00" + f[31], [seqs[31]], bad_length=1, garbage_bytes=len(p251))
    bc = b"\x09\x11\x22\x33"
    add("bad_cobs_code_past_end", f[32] + bc + b"\x00" + f[33], [seqs[32], seqs[33]], bad_cobs=1,
        garbage_bytes=4)
    # An unterminated frame at the end of the stream is still pending: nothing is counted for it yet.
    add("unterminated_tail", f[34] + f[35][:-1], [seqs[34]])
    # A bad frame of every kind in one stream, between good ones.
    mix = [f[36], g + b"\x00", f[37], bad_crc, f[38], v2, f[39], u, f[40], bl[0], f[41], big + b"\x00", f[42],
           bc + b"\x00", f[43]]
    c = dict(bad_crc=1, bad_version=1, unknown_type=1, bad_length=1, oversize=1, bad_cobs=1)
    c[rg] += 1
    c["garbage_bytes"] = 17 + len(bad_crc) - 1 + len(v2) - 1 + len(u) - 1 + len(bl[0]) - 1 + 300 + 4
    add("every_reason", b"".join(mix), seqs[36:44], **c)
    # Every valid frame back to back (sequence continuity and wrap are visible in the accepted list).
    add("all_valid_frames", b"".join(f), seqs)
    return out


# ---------------------------------------------------------------------------------------------- files
FRAMES_HEAD = """\
# Orient wire protocol v1 test vectors: valid frames (docs/PROTOCOL.md). Generated by tests/vectors/gen_protocol.py
# (an independent oracle: struct + zlib.crc32 + its own COBS); do not edit by hand.
# One case per line:   TYPE NAME : FRAME_HEX : FIELDS
#   TYPE   orientation | sample | status | command | reply | text
#   FRAME_HEX  the bytes on the wire, COBS-encoded, including the trailing 0x00 delimiter (lower-case hex)
#   FIELDS  space-separated key=value, always starting version= type= seq= ts= (ts = timestamp_us), then per type:
#     orientation: content= mode= flags= q=w,x,y,z [euler=r,p,y] [bias=x,y,z] [std=incl,heading] (present per content)
#     sample:      content= [gyr=x,y,z] [acc=x,y,z] [mag=x,y,z] (present per content)
#     status:      uptime_ms= sample_rate_hz= output_rate_hz= samples= dropped_samples= missed_interrupts=
#                  tx_dropped_frames= cmd_crc_errors= cmd_rejected= bus_errors= est_flags= mode= streaming=
#                  fw_version=major,minor,patch
#     command:     cmd= args=HEX     reply: cmd= status= cmd_seq= data=HEX     text: text=HEX (UTF-8 bytes)
#   Integers are decimal; floats are float32 values printed with %.9g (parse, round to float32, compare exactly);
#   HEX is lower-case hex, "-" when empty. Encoding the fields must give FRAME_HEX byte for byte (canonical COBS).
"""

STREAMS_HEAD = """\
# Orient wire protocol v1 test vectors: byte streams for the incremental decoder (docs/PROTOCOL.md, "Receiving").
# Generated by tests/vectors/gen_protocol.py; do not edit by hand.
# One case per line:   stream NAME : STREAM_HEX : accepted=SEQ,SEQ,... ok= bad_cobs= bad_crc= bad_version=
#                      unknown_type= bad_length= oversize= garbage_bytes=
#   accepted  the seq of every frame the decoder must accept, in order ("-" when none)
#   counters  the decoder's counters after the whole stream (a fresh decoder per line); bytes after the last 0x00
#             are an unterminated frame, still pending, and counted nowhere. Feeding the stream byte by byte or in
#             chunks of any size must give the same result.
"""

COBS_HEAD = """\
# Orient wire protocol v1 test vectors: COBS and CRC-32 (docs/PROTOCOL.md). Generated by tests/vectors/gen_protocol.py.
# One case per line:
#   cobs NAME : RAW_HEX : ENCODED_HEX    encode(RAW) == ENCODED (canonical, no delimiter) and decode(ENCODED) == RAW
#   cobs_bad NAME : ENCODED_HEX          decode must fail (zero byte inside, or a block that runs past the end)
#   crc32 NAME : DATA_HEX : CRC_HEX      CRC-32 as zlib.crc32, printed as 8 hex digits (big-endian text)
# HEX is lower-case hex, "-" when empty.
"""


def generate():
    rng = random.Random(20261213)
    runs, bad, crc = cobs_cases(rng)
    lines = [COBS_HEAD]
    for name, raw in runs.items():
        enc = cobs_encode(raw)
        assert cobs_decode(enc) == raw and 0 not in enc
        lines.append("cobs %s : %s : %s\n" % (name, fmt_hex(raw), fmt_hex(enc)))
    for name, enc in bad.items():
        try:
            cobs_decode(enc)
        except ValueError:
            pass
        else:
            raise AssertionError(name)
        lines.append("cobs_bad %s : %s\n" % (name, fmt_hex(enc)))
    for name, data in crc:
        lines.append("crc32 %s : %s : %08x\n" % (name, fmt_hex(data), crc32(data)))
    cobs_txt = "".join(lines)

    valid = frame_cases(rng)
    lines = [FRAMES_HEAD]
    for name, mtype, seq, ts, body in valid:
        fr = frame(mtype, seq, ts, body)
        reason, p = check_frame(fr[:-1])
        assert reason == "ok", (name, reason)
        assert len(fr) <= MAX_ENCODED + 1
        lines.append("%s %s : %s : %s\n" % (TYPE_NAMES[mtype], name, fr.hex(), fields(p)))
    frames_txt = "".join(lines)

    lines = [STREAMS_HEAD]
    for name, stream, accepted, c in stream_cases(rng, valid):
        acc = ",".join(str(s) for s in accepted) if accepted else "-"
        lines.append("stream %s : %s : accepted=%s %s\n" % (name, stream.hex(), acc,
                                                           " ".join("%s=%d" % (k, c[k]) for k in COUNTERS)))
    streams_txt = "".join(lines)
    return {"cobs.txt": cobs_txt, "frames.txt": frames_txt, "streams.txt": streams_txt}


def main(argv):
    files = generate()
    if "--check" in argv:
        bad = [n for n, text in files.items()
               if not os.path.exists(os.path.join(OUTDIR, n)) or open(os.path.join(OUTDIR, n)).read() != text]
        if bad:
            print("gen_protocol: out of date: %s" % ", ".join(bad), file=sys.stderr)
            return 1
        return 0
    os.makedirs(OUTDIR, exist_ok=True)
    for name, text in files.items():
        with open(os.path.join(OUTDIR, name), "w") as fh:
            fh.write(text)
        print("wrote %s (%d lines)" % (os.path.join(OUTDIR, name), text.count("\n")))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
