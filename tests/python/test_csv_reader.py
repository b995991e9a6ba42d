# SPDX-License-Identifier: MIT
"""orient.csvio, the one reader of the CSV dialect (traces, orient log files, orientd --replay output): the
vectorized number parser and the C block parser against float(), both paths bit for bit, messy but valid input, chunk boundaries, the file:line errors of the
row-by-row fallback, read_log, a large-file smoke test, and the progress bars' quiet rules."""
import io
import math
import random

import numpy as np
import pytest

from orient import csvio
from orient.csvio import PAD, parse_numbers, read_table
from orient.trace import Trace, TraceError, read_log, read_trace, write_trace

HEADER = "t,gx,gy,gz,ax,ay,az"


def _use(path):
    """Make the reader parse with "c" (firmware/app/csvparse.c through the orient_capi library; skipped where it is
    not built) or "numpy" (the path without a compiler)."""
    csvio._C_TRIED, csvio._C_FN = False, None
    if path == "numpy":
        csvio.C_PARSER = False
        return
    csvio.C_PARSER = None
    if csvio._c_parser() is None:
        pytest.skip(f"the C CSV parser is not available: {csvio.backend()} (build target orient_capi and set "
                    "ORIENT_BUILD_DIR)")
    csvio.C_PARSER = True


@pytest.fixture(params=["c", "numpy"])
def path(request):
    """Runs a test once on each parser path."""
    saved = csvio.C_PARSER
    _use(request.param)
    yield request.param
    csvio.C_PARSER = saved
    csvio._C_TRIED, csvio._C_FN = False, None


def _parse(fields):
    data = ",".join(fields).encode()
    buf = np.zeros(len(data) + 2 * PAD, np.uint8)
    buf[PAD:PAD + len(data)] = np.frombuffer(data, np.uint8)
    starts, pos = [], 0
    for f in fields:
        starts.append(pos)
        pos += len(f.encode()) + 1
    return parse_numbers(buf, np.array(starts, dtype=np.int64) + PAD, np.array([len(f.encode()) for f in fields]))


def _same(a, b):
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) == math.copysign(1, b))


def test_number_parser_equals_float_and_hands_the_rest_to_float():
    """Every field the vectorized parser takes gets exactly float()'s value (sign of zero included); what it does
    not take (text, inf, 16+ significant digits, exponents beyond +-22 ...) is handed back as slow."""
    rng = random.Random(7)
    special = ["", "nan", "NaN", "inf", "-inf", "-0", "0", "0.0", "-0.0", "1e5", "1E+05", "5.", ".5", "-.5", "+3",
               "1e", "e5", "-", ".", "1.2.3", "1e-3", "00012.5000", "1_0", " 1", "1 ", "1e400", "1e-400",
               "12345678901234567", "0.000000000000000000001234", "123456789012345.6", "9007199254740993", "1e22",
               "1e23", "1.5e-22", "1.5e-23", "--1", "1e+-5", "1e5.0", "0x10", "١", "µ", "1,5"[:1], "999999999999999",
               "9999999999999999", "-123456789012345", "4.9e-324", "1.7976931348623157e308"]

    def rnd():
        k = rng.random()
        if k < 0.3:
            return "%.9g" % rng.uniform(-100, 100)
        if k < 0.45:
            return "%.9g" % (rng.uniform(-1, 1) * 10 ** rng.randint(-30, 30))
        if k < 0.55:
            return repr(rng.uniform(-1e3, 1e3))
        if k < 0.6:
            return "%.6f" % rng.uniform(-1e4, 1e4)
        if k < 0.7:
            return str(rng.randint(-10 ** 9, 10 ** 9))
        if k < 0.8:
            return rng.choice(special)
        return "".join(rng.choice("0123456789.-+eE") for _ in range(rng.randint(1, 14)))

    fields = special + [rnd() for _ in range(60000)]
    values, slow = _parse(fields)
    slow = set(slow.tolist())
    fast = 0
    for i, f in enumerate(fields):
        if i in slow:
            continue
        fast += 1
        if f == "":
            assert math.isnan(values[i])
            continue
        ref = float(f)  # a field the parser took must be a number float() takes
        assert _same(ref, values[i]), (f, ref, values[i])
    assert fast > 35000  # the clean forms (printf %g / %f, integers) take the fast path
    for f in ("%.9g" % 0.123456789, "-1.23456789e-05", "9.80665", "0", "-0.5", "1e-22"):
        v, s = _parse([f])
        assert len(s) == 0 and _same(v[0], float(f)), f


