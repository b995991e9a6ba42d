# SPDX-License-Identifier: MIT
"""orient.protocol against the shared vectors (tests/vectors/protocol/*.txt) and against damaged streams.

The damaged-stream tests build streams with an Encoder, damage them in known ways (flipped bits, truncation,
garbage, dropped / duplicated / swapped frames) and check the exact counters, that every accepted message is one
that was sent (no corrupted value is ever accepted), and that the incremental decoder (any chunking), the bulk
decoder and the bulk decoder fed in pieces agree.
"""
from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from orient import protocol as P

VECTORS = Path(__file__).resolve().parents[1] / "vectors" / "protocol"
COUNTER_KEYS = ("ok", "bad_cobs", "bad_crc", "bad_version", "unknown_type", "bad_length", "oversize",
                "garbage_bytes")


def _hex(s: str) -> bytes:
    return b"" if s == "-" else bytes.fromhex(s)


def _cases(name: str, kinds: tuple):
    path = VECTORS / name
    if not path.exists():
        pytest.skip(f"shared vectors {path} not generated (tests/vectors/gen_protocol.py)")
    out = []
    for line in path.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        kind, rest = line.split(" ", 1)
        assert kind in kinds, f"{name}: unknown case kind {kind!r}"
        out.append((kind, [p.strip() for p in rest.split(" : ")]))
    assert out, f"{name} holds no cases"
    return out


def _f32(s: str) -> tuple:
    return tuple(float(np.float32(float(v))) for v in s.split(","))


# --------------------------------------------------------------------------------------------------------------
# Shared vectors

def test_cobs_and_crc_vectors():
    for kind, parts in _cases("cobs.txt", ("cobs", "cobs_bad", "crc32")):
        name = parts[0]
        if kind == "cobs":
            raw, enc = _hex(parts[1]), _hex(parts[2])
            assert P.cobs_encode(raw) == enc, name
            assert P.cobs_decode(enc) == raw, name
        elif kind == "cobs_bad":
            assert P.cobs_decode(_hex(parts[1])) is None, name
        else:
            data, crc = _hex(parts[1]), int(parts[2], 16)
            assert zlib.crc32(data) == crc, name
            if data:
                got = P._crc_rows(np.frombuffer(data, np.uint8)[None, :], len(data))
                assert int(got[0]) == crc, name


def _fields(text: str) -> dict:
    return dict(kv.split("=", 1) for kv in text.split())


def _check_message(kind: str, name: str, m, f: dict) -> bytes:
    """Compare a decoded message with the vector's fields; return the frame re-encoded from the fields."""
    assert m.seq == int(f["seq"]) and m.t_us == int(f["ts"]), name
    assert m.type == int(f["type"]), name
    seq, ts = int(f["seq"]), int(f["ts"])
    if kind == "orientation":
        assert (m.content, m.mode, m.flags) == (int(f["content"]), int(f["mode"]), int(f["flags"])), name
        assert m.q == _f32(f["q"]), name
        for key in ("euler", "bias", "std"):
            assert getattr(m, key) == (_f32(f[key]) if key in f else None), (name, key)
        body = P.orientation_body(m.q, m.euler, m.bias, m.std, m.mode, m.flags)
    elif kind == "sample":
        assert m.content == int(f["content"]), name
        for key in ("gyr", "acc", "mag"):
            assert getattr(m, key) == (_f32(f[key]) if key in f else None), (name, key)
        body = P.sample_body(m.gyr, m.acc, m.mag)
    elif kind == "status":
        ints = ("uptime_ms", "samples", "dropped_samples", "missed_interrupts", "tx_dropped_frames",
                "cmd_crc_errors", "cmd_rejected", "bus_errors", "est_flags", "mode", "streaming")
        for key in ints:
            assert getattr(m, key) == int(f[key]), (name, key)
        for key in ("sample_rate_hz", "output_rate_hz"):
            assert getattr(m, key) == _f32(f[key])[0], (name, key)
        assert m.fw_version == tuple(int(v) for v in f["fw_version"].split(",")), name
        body = P.status_body(**{k: getattr(m, k) for k in ints + ("sample_rate_hz", "output_rate_hz",
                                                                   "fw_version")})
    elif kind == "command":
        assert (m.cmd, m.args) == (int(f["cmd"]), _hex(f["args"])), name
        body = bytes([m.cmd]) + m.args
    elif kind == "reply":
        assert (m.cmd, m.status, m.cmd_seq, m.results) == (int(f["cmd"]), int(f["status"]), int(f["cmd_seq"]),
                                                           _hex(f["data"])), name
        body = P.reply_body(m.cmd, m.status, m.cmd_seq, m.results)
        if m.ok:
            P.parse_reply_results(m)  # results of the documented size
    else:
        assert m.text == _hex(f["text"]).decode("utf-8"), name
        body = m.text.encode("utf-8")
    return P.encode_frame(m.type, seq, ts, body)


