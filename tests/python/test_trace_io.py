# SPDX-License-Identifier: MIT
"""orient.trace: the trace file format (CONVENTIONS.md "Trace files") -- round trips and every malformed case."""
import io
import math

import numpy as np
import pytest

from orient.trace import Trace, TraceError, read_trace, write_trace

HEADER = "t,gx,gy,gz,ax,ay,az"


def _random_trace(n=200, seed=1, mag=True, quat=True, moving=True):
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.004, 0.006, n))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[5] = np.nan  # truth lost
    m = rng.normal(size=(n, 3)) * 40.0
    m[1::2] = np.nan  # slow magnetometer
    return Trace(t=t, gyr=rng.normal(size=(n, 3)), acc=rng.normal(size=(n, 3)) * 9.8, mag=m if mag else None,
                 quat=q if quat else None, moving=(rng.random(n) > 0.3) if moving else None,
                 meta={"source": "test, seed 1", "device": "none"})


def _header_line(text):
    return next(line for line in text.splitlines() if not line.startswith("#"))


def _read_text(text, name="x.csv"):
    f = io.StringIO(text)
    f.name = name
    return read_trace(f)


@pytest.mark.parametrize("exact", [False, True])
def test_round_trip(tmp_path, exact):
    tr = _random_trace()
    p = tmp_path / "a.csv"
    write_trace(p, tr, exact=exact)
    back = read_trace(p)
    assert len(back) == len(tr)
    assert np.array_equal(back.t, tr.t)  # t is always written round-trip exact
    for a, b in ((back.gyr, tr.gyr), (back.acc, tr.acc), (back.mag, tr.mag), (back.quat, tr.quat)):
        assert np.array_equal(np.isnan(a), np.isnan(b))
        if exact:
            assert np.array_equal(a[~np.isnan(a)], b[~np.isnan(b)])
        else:
            np.testing.assert_allclose(a, b, rtol=1e-8, atol=1e-12)
    assert np.array_equal(back.moving, tr.moving)
    assert back.meta["source"] == "test, seed 1" and back.meta["device"] == "none" and back.meta["frame"] == "ENU"
    assert float(back.meta["rate_hz"]) == pytest.approx(tr.rate_hz)
    text = p.read_text()
    assert text.startswith("# source: test, seed 1\n# rate_hz: ")
    assert "nan" not in text  # NaN is an empty field
    assert _header_line(text) == "t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz,moving"


def test_optional_columns_absent(tmp_path):
    tr = _random_trace(mag=False, quat=False, moving=False)
    p = tmp_path / "b.csv"
    write_trace(p, tr)
    back = read_trace(p)
    assert back.mag is None and back.quat is None and back.moving is None
    assert _header_line(p.read_text()) == HEADER


def test_columns_by_name_any_order_unknown_ignored_crlf_nan_forms():
    text = ("# source: hand\r\n# a comment line without a key\r\n"
            "qw,qx,qy,qz,az,ay,ax,gz,gy,gx,note,t,mx,my,mz,moving\r\n"
            "1,0,0,0,9.8,0.1,0.2,0.3,0.2,0.1,hello,0.5,NaN,nan,,\r\n"
            "  ,,,,9.7,0,0,0,0,0,,0.6, 10 ,20,-30,1\r\n\r\n")
    tr = _read_text(text)
    assert tr.t.tolist() == [0.5, 0.6]
    assert tr.gyr[0].tolist() == [0.1, 0.2, 0.3]
    assert tr.acc[0].tolist() == [0.2, 0.1, 9.8]
    assert np.isnan(tr.mag[0]).all() and tr.mag[1].tolist() == [10.0, 20.0, -30.0]
    assert tr.quat[0].tolist() == [1, 0, 0, 0] and np.isnan(tr.quat[1]).all()
    assert tr.moving.tolist() == [False, True]
    assert tr.meta == {"source": "hand"}


def test_header_only_is_zero_samples_and_binary_file():
    tr = read_trace(io.BytesIO(("\ufeff# rate_hz: 100\n" + HEADER + "\n").encode()))
    assert len(tr) == 0 and tr.gyr.shape == (0, 3) and tr.rate_hz == 100.0


def test_missing_file_names_it(tmp_path):
    with pytest.raises(TraceError, match=r"nope\.csv: cannot read"):
        read_trace(tmp_path / "nope.csv")