def _c_fields(fields):
    """Fields through orient_csv_parse_block as one row each: (values, set of the indices handed back)."""
    fn = csvio._c_parser()
    body = "".join(f + "\n" for f in fields).encode()
    data = bytes(PAD) + body + bytes(PAD)
    n = len(fields)
    vals, ends, slow = np.empty(n), np.empty(n, np.int32), np.empty(n, np.int64)
    keep = np.zeros(1, np.intc)
    import ctypes

    ns, rows, err = ctypes.c_size_t(), ctypes.c_size_t(), ctypes.c_size_t()
    rc = fn(data, PAD, len(body), 1, keep.ctypes.data, 1, vals.ctypes.data, n, ends.ctypes.data, slow.ctypes.data,
            n, ctypes.byref(ns), ctypes.byref(rows), ctypes.byref(err))
    assert rc == 0 and rows.value == n
    return vals, set(slow[:ns.value].tolist())


def _fuzz_fields(rng, n):
    special = ["", "nan", "NaN", "NAN", "-nan", "+nan", "inf", "-inf", "Infinity", "-0", "0", "0.0", "-0.0", "+0",
               "1e5", "1E+05", "5.", ".5", "-.5", "+3", "1e", "e5", "-", ".", "+", "1.2.3", "1e-3", "00012.5000",
               "1_0", " 1", "1 ", "\t2", "1e400", "-1e400", "1e-400", "12345678901234567", "0.000000000000000000001234",
               "123456789012345.6", "9007199254740993", "9007199254740992", "9007199254740993.0", "1e22", "1e23",
               "1.5e-22", "1.5e-23", "--1", "1e+-5", "1e5.0", "0x10", "0x1p3", "\u0661", "\u00b5", "999999999999999",
               "9999999999999999", "99999999999999999999", "-123456789012345", "4.9e-324", "2.4703282292062327e-324",
               "2.2250738585072011e-308", "1.7976931348623157e308", "1.7976931348623159e308", "1e0005", "1e00005",
               "0." + "0" * 30 + "1", "1" * 79, "1" * 80, "1." + "5" * 90, "0e999999", "1.00000000000000011102",
               "7.2057594037927933e16", "1.23456789012345678e-5", "12345678.9012345678", "1E-0", "3.e2", ".0e1", "abc", "hello world"]

    def rnd():
        k = rng.random()
        if k < 0.25:
            return "%.9g" % rng.uniform(-100, 100)
        if k < 0.4:
            return "%.9g" % (rng.uniform(-1, 1) * 10 ** rng.randint(-30, 30))
        if k < 0.55:
            return repr(rng.uniform(-1e3, 1e3) * 10 ** rng.randint(-8, 8))
        if k < 0.6:
            return "%.6f" % rng.uniform(-1e4, 1e4)
        if k < 0.65:
            return "%.*e" % (rng.randint(0, 20), rng.uniform(-1, 1) * 10 ** rng.randint(-320, 308))
        if k < 0.7:
            return str(rng.randint(-10 ** rng.randint(1, 22), 10 ** rng.randint(1, 22)))
        if k < 0.8:
            return rng.choice(special)
        return "".join(rng.choice("0123456789.-+eE") for _ in range(rng.randint(1, 24)))

    return special + [rnd() for _ in range(n)]