def test_frame_vectors_decode_and_encode_exactly():
    kinds = ("orientation", "sample", "status", "command", "reply", "text")
    cases = _cases("frames.txt", kinds)
    seen = set()
    for kind, (name, hx, fields_text) in cases:
        frame = _hex(hx)
        f = _fields(fields_text)
        d = P.Decoder()
        msgs = d.feed(frame)
        assert len(msgs) == 1 and d.counters.frames_ok == 1 and d.counters.rejected == 0, name
        assert _check_message(kind, name, msgs[0], f) == frame, f"{name}: re-encoding differs"
        bulk = P.decode_bulk(frame)
        if kind == "orientation":
            assert len(bulk.orientation) == 1
            assert tuple(float(v) for v in bulk.orientation["q"][0]) == msgs[0].q
        elif kind == "sample":
            assert len(bulk.samples) == 1
        else:
            assert bulk.messages == msgs, name
        seen.add(kind)
    assert seen == set(kinds)


def _expect(text: str) -> tuple:
    f = _fields(text)
    acc = [] if f["accepted"] == "-" else [int(v) for v in f["accepted"].split(",")]
    return acc, {k: int(f[k]) for k in COUNTER_KEYS}


def _counters(c: P.Counters) -> dict:
    d = {k: getattr(c, k) for k in COUNTER_KEYS if k != "ok"}
    d["ok"] = c.frames_ok
    return d


def test_stream_vectors_any_chunking_and_bulk():
    rng = np.random.default_rng(6)
    for _, (name, hx, expect) in _cases("streams.txt", ("stream",)):
        stream = _hex(hx)
        acc, counters = _expect(expect)
        feeds = [[stream], [stream[i:i + 1] for i in range(len(stream))]]
        cuts = sorted(rng.choice(len(stream) + 1, size=min(6, len(stream)), replace=False))
        feeds.append([stream[a:b] for a, b in zip([0] + cuts, cuts + [len(stream)])])
        for chunks in feeds:
            d = P.Decoder()
            msgs = [m for ch in chunks for m in d.feed(ch)]
            assert [m.seq for m in msgs] == acc, name
            assert _counters(d.counters) == counters, name
        d = P.Decoder()
        parts = [d.feed_bulk(ch) for ch in feeds[2]]
        seqs = []
        for r in parts:
            order = np.argsort(np.concatenate([r.orientation_index, r.samples_index, r.messages_index]),
                               kind="stable")
            s = np.concatenate([r.orientation["seq"], r.samples["seq"],
                                np.array([m.seq for m in r.messages], dtype=np.uint16)])
            seqs += [int(v) for v in s[order]]
        assert seqs == acc, name
        assert _counters(d.counters) == counters, name


# --------------------------------------------------------------------------------------------------------------
# Building and damaging streams

def f32(v):
    """Values as float32 carries them (None stays None)."""
    return None if v is None else tuple(float(x) for x in np.float32(v))