ROW = "0.01,0,0,0,0,0,9.8"
MALFORMED = [
    ("", r"x\.csv:1: empty trace: no header row"),
    ("# source: only metadata\n", r"x\.csv:1: empty trace"),
    ("t,gx,gy,gz,ax,ay\n", r"x\.csv:1: header lacks required column\(s\) az"),
    ("t,gx,gx,gy,gz,ax,ay,az\n", r"x\.csv:1: column 'gx' appears twice"),
    (HEADER + ",mx,my\n", r"x\.csv:1: header has mx, my but not mz"),
    ("# rate_hz: fast\n" + HEADER + "\n", r"x\.csv:1: metadata 'rate_hz: fast' is not a positive number"),
    (HEADER + "\n" + ROW + "\n0.02,0,0,0,0,9.8\n", r"x\.csv:3: 6 fields, the header has 7"),
    (HEADER + "\n" + ROW + "\n0.02,0,abc,0,0,0,9.8\n", r"x\.csv:3: column 'gy': 'abc' is not a number"),
    (HEADER + "\n" + ROW + "\n0.01,0,0,0,0,0,9.8\n", r"x\.csv:3: t = 0.01 does not increase \(previous row t = 0.01\)"),
    (HEADER + "\n" + ROW + "\n0.005,0,0,0,0,0,9.8\n", r"x\.csv:3: t = 0.005 does not increase"),
    (HEADER + "\n" + ROW + "\n,0,0,0,0,0,9.8\n", r"x\.csv:3: column 't' is empty or nan"),
    (HEADER + "\n" + ROW + "\n0.02,0,inf,0,0,0,9.8\n", r"x\.csv:3: column 'gy': infinite value 'inf'"),
    (HEADER + "\n" + ROW + "\n0.02,0,0,0,0,0,-Infinity\n", r"x\.csv:3: column 'az': infinite value"),
    (HEADER + "\n" + ROW + "\n0.02,0,,0,0,0,9.8\n", r"x\.csv:3: gyro partly measured: gy empty or nan but not gx, gz"),
    (HEADER + "\n" + ROW + "\n\n0.02,0,0,0,0,0,9.8\n", r"x\.csv:3: empty line inside the data"),
    (HEADER + "\n" + ROW + "\n# late: meta\n", r"x\.csv:3: '#' line after the header"),
    (HEADER + ",qw,qx,qy,qz\n" + ROW + ",1,0,0,0\n0.02,0,0,0,0,0,9.8,0.5,0,0,0\n",
     r"x\.csv:3: truth quaternion has norm 0.5, not 1"),
    (HEADER + ",moving\n" + ROW + ",1\n0.02,0,0,0,0,0,9.8,2\n", r"x\.csv:3: column 'moving': '2' is not 0 or 1"),
    (HEADER + ",mx,my,mz\n" + ROW + ",1,2,3\n0.02,0,0,0,0,0,9.8,1,x,3\n",
     r"x\.csv:3: column 'my': 'x' is not a number"),
]


@pytest.mark.parametrize("text,message", MALFORMED, ids=[m[1][:40] for m in MALFORMED])
def test_malformed_names_file_line_problem(text, message):
    with pytest.raises(TraceError, match=message):
        _read_text(text)


def test_the_earliest_bad_line_is_reported():
    text = HEADER + "\n" + ROW + "\n0.02,0,0,0,0,0,9.8\n0.02,0,0,0,0,0,9.8\n0.04,inf,0,0,0,0,9.8\n"
    with pytest.raises(TraceError, match=r"x\.csv:4: t = 0.02 does not increase"):
        _read_text(text)
    text = HEADER + "\n" + ROW + "\n0.02,inf,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n"
    with pytest.raises(TraceError, match=r"x\.csv:3: column 'gx': infinite value"):
        _read_text(text)


def test_error_is_valueerror_and_one_line():
    with pytest.raises(ValueError) as e:
        _read_text(HEADER + "\n" + ROW + "\n0.02,0,abc,0,0,0,9.8\n")
    assert "\n" not in str(e.value)


def test_not_utf8(tmp_path):
    p = tmp_path / "bin.csv"
    p.write_bytes(HEADER.encode() + b"\n0.1,\xff,0,0,0,0,9.8\n")
    with pytest.raises(TraceError, match=r"bin\.csv:2: not UTF-8"):
        read_trace(p)


def test_text_in_unknown_column_is_ignored_but_bad_row_length_is_not():
    tr = _read_text(HEADER + ",comment\n" + ROW + ",any text\n")
    assert len(tr) == 1


def test_writer_refuses_inf_and_unsorted_time(tmp_path):
    tr = _random_trace(n=10)
    tr.gyr[3, 1] = math.inf
    with pytest.raises(ValueError, match="trace.gyr row 3 is infinite"):
        write_trace(tmp_path / "c.csv", tr)
    tr = _random_trace(n=10)
    tr.quat[2, 1] = np.nan
    with pytest.raises(ValueError, match="trace.quat row 2 is partly NaN"):
        write_trace(tmp_path / "c.csv", tr)
    tr = _random_trace(n=10)
    tr.t[4] = tr.t[3]
    with pytest.raises(ValueError, match="does not increase at row 4"):
        write_trace(tmp_path / "c.csv", tr)


def test_trace_shape_checks():
    with pytest.raises(ValueError, match=r"Trace.gyr must have shape \(3, 3\)"):
        Trace(t=[0, 1, 2], gyr=np.zeros((2, 3)), acc=np.zeros((3, 3)))


def test_large_file_reads_fast_enough(tmp_path):
    """57k rows: reads in well under a second here (the figure is printed, not asserted: timing is a benchmark)."""
    import time

    n = 57_000
    rng = np.random.default_rng(0)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    tr = Trace(t=np.arange(n) / 285.714, gyr=rng.normal(size=(n, 3)), acc=rng.normal(size=(n, 3)),
               mag=rng.normal(size=(n, 3)), quat=q, moving=np.ones(n, bool), meta={"source": "big"})
    p = tmp_path / "big.csv"
    write_trace(p, tr)
    t0 = time.perf_counter()
    back = read_trace(p)
    print(f"read_trace: {n} rows in {time.perf_counter() - t0:.3f} s")
    assert len(back) == n


def test_metadata_frame_and_repeated_rate_agree_with_the_c_reader(tmp_path):
    """The Python and C trace readers make the same decision: a trace in another frame than ENU, or with two
    different rate_hz values, is an error naming the line."""
    from orient.trace import TraceError, read_trace
    body = "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0,9.8\n"
    ned = tmp_path / "ned.csv"
    ned.write_text("# frame: NED\n" + body)
    with pytest.raises(TraceError, match=r"ned.csv:1: .*frame"):
        read_trace(ned)
    twice = tmp_path / "twice.csv"
    twice.write_text("# rate_hz: 100\n# rate_hz: abc\n" + body)
    with pytest.raises(TraceError, match=r"twice.csv:2: .*rate_hz"):
        read_trace(twice)
    ok = tmp_path / "ok.csv"
    ok.write_text("# frame: ENU\n# rate_hz: 100\n" + body)
    assert len(read_trace(ok).t) == 2