def test_c_number_parser_equals_float_and_hands_the_rest_back():
    """orient_csv_parse_block (firmware/app/csvparse.c): every field it takes gets float()'s value bit for bit
    (sign of zero included, the very NaN of an empty field); what float() refuses, and inf, blanks, signed nan,
    over-long fields, it hands back; the clean forms all take the C path."""
    _use("c")
    try:
        rng = random.Random(11)
        fields = _fuzz_fields(rng, 100000)
        values, slow = _c_fields(fields)
        taken = 0
        for i, f in enumerate(fields):
            if i in slow:
                assert math.isnan(values[i])
                continue
            taken += 1
            ref = math.nan if f.lower() in ("", "nan") else float(f)  # a field it took must be one float() takes
            assert np.float64(ref).view(np.uint64) == values[i:i + 1].view(np.uint64)[0], (f, ref, values[i])
        for f in ("-nan", "+nan", "inf", "1e400", " 1", "1 ", "1_0", "0x10", "abc", "1" * 80, "\u0661"):
            assert fields.index(f) in slow, f
        for i in slow:  # handed back only what float() refuses, or a form the dialect leaves to float()
            f = fields[i]
            try:
                v = float(f)
            except ValueError:
                continue
            assert (f != f.strip() or "_" in f or "n" in f.lower() or math.isinf(v) or len(f) >= 80
                    or not f.isascii()), f
        assert taken > 75000
    finally:
        csvio.C_PARSER = None
        csvio._C_TRIED, csvio._C_FN = False, None


def test_both_paths_give_the_same_bits_and_the_same_errors(tmp_path):
    """A fuzzed file (numbers of every form, text, inf, blanks) read by the C path and by the numpy path: the same
    values bit for bit (NaN payloads and signed zeros too), the same dropped text columns, the same messages."""
    rng = random.Random(5)
    ncol, nrow = 9, 6000
    fields = _fuzz_fields(rng, ncol * nrow)
    rng.shuffle(fields)
    names = [f"c{j}" for j in range(ncol)]
    rows = [",".join(f.replace(",", "") for f in fields[r * ncol:(r + 1) * ncol]) for r in range(nrow)]
    clean = [",".join("%.9g" % rng.uniform(-9, 9) if j % 2 else repr(rng.uniform(-1, 1) * 1e-5)
                      for j in range(ncol)) for _ in range(nrow)]
    p = tmp_path / "fuzz.csv"
    results = {}
    for label, body in (("fuzz", rows), ("clean", clean)):
        p.write_text("# fuzz\n" + ",".join(names) + "\n" + "\n".join(body) + "\n")
        for chunk in (5000, 1 << 20):
            for mode in ("c", "numpy"):
                _use(mode)
                try:
                    t = read_table(p, chunk_bytes=chunk)
                    results[label, chunk, mode] = ({c: a.view(np.uint64).copy() for c, a in t.columns.items()},
                                                   t.text_columns, t.rows)
                    for j in (0, 4):  # strict columns: the first field float() refuses stops the read
                        try:
                            read_table(p, chunk_bytes=chunk, strict=[names[j]])
                            msg = None
                        except csvio.CsvError as e:
                            msg = str(e)
                        results[label, chunk, mode, j] = msg
                        assert (msg is None) == (label == "clean"), msg
                        assert msg is None or (f"{p}:" in msg and f"column '{names[j]}'" in msg)
                except csvio.CsvError as e:
                    results[label, chunk, mode] = str(e)
                finally:
                    csvio.C_PARSER = None
            a, b = results[label, chunk, "c"], results[label, chunk, "numpy"]
            for j in (0, 4):
                assert results[label, chunk, "c", j] == results[label, chunk, "numpy", j]
            assert type(a) is tuple and a[2] == nrow
            assert a[1] == b[1] and a[2] == b[2] and a[0].keys() == b[0].keys()
            for c in a[0]:
                assert np.array_equal(a[0][c], b[0][c]), c
    assert results["fuzz", 5000, "c"][1]  # the fuzz has text in every column: all dropped as text
    assert not results["clean", 5000, "c"][1] and len(results["clean", 5000, "c"][0]) == ncol
    csvio._C_TRIED, csvio._C_FN = False, None


def _text(lines, end="\n"):
    return end.join(lines) + end


def _trace_text(n, seed=0):
    rng = np.random.default_rng(seed)
    rows = [HEADER + ",mx,my,mz,qw,qx,qy,qz,moving,note"]
    for k in range(n):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        m = ",".join("%.9g" % v for v in rng.normal(size=3) * 40) if k % 3 else ",,"
        rows.append(f"{k / 1000!r}," + ",".join("%.9g" % v for v in rng.normal(size=6)) + f",{m},"
                    + ",".join(repr(float(v)) for v in q) + f",{k % 2},row {k}")
    return "\n".join(rows) + "\n"