def _random_frames(rng, n: int, start_seq: int = 0):
    """n frames of mixed types, and each one's message decoded alone (checked against what was sent)."""
    enc = P.Encoder(start_seq)
    frames, sent = [], []
    t = 5_000_000
    for _ in range(n):
        t += int(rng.integers(500, 1500))
        seq = enc.seq
        r = rng.random()
        if r < 0.6:
            q = rng.normal(size=4)
            q /= np.linalg.norm(q)
            content = int(rng.integers(0, 8))
            e = tuple(rng.normal(size=3)) if content & 1 else None
            b = tuple(rng.normal(size=3) * 0.01) if content & 2 else None
            s = tuple(np.abs(rng.normal(size=2))) if content & 4 else None
            if rng.random() < 0.1:
                q = (1.0, 0.0, 0.0, 0.0)  # many zero bytes
            mode, flags = int(rng.integers(0, 3)), int(rng.integers(0, 128))
            frames.append(enc.orientation(t, q, e, b, s, mode=mode, flags=flags))
            sent.append(P.Orientation(seq, t, content, mode, flags, f32(q), f32(e), f32(b), f32(s)))
        elif r < 0.85:
            g, a = tuple(rng.normal(size=3)), tuple(rng.normal(size=3) * 9.8)
            m = tuple(rng.normal(size=3) * 40) if rng.random() < 0.3 else None
            frames.append(enc.sample(t, g, a, m))
            sent.append(P.Sample(seq, t, 3 | (4 if m else 0), f32(g), f32(a), f32(m)))
        elif r < 0.9:
            frames.append(enc.status(t, uptime_ms=t // 1000, samples=int(rng.integers(0, 1 << 31))))
            sent.append(None)
        elif r < 0.95:
            txt = "é" * int(rng.integers(0, 101))
            frames.append(enc.text(t, txt))
            sent.append(P.Text(seq, t, txt))
        else:
            cs = int(rng.integers(0, 65536))
            frames.append(enc.reply(t, P.CMD_GET_CONFIG, 0, cs, bytes(28)))
            sent.append(P.Reply(seq, t, P.CMD_GET_CONFIG, 0, cs, bytes(28)))
    # The reference messages: decode each frame alone (a fresh decoder) so damage tests compare with them.
    ref = []
    for fr, want in zip(frames, sent):
        (m,) = P.Decoder().feed(fr)
        assert want is None or m == want
        ref.append(m)
    return frames, ref


def test_encoder_roundtrip_every_type():
    rng = np.random.default_rng(1)
    frames, ref = _random_frames(rng, 300)
    d = P.Decoder()
    got = d.feed(b"".join(frames))
    assert got == ref
    assert d.counters.frames_ok == 300 and d.counters.rejected == 0 and d.counters.dropped_frames == 0
    # Values survive exactly as float32.
    o = [m for m in got if isinstance(m, P.Orientation)][0]
    assert abs(sum(v * v for v in o.q) - 1) < 1e-6


def _flip_nonzero(frame: bytes, rng) -> bytes:
    """Flip one bit of a frame's content (not its delimiter) so that no zero byte appears."""
    body = bytearray(frame[:-1])
    while True:
        i = int(rng.integers(0, len(body)))
        bit = 1 << int(rng.integers(0, 8))
        if body[i] ^ bit:
            body[i] ^= bit
            return bytes(body) + b"\0"


def _damaged_stream(rng, n: int):
    frames, ref = _random_frames(rng, n, start_seq=int(rng.integers(0, 65536)))
    out = bytearray()
    delivered = []
    exp = dict(rejected=0, garbage_bytes=0, oversize=0, seq_gaps=0, dropped_frames=0, duplicates=0, reordered=0)
    i = 0
    while i < n:
        op = rng.random() if 2 <= i < n - 3 else 1.0
        fr, m = frames[i], ref[i]
        if op < 0.05:  # flipped bit: one frame lost
            bad = _flip_nonzero(fr, rng)
            out += bad
            exp["rejected"] += 1
            exp["garbage_bytes"] += len(bad) - 1
            exp["seq_gaps"] += 1
            exp["dropped_frames"] += 1
        elif op < 0.10:  # truncated (its delimiter kept)
            k = int(rng.integers(1, len(fr) - 1))
            out += fr[:-1 - k] + b"\0"
            exp["rejected"] += 1
            exp["garbage_bytes"] += len(fr) - 1 - k
            exp["seq_gaps"] += 1
            exp["dropped_frames"] += 1
        elif op < 0.14:  # dropped on the link
            exp["seq_gaps"] += 1
            exp["dropped_frames"] += 1
        elif op < 0.18:  # sent twice
            out += fr + fr
            delivered.append(m)
            exp["duplicates"] += 1
        elif op < 0.22:  # swapped with the next
            out += frames[i + 1] + fr
            delivered += [ref[i + 1], m]
            exp["seq_gaps"] += 1
            exp["reordered"] += 1
            i += 2
            out += frames[i]  # keep the next one clean so effects do not overlap
            delivered.append(ref[i])
            i += 1
            continue
        elif op < 0.28:  # garbage before the frame, ended by a delimiter
            g = rng.integers(0, 256, size=int(rng.integers(1, 400)), dtype=np.uint8).tobytes() + b"\0"
            for seg in g.split(b"\0"):
                if seg:
                    exp["rejected"] += 1
                    exp["garbage_bytes"] += len(seg)
                    exp["oversize"] += len(seg) > P.MAX_ENCODED
            out += g + fr
            delivered.append(m)
        else:
            out += fr
            delivered.append(m)
        if op < 0.14:  # the next frame must arrive clean, so that the gap is seen
            i += 1
            out += frames[i]
            delivered.append(ref[i])
        i += 1
    return bytes(out), delivered, exp


def _check_counts(c: P.Counters, delivered, exp):
    assert c.frames_ok == len(delivered) + exp["duplicates"]
    for k, v in exp.items():
        got = c.rejected if k == "rejected" else getattr(c, k)
        assert got == v, f"{k}: {got} != {v}"


@pytest.mark.parametrize("seed", range(8))
def test_damaged_streams_counted_exactly_nothing_wrong_accepted(seed):
    rng = np.random.default_rng(100 + seed)
    stream, delivered, exp = _damaged_stream(rng, 400)
    # Whole, in random chunks, and byte by byte (one seed): identical result.
    d = P.Decoder()
    got = d.feed(stream)
    assert got == delivered
    _check_counts(d.counters, delivered, exp)
    d2 = P.Decoder()
    pos, got2 = 0, []
    while pos < len(stream):
        k = int(rng.integers(1, 120))
        got2 += d2.feed(stream[pos:pos + k])
        pos += k
    assert got2 == delivered and d2.counters == d.counters
    if seed == 0:
        d3 = P.Decoder()
        got3 = [m for i in range(len(stream)) for m in d3.feed(stream[i:i + 1])]
        assert got3 == delivered and d3.counters == d.counters
    # Bulk, whole and in two pieces cut anywhere: same orientation rows, same counters.
    want = P.orientation_array([m for m in delivered if isinstance(m, P.Orientation)])
    want_s = P.sample_array([m for m in delivered if isinstance(m, P.Sample)])
    r = P.decode_bulk(stream)
    assert r.orientation.tobytes() == want.tobytes()
    assert r.samples.tobytes() == want_s.tobytes()
    assert r.messages == [m for m in delivered if not isinstance(m, (P.Orientation, P.Sample))]
    assert r.counters == d.counters
    cut = int(rng.integers(0, len(stream)))
    db = P.Decoder()
    r1, r2 = db.feed_bulk(stream[:cut]), db.feed_bulk(stream[cut:])
    assert np.concatenate([r1.orientation, r2.orientation]).tobytes() == want.tobytes()
    assert db.counters == d.counters


@pytest.mark.parametrize("seed", range(4))
def test_random_garbage_never_raises_never_accepts(seed):
    rng = np.random.default_rng(seed)
    # Pure noise, sparse zeros, dense zeros, and 0xFF runs (long COBS blocks).
    for data in (rng.integers(0, 256, 200_000, dtype=np.uint8).tobytes(),
                 np.where(rng.random(100_000) < 0.01, 0, rng.integers(1, 256, 100_000)).astype(np.uint8).tobytes(),
                 np.where(rng.random(50_000) < 0.3, 0, rng.integers(1, 256, 50_000)).astype(np.uint8).tobytes(),
                 b"\xff" * 3000 + b"\0" + b"\x01" * 10):
        d = P.Decoder()
        assert d.feed(data) == []
        r = P.decode_bulk(data)
        assert len(r.orientation) == 0 and len(r.samples) == 0 and r.messages == []
        assert r.counters == d.counters
        assert d.counters.frames_ok == 0
        # Every byte is a delimiter, counted garbage, or still pending.
        assert d.counters.garbage_bytes + data.count(0) + d.pending == len(data)


def test_every_rejection_reason():
    enc = P.Encoder()
    good = enc.orientation(1000, (1, 0, 0, 0))
    cases = {
        "bad_version": P.encode_frame(P.ORIENTATION, 1, 2000, P.orientation_body((1, 0, 0, 0)), version=2),
        "unknown_type": P.encode_frame(0x7F, 2, 3000, b"abc"),
        "bad_length": P.encode_frame(P.ORIENTATION, 3, 4000, P.orientation_body((1, 0, 0, 0))[:-4]),
        "bad_crc": P.cobs_encode(P.cobs_decode(good[:-1])[:-4] + b"\x01\x02\x03\x04") + b"\0",
        "oversize": b"\x55" * 300 + b"\0",
        "bad_cobs": b"\x09\x01\x02\0",
    }
    for reason, frame in cases.items():
        d = P.Decoder()
        assert d.feed(good + frame + enc.orientation(9000, (0, 1, 0, 0))) != []
        c = d.counters
        assert getattr(c, reason) == 1 and c.rejected == 1, reason
        assert c.garbage_bytes == len(frame) - 1, reason
        d2 = P.Decoder()
        d2.feed_bulk(good + frame)
        assert getattr(d2.counters, reason) == 1 and d2.counters.rejected == 1, reason
    # A REPLY of 251 bytes (valid CRC) is too long a packet.
    pkt = struct.pack("<BBHQ", 1, P.REPLY, 0, 0) + bytes(235)
    pkt += struct.pack("<I", zlib.crc32(pkt))
    d = P.Decoder()
    assert d.feed(P.cobs_encode(pkt) + b"\0") == [] and d.counters.bad_length == 1


def test_sequence_tracking():
    enc = P.Encoder(65530)
    fr = [enc.orientation(1000 * (i + 1), (1, 0, 0, 0)) for i in range(20)]
    # Wrap, a gap of 3, a late frame, a duplicate.
    d = P.Decoder()
    msgs = d.feed(b"".join(fr[:8] + fr[11:13] + [fr[9]] + [fr[12]] + fr[13:]))
    c = d.counters
    assert [m.seq for m in msgs][:9] == [65530, 65531, 65532, 65533, 65534, 65535, 0, 1, 5]
    assert c.seq_gaps == 1 and c.dropped_frames == 2 and c.reordered == 1 and c.duplicates == 1
    assert c.frames_ok == 20 - 3 + 1 + 1
    # A sender restart (seq far behind) is counted and tracking starts over.
    d.feed(P.Encoder(0).orientation(10, (1, 0, 0, 0)) + P.Encoder(1).orientation(20, (1, 0, 0, 0)))
    assert d.counters.seq_resets == 1 and d.counters.seq_gaps == 1


def test_bulk_matches_incremental_on_large_streams_and_is_fast_path():
    rng = np.random.default_rng(3)
    n = 50_000
    arr = np.zeros(n, P.ORIENTATION_DTYPE)
    arr["seq"] = (np.arange(n) + 65000) & 0xFFFF
    arr["t_us"] = 10**9 + np.arange(n) * 1000
    arr["content"] = 7
    arr["mode"] = 2
    arr["flags"] = 0x13
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[::5] = (1, 0, 0, 0)
    arr["q"] = q
    arr["euler"] = rng.normal(size=(n, 3))
    arr["bias"] = 0
    arr["std"] = 0.01
    buf = P.encode_orientation_array(arr)
    enc = P.Encoder(65000)
    ref = b"".join(enc.orientation(int(a["t_us"]), a["q"], a["euler"], a["bias"], a["std"], 2, 0x13)
                   for a in arr[:500])
    assert buf[:len(ref)] == ref  # vectorized encoder == reference encoder
    out = P.decode_orientation_array(buf)
    assert out.tobytes() == arr.tobytes()
    d = P.Decoder()
    assert P.orientation_array(d.feed(buf)).tobytes() == arr.tobytes()


@pytest.mark.parametrize("seed", range(5))
def test_sequence_tracker_vectorized_equals_scalar(seed):
    rng = np.random.default_rng(seed)
    seqs, ts = [], []
    s, t = int(rng.integers(0, 65536)), 0
    for _ in range(5000):
        r = rng.random()
        if r < 0.80:
            s += 1
        elif r < 0.88:
            s += int(rng.integers(2, 50))        # gap
        elif r < 0.93:
            s -= int(rng.integers(1, 20))        # late frame (or a repeat)
        elif r < 0.97 and seqs:
            seqs.append(seqs[-1])               # duplicate
            ts.append(ts[-1])
            continue
        else:
            s += int(rng.integers(2000, 60000))  # far jump: forward gap or restart
        t += 1000
        seqs.append(s & 0xFFFF)
        ts.append(t)
    seq, tt = np.array(seqs, np.uint16), np.array(ts, np.uint64)
    c1, c2 = P.Counters(), P.Counters()
    a, b = P.SeqTracker(c1), P.SeqTracker(c2)
    keep1 = [a.update(int(x), int(y)) for x, y in zip(seq, tt)]
    cut = int(rng.integers(0, len(seq)))
    keep2 = np.concatenate([b.update_many(seq[:cut], tt[:cut]), b.update_many(seq[cut:], tt[cut:])])
    assert keep2.tolist() == keep1
    assert c1 == c2
    assert c1.duplicates > 0 and c1.reordered > 0 and c1.seq_gaps > 0 and c1.seq_resets > 0
    assert np.array_equal(a.seen, b.seen) and a.head == b.head