@pytest.mark.parametrize("chunk", [64, 1000, 1 << 20])
def test_chunk_size_does_not_change_the_result(tmp_path, chunk, monkeypatch, path):
    p = tmp_path / "a.csv"
    p.write_text("# source: chunks\n" + _trace_text(3000))
    ref = read_trace(p)
    monkeypatch.setattr(csvio, "CHUNK_BYTES", chunk)
    import orient.trace as trace_mod

    orig = trace_mod.read_table
    monkeypatch.setattr(trace_mod, "read_table", lambda *a, **k: orig(*a, chunk_bytes=chunk, **k))
    back = read_trace(p)
    assert len(back) == 3000
    for a, b in ((ref.t, back.t), (ref.gyr, back.gyr), (ref.mag, back.mag), (ref.quat, back.quat)):
        assert np.array_equal(a, b, equal_nan=True)
    assert np.array_equal(ref.moving, back.moving)
    assert np.isnan(back.mag[0]).all() and np.isfinite(back.mag[1]).all()


def test_messy_but_valid_input(path):
    """BOM, CRLF, no newline at the end, comments and metadata, columns in any order, unknown text columns, blanks
    around numbers, empty fields and nan in any case, trailing blank lines."""
    text = ("\ufeff# source: messy\r\n# just a comment\r\n#rate_hz: 100\r\n"
            "note,az,ay,ax,gz,gy,gx,t,mx,my,mz\r\n"
            "hello world,9.8,0.1,0.2,0.3,0.2,0.1,0.5, NaN ,nan,\r\n"
            "x,9.7,0,0,0,0,0, 0.6 , 10 ,20,-30\r\n"
            ",9.7,0,0,0,0,0,0.7,1e1,2E1,-3.0e+1\r\n\r\n  \r\n")
    for variant in (text, text.rstrip("\r\n "), text.replace("\r\n", "\n"), text.replace("\r\n", "\r")):
        f = io.BytesIO(variant.encode())
        f.name = "messy.csv"
        tr = read_trace(f)
        assert tr.t.tolist() == [0.5, 0.6, 0.7]
        assert tr.gyr[0].tolist() == [0.1, 0.2, 0.3] and tr.acc[0].tolist() == [0.2, 0.1, 9.8]
        assert np.isnan(tr.mag[0]).all()
        assert tr.mag[1].tolist() == [10.0, 20.0, -30.0] and tr.mag[2].tolist() == [10.0, 20.0, -30.0]
        assert tr.meta == {"source": "messy", "rate_hz": "100"}


def test_text_stream_and_stdin_like_objects(path):
    s = io.StringIO(HEADER + "\n0,1,2,3,4,5,6\n")
    assert read_trace(s).gyr.tolist() == [[1.0, 2.0, 3.0]]

    class Stdin(io.TextIOWrapper):
        pass

    w = Stdin(io.BytesIO((HEADER + "\n0,1,2,3,4,5,6\n1,1,2,3,4,5,6\n").encode()), encoding="utf-8")
    assert len(read_trace(w)) == 2


def _big_with(tmp_path, bad_line, bad_text, n=20000):
    """A trace of n rows whose file line bad_line is replaced by bad_text (line 1 is the header)."""
    lines = [HEADER] + [f"{k / 100!r},0.1,0.2,0.3,0.4,0.5,9.8" for k in range(n)]
    lines[bad_line - 1] = bad_text
    p = tmp_path / "big.csv"
    p.write_text("\n".join(lines) + "\n")
    return p


@pytest.mark.parametrize("bad,message", [
    ("1,2,3", "3 fields, the header has 7"),
    ("", "empty line inside the data"),
    ("# late", "'#' line after the header"),
    ("{t},0.1,abc,0.3,0.4,0.5,9.8", "column 'gy': 'abc' is not a number"),
    ("{t},0.1,1_0,0.3,0.4,0.5,9.8", "column 'gy': '1_0' is not a number"),
    ("{t},0.1,0.2,0.3,0.4,0.5,inf", "column 'az': infinite value 'inf'"),
    ("-1.0,0.1,0.2,0.3,0.4,0.5,9.8", "t = -1.0 does not increase"),
    ("{t},0.1,,0.3,0.4,0.5,9.8", "gyro partly measured"),
])
@pytest.mark.parametrize("line", [3, 9000, 15000])
def test_errors_name_the_line_anywhere_in_a_long_file(tmp_path, bad, message, line, monkeypatch, path):
    """The vectorized pass finds that a block is bad; the row pass names the line (here in small blocks, so the
    line lies in a later block than the first)."""
    import orient.trace as trace_mod

    orig = trace_mod.read_table
    monkeypatch.setattr(trace_mod, "read_table", lambda *a, **k: orig(*a, chunk_bytes=4096, **k))
    p = _big_with(tmp_path, line, bad.format(t=repr((line - 2) / 100)))
    with pytest.raises(TraceError) as e:
        read_trace(p)
    assert f"big.csv:{line}: {message}" in str(e.value)
    assert "\n" not in str(e.value)


def test_blank_lines_at_a_block_end_are_an_error_only_before_more_data(tmp_path, path):
    body = "\n".join([HEADER] + [f"{k},0,0,0,0,0,9.8" for k in range(300)])
    p = tmp_path / "a.csv"
    p.write_text(body + "\n\n\n\n")
    for cb in (64, 1000, 1 << 20):
        assert read_table(p, chunk_bytes=cb).rows == 300
    p.write_text(body + "\n\n\n" + "300,0,0,0,0,0,9.8\n")
    for cb in (64, 1000, 1 << 20):
        with pytest.raises(csvio.CsvError, match=r"a\.csv:302: empty line inside the data"):
            read_table(p, chunk_bytes=cb)


def test_not_utf8_in_a_later_block(tmp_path, path):
    lines = [HEADER] + [f"{k},0,0,0,0,0,9.8" for k in range(5000)]
    p = tmp_path / "bin.csv"
    p.write_bytes(("\n".join(lines[:4000]) + "\n").encode() + b"4000,\xff,0,0,0,0,9.8\n")
    with pytest.raises(csvio.CsvError, match=r"bin\.csv:4001: not UTF-8"):
        read_table(p, chunk_bytes=2048)


def test_read_log_columns_groups_and_errors(tmp_path, path):
    p = tmp_path / "log.csv"
    p.write_text("# source: test\nt,host_time,qw,qx,qy,qz,roll,pitch,yaw,bias_gx,bias_gy,bias_gz,std_incl,"
                 "std_heading,flags,label\n"
                 "0.01,1700000000.5,1,0,0,0,0.1,0.2,0.3,1e-3,2e-3,3e-3,0.01,0.02,17,start\n"
                 "0.02,1700000000.6,,,,,,,,,,,,,,\n"
                 "0.03,1700000000.7,0.5,0.5,0.5,0.5,0.4,0.5,0.6,1e-3,2e-3,3e-3,0.01,0.02,17,end\n")
    log = read_log(p)
    assert log.t.tolist() == [0.01, 0.02, 0.03] and len(log) == 3
    assert log.quat[0].tolist() == [1, 0, 0, 0] and np.isnan(log.quat[1]).all() and log.q is log.quat
    assert log.rpy[2].tolist() == [0.4, 0.5, 0.6] and log.bias.shape == (3, 3) and log.std.shape == (3, 2)
    assert log.flags.tolist()[0] == 17 and log.gyr is None and log.meta["source"] == "test"
    assert "label" not in log.columns  # a text column is not numeric: left out
    assert log.columns["qw"].base is log.quat or np.shares_memory(log.columns["qw"], log.quat)
    assert log.columns["host_time"][0] == 1700000000.5
    small = read_log(p, columns=("roll",))
    assert set(small.columns) == {"t", "qw", "qx", "qy", "qz", "roll"}
    bad = tmp_path / "bad.csv"
    for text, message in [
        ("t,qw,qx,qy\n0,1,0,0\n", r"bad\.csv:1: header lacks column\(s\) qz"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n0,1,0,0,0\n", r"bad\.csv:3: t does not increase \(0 then 0\)"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n,1,0,0,0\n", r"bad\.csv:3: column 't' is empty or not finite"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n1,1,,0,0\n", r"bad\.csv:3: quaternion partly empty"),
        ("t,qw,qx,qy,qz\n0,1,0,0,0\n1,abc,0,0,0\n", r"bad\.csv:3: column 'qw': 'abc' is not a number"),
        ("", r"bad\.csv:1: empty log: no header row"),
    ]:
        bad.write_text(text)
        with pytest.raises(TraceError, match=message):
            read_log(bad)


def test_estimate_reader_is_read_log():
    import importlib

    estimate = importlib.import_module("orient.evalfiles")

    assert estimate.EstimateError is TraceError
    assert estimate.read_estimate.__module__ == "orient.evalfiles"


def test_large_file_smoke(tmp_path, path):
    """A few 100k rows through write_trace and the reader (figures are for bench/bench_csv.py, not asserted)."""
    n = 200_000
    rng = np.random.default_rng(3)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    mag = rng.normal(size=(n, 3)) * 40
    mag[1::4] = np.nan
    tr = Trace(t=np.arange(n) / 1000.0, gyr=rng.normal(size=(n, 3)), acc=rng.normal(size=(n, 3)) * 9.8,
               mag=mag, quat=q, moving=rng.random(n) > 0.5, meta={"source": "smoke"})
    p = tmp_path / "large.csv"
    write_trace(p, tr)
    back = read_trace(p)
    assert len(back) == n and np.array_equal(back.t, tr.t)
    np.testing.assert_allclose(back.gyr, tr.gyr, rtol=1e-8)
    assert np.array_equal(np.isnan(back.mag), np.isnan(mag))
    assert np.array_equal(back.moving, tr.moving)
    log = read_log(p, columns=())
    assert np.array_equal(log.t, tr.t) and np.allclose(log.quat, q)


def test_progress_quiet_off_a_terminal_and_with_quiet(monkeypatch):
    from orient import progress

    monkeypatch.delenv("ORIENT_PROGRESS", raising=False)
    out = io.StringIO()
    with progress.Bar(100, "x", stream=out, delay=0) as b:
        for _ in range(100):
            b.update(1)
    assert out.getvalue() == ""  # a StringIO is not a terminal

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    with progress.Bar(100, "working", stream=tty, delay=0) as b:
        b.update_to(50, 100)
        b.update_to(100, 100)
    assert "working" in tty.getvalue()
    quiet = Tty()
    with progress.Bar(100, "working", stream=quiet, quiet=True, delay=0) as b:
        b.update_to(100, 100)
    assert quiet.getvalue() == ""
    monkeypatch.setenv("ORIENT_PROGRESS", "0")
    assert not progress.enabled(stream=Tty())
    monkeypatch.setenv("ORIENT_PROGRESS", "1")
    assert progress.enabled(stream=io.StringIO()) and not progress.enabled(quiet=True)


def test_commands_take_quiet_and_print_no_bar_when_piped(tmp_path):
    import subprocess
    import sys

    from imusim.cli import build_parser

    sp = build_parser()
    for argv in (["generate", "static", "-o", "x.csv", "--quiet"], ["import", "vqf", "f.npz", "-o", "x", "-q"],
                 ["allan", "t.csv", "--quiet"]):
        assert sp.parse_args(argv).quiet
    out = tmp_path / "g.csv"
    r = subprocess.run([sys.executable, "-c", "import sys; from imusim.cli import main; "
                        f"sys.exit(main(['generate', 'static', '--duration', '2', '-o', {str(out)!r}]))"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("\n") == 1 and "\r" not in r.stderr and "%|" not in r.stderr  # the one summary line
    r = subprocess.run([sys.executable, "-c", "import sys; from orient.cli import main; "
                        f"sys.exit(main(['eval', {str(out)!r}, {str(out)!r}, '--quiet']))"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "total RMSE" in r.stdout and r.stderr == ""


def test_envelope_keeps_spikes_and_short_lines():
    from orient.plot import envelope

    t = np.arange(10.0)
    assert envelope(t, t)[0] is t
    n = 1_000_003
    t = np.arange(n) / 1000.0
    y = np.zeros((n, 2))
    y[123_457, 0] = 5.0
    y[999_999, 1] = -7.0
    y[500_000] = np.nan
    te, ye = envelope(t, y, max_points=1000)
    assert len(te) <= 2 * 1000 + 1000 and ye.shape[1] == 2
    assert np.nanmax(ye[:, 0]) == 5.0 and np.nanmin(ye[:, 1]) == -7.0 and not np.isnan(ye).any()
    assert te[0] == 0.0 and te[-1] == t[-1] and (np.diff(te) >= 0).all()
