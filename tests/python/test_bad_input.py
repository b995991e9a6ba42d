# SPDX-License-Identifier: MIT
"""Issue 7, "Bad input everywhere", end to end against the real programs (each run as its own process, the way a
person runs it): malformed traces, garbage and truncated frames on the serial line, a serial port that disappears
mid-stream, an I2C device that stops answering, and a full disk while logging. Each must give a clear message (one
line that says what and where), a non-zero exit where the job failed, never a traceback, crash or hang, and no
data already written may be lost.

Deeper, unit-level coverage lives next to each part and is not repeated here: every malformed-trace rule of the C
reader (test_replay_errors.py, tests/c/test_trace.c) and of the Python one (test_trace_io.py); the decoder's
counting of every rejection reason (test_protocol_decoder.py); the simulated devices' injected faults -- NACK,
stuck data-ready, FIFO overflow, WHO_AM_I mismatch -- against the C drivers (tests/c/test_simdev.c and
tests/c/test_drivers.c); the command parser fed random bytes (tests/c/test_command.c).

Needs $ORIENT_BUILD_DIR/orientd (default build/orientd) for the cases that run orientd; they skip, saying so,
without it. The host tools run as ``python -m orient.cli`` / ``python -m imusim.cli`` with this interpreter.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
import tty
from pathlib import Path

import numpy as np
import pytest

from orient import protocol as P

ROOT = Path(__file__).resolve().parents[2]
ORIENTD = Path(os.environ.get("ORIENT_BUILD_DIR", ROOT / "build")) / "orientd"
PY = sys.executable
needs_orientd = pytest.mark.skipif(not (ORIENTD.is_file() and os.access(ORIENTD, os.X_OK)),
                                   reason=f"orientd is not built at {ORIENTD} (build it, or set ORIENT_BUILD_DIR)")


# ----------------------------------------------------------------------------------------------- helpers
def run(argv, timeout=30, **kw):
    return subprocess.run([str(a) for a in argv], capture_output=True, timeout=timeout, **kw)


def orient(*args, timeout=30, **kw):
    return run([PY, "-m", "orient.cli", *args], timeout=timeout, **kw)


def imusim(*args, timeout=30):
    return run([PY, "-m", "imusim.cli", *args], timeout=timeout)


def assert_one_clear_line(proc, prog, *words):
    """Failed with a status (not a signal), and said why in exactly one line starting with the program's name."""
    err = proc.stderr.decode("utf-8", "replace")
    assert proc.returncode > 0, f"{prog}: exit {proc.returncode}, want a non-zero status; stderr: {err!r}"
    assert "Traceback" not in err, f"{prog} crashed with a traceback:\n{err}"
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, f"{prog}: want one line on stderr, got {len(lines)}: {err!r}"
    assert lines[0].startswith(prog + ":"), lines[0]
    for w in words:
        assert w in lines[0], f"{prog}: {w!r} not in {lines[0]!r}"
    return lines[0]


def read_log(path):
    """(header, rows as lists of strings) of an orient log CSV, after checking that it is whole."""
    text = Path(path).read_text(encoding="utf-8")
    assert text.endswith("\n"), f"{path} ends in the middle of a line"
    lines = [ln for ln in text.splitlines() if not ln.startswith("#")]
    header = lines[0].split(",")
    rows = [ln.split(",") for ln in lines[1:]]
    assert all(len(r) == len(header) for r in rows), "a row with the wrong number of fields"
    return header, rows


def log_columns(path):
    header, rows = read_log(path)
    col = {h: i for i, h in enumerate(header)}
    seq = np.array([int(r[col["seq"]]) for r in rows], np.int64)
    t = np.array([float(r[col["t"]]) for r in rows])
    q = np.array([[float(r[col[c]]) for c in ("qw", "qx", "qy", "qz")] for r in rows]).reshape(-1, 4)
    return seq, t, q


def logged_seqs(path) -> list:
    """The seq column of the complete rows `orient log` has on disk so far (in FILE.part while it runs: it writes
    whole lines at least every FLUSH_PERIOD_S; a line still being written is not counted)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        return []
    lines = [ln for ln in text.split("\n")[:-1] if ln and not ln.startswith("#")]
    if not lines:
        return []
    i = lines[0].split(",").index("seq")
    return [int(ln.split(",")[i]) for ln in lines[1:]]


def split_frames(stream: bytes):
    """The frames of a byte stream (the bytes between 0x00 delimiters), each with the message it decodes to."""
    out = []
    for raw in stream.split(b"\0")[:-1]:
        if raw:
            msgs = P.Decoder().feed(raw + b"\0")
            assert len(msgs) == 1, "the capture from orientd holds a frame that does not decode"
            out.append((raw, msgs[0]))
    return out


def join_frames(frames):
    return b"\0" + b"".join(raw + b"\0" for raw in frames)


# ----------------------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def good_trace(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad_input")
    path = d / "good.csv"
    r = imusim("generate", "random", "--rate", "200", "--duration", "3", "--seed", "3", "-o", path)
    assert r.returncode == 0, r.stderr.decode()
    return path


@pytest.fixture(scope="module")
def long_trace(tmp_path_factory):
    """For orientd --realtime runs that the test ends itself: long enough that no slow start-up of the other side
    (a Python logger on a loaded machine) lets the trace run out first."""
    path = tmp_path_factory.mktemp("bad_input_long") / "long.csv"
    r = imusim("generate", "random", "--rate", "200", "--duration", "60", "--seed", "3", "-o", path)
    assert r.returncode == 0, r.stderr.decode()
    return path


@pytest.fixture(scope="module")
def capture(good_trace):
    """What orientd sends for 400 samples of the trace: ORIENTATION frames with all content, plus TEXT/STATUS."""
    if not (ORIENTD.is_file() and os.access(ORIENTD, os.X_OK)):
        pytest.skip(f"orientd is not built at {ORIENTD} (build it, or set ORIENT_BUILD_DIR)")
    r = run([ORIENTD, "--imu", "sim", "--trace", good_trace, "--fast", "--port", "-", "--content", "all",
             "--mode", "9d", "--count", "400"])
    assert r.returncode == 0, r.stderr.decode()
    frames = split_frames(r.stdout)
    orient_frames = [(raw, m) for raw, m in frames if isinstance(m, P.Orientation)]
    assert len(orient_frames) == 400
    return frames


# ----------------------------------------------------------------------------------------------- malformed traces
H = "t,gx,gy,gz,ax,ay,az,qw,qx,qy,qz\n"
R0 = "0,0,0,0,0,0,9.81,1,0,0,0\n"
R1 = "0.01,0,0,0,0,0,9.81,1,0,0,0\n"
# name -> (content, the "file:line" the message must name: None = the file only)
MALFORMED = {
    "text_in_number": (H + R0 + "0.01,0,0,0,0,0,9.81,1,abc,0,0\n", 3),
    "time_goes_back": (H + R0 + R1 + "0.005,0,0,0,0,0,9.81,1,0,0,0\n", 4),
    "wrong_field_count": (H + R0 + "0.01,0,0,0,0,9.81,1,0,0,0\n", 3),
    "empty_file": ("", None),
    "binary_garbage": (bytes(np.random.default_rng(5).integers(0, 256, 3000, dtype=np.uint8)), None),
}


@pytest.fixture(scope="module")
def malformed(tmp_path_factory):
    d = tmp_path_factory.mktemp("malformed")
    out = {}
    for name, (content, line) in MALFORMED.items():
        p = d / f"{name}.csv"
        (p.write_bytes if isinstance(content, bytes) else p.write_text)(content)
        out[name] = (p, line)
    return out


def where(path, line):
    return f"{path.name}:{line}" if line else path.name


@needs_orientd
@pytest.mark.parametrize("name", MALFORMED)
def test_malformed_trace_to_orientd_replay_and_sim(malformed, name):
    path, line = malformed[name]
    assert_one_clear_line(run([ORIENTD, "--replay", path]), "orientd", where(path, line))
    # The streaming path loads the trace for the simulated IMU with the same reader, before opening any port.
    r = run([ORIENTD, "--imu", "sim", "--trace", path, "--fast", "--port", "-"])
    assert r.stdout == b"", "orientd streamed something from a malformed trace"
    assert_one_clear_line(r, "orientd", where(path, line))


@pytest.mark.parametrize("name", MALFORMED)
def test_malformed_trace_to_imusim_and_orient_eval(malformed, good_trace, name):
    path, line = malformed[name]
    assert_one_clear_line(imusim("allan", path), "imusim", where(path, line))
    assert_one_clear_line(imusim("plot", path, "-o", path.with_suffix(".png")), "imusim", where(path, line))
    assert not path.with_suffix(".png").exists()
    # As the trace of `orient eval`, and as its estimate (and as what `orient plot` draws).
    assert_one_clear_line(orient("eval", good_trace, path), "orient eval", where(path, line))
    assert_one_clear_line(orient("eval", path, good_trace), "orient eval", path.name)
    assert_one_clear_line(orient("plot", path, "-o", path.with_suffix(".svg")), "orient plot", path.name)
    assert not path.with_suffix(".svg").exists()


@needs_orientd
def test_missing_trace_file_is_named(tmp_path):
    gone = tmp_path / "no_such_trace.csv"
    assert_one_clear_line(run([ORIENTD, "--replay", gone]), "orientd", gone.name)
    assert_one_clear_line(imusim("allan", gone), "imusim", gone.name)
    assert_one_clear_line(orient("eval", gone, gone), "orient eval", gone.name)


# ----------------------------------------------------------------------------------------------- serial line
def test_garbage_and_truncated_frames_counted_log_still_valid(capture, tmp_path):
    """orient log --port FILE on orientd's real byte stream with damage of every kind: the intact frames are all
    logged, exactly (same quaternions as the clean stream), nothing damaged is logged, the damage is counted."""
    rng = np.random.default_rng(11)
    frames = [raw for raw, _ in capture]
    msgs = [m for _, m in capture]
    lost = set()          # seq of every frame the damage destroys
    damaged = []
    swallowed = False
    for i, raw in enumerate(frames):
        kind = i % 50
        if swallowed:
            swallowed = False
            continue
        if kind == 10:      # random garbage between two frames, with zeros in it (several bad frames)
            damaged.append(bytes(rng.integers(0, 256, 300, dtype=np.uint8)))
            damaged.append(raw)
        elif kind == 20:    # a frame cut short (its tail lost on the line), delimiter kept
            damaged.append(raw[: len(raw) // 2])
            lost.add(msgs[i].seq)
        elif kind == 30:    # a flipped bit (CRC error)
            b = bytearray(raw)
            b[len(b) // 2] ^= 0x10
            damaged.append(bytes(b).replace(b"\0", b"\1"))
            lost.add(msgs[i].seq)
        elif kind == 40:    # a frame cut short AND its delimiter lost: it swallows the next frame too
            damaged.append(raw[:20] + frames[i + 1])
            lost.update({msgs[i].seq, msgs[i + 1].seq})
            swallowed = True
        else:
            damaged.append(raw)
    stream = b"\0" + b"\0".join(damaged) + b"\0" + frames[5][:17]  # ends with a frame still arriving
    cap = tmp_path / "damaged.bin"
    cap.write_bytes(stream)
    out = tmp_path / "log.csv"
    r = orient("log", "--port", cap, "-o", out, "-q")
    err = r.stderr.decode()
    # The whole capture was read, but damaged frames are missing by sequence number: exit 5 (data lost).
    assert r.returncode == 5 and "Traceback" not in err, err
    assert out.exists() and not Path(str(out) + ".part").exists()
    seq, t, q = log_columns(out)
    want = [m for m in msgs if isinstance(m, P.Orientation) and m.seq not in lost]
    assert list(seq) == [m.seq for m in want], "the log is not exactly the intact frames, in order"
    assert np.allclose(q, [m.q for m in want], rtol=0, atol=1e-8)
    assert np.all(np.diff(t) > 0)
    # Counted, and said: every destroyed frame is a sequence gap; the bad frames and skipped bytes are named.
    dec = P.Decoder()
    dec.feed(stream)
    cnt = dec.counters
    assert cnt.dropped_frames == len(lost) and cnt.bad_crc > 0 and cnt.garbage_bytes > 300, cnt.as_dict()
    assert f"dropped {len(lost)}," in err and f"CRC errors {cnt.bad_crc}," in err, err
    assert f"garbage {cnt.garbage_bytes} B" in err, err


class Pty:
    """A pseudo-terminal owned by the test: it writes the device's bytes into the master; `orient log` opens the
    slave through pyserial like a serial port."""

    def __init__(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def write(self, data: bytes) -> None:
        while data:
            data = data[os.write(self.master, data):]

    def close(self):
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


def wait_until(cond, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out after {timeout} s: {what}")


def test_port_disappears_mid_stream_with_garbage_on_the_line(capture, tmp_path):
    """Garbage on a live pty, then the port vanishes mid-frame (master closed): the log ends by itself with a
    clear reason and exit 0, the file is complete, and every row read before the end is in it."""
    frames = [raw for raw, _ in capture]
    first = join_frames(frames[:200])
    first = first[:3000] + bytes(range(1, 200)) + b"\0" + first[3000:]  # garbage that resyncs at the zero
    pty = Pty()
    out = tmp_path / "pty.csv"
    proc = subprocess.Popen([PY, "-m", "orient.cli", "log", "--port", pty.path, "-o", str(out), "-q",
                             "--duration", "60"], stderr=subprocess.PIPE)
    part = Path(str(out) + ".part")

    def wait_logged(data):
        """Until the log has every intact ORIENTATION frame of data on disk, perhaps but the last (an instant is
        written once its partner frame or the next instant arrives, or the link has been quiet for 50 ms): then the
        reader has taken all of it."""
        want = [m.seq for m in P.Decoder().feed(data) if isinstance(m, P.Orientation)]
        wait_until(lambda: logged_seqs(part)[-1:] in (want[-2:-1], want[-1:]), 20,
                   "orient log to read what was written")

    try:
        wait_until(part.exists, 20, "orient log to open the pty")
        pty.write(first)
        wait_logged(first)
        rest = join_frames(frames[200:300])
        rest = rest[: len(rest) - 30]  # the last frame is cut by the "unplug"
        pty.write(rest)
        written = first + rest
        wait_logged(written)
        os.close(pty.master)
        _, err = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
        pty.close()
    err = err.decode()
    # Unplugged before the requested 60 s: exit 4 (cut short), what arrived is kept.
    assert proc.returncode == 4 and "Traceback" not in err, err
    assert any(w in err for w in ("went away", "closed", "read failed")), f"no reason given for the end: {err!r}"
    assert out.exists() and not Path(str(out) + ".part").exists()
    seq, _, q = log_columns(out)
    # Every ORIENTATION frame that reached the host before the port went away is in the log (the decoder over
    # the exact bytes written says which survived the garbage and the cut), and nothing else.
    want = [m for m in P.Decoder().feed(written) if isinstance(m, P.Orientation)]
    assert len(want) > 250
    assert list(seq) == [m.seq for m in want] and np.allclose(q, [m.q for m in want], rtol=0, atol=1e-8)
    assert f"; {len(seq)} rows in" in err


@needs_orientd
def test_orientd_killed_while_logging(long_trace, tmp_path):
    """The device side dies (SIGKILL: no flush, no goodbye) while `orient log` reads its pty at 200 Hz: the log
    ends by itself, complete, with no hole in what it has. orientd starts stopped and gets START once the logger
    has the port open, so that no frame is lost to a logger still starting up (that would be a gap, not this).
    The trace is long (its time runs while stopped too) and the kill waits for rows on disk, not for a time."""
    link = tmp_path / "pty"
    d = subprocess.Popen([str(ORIENTD), "--imu", "sim", "--trace", str(long_trace), "--realtime", "--port", "pty",
                          "--pty-link", str(link), "--content", "all", "--stopped"], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    out = tmp_path / "killed.csv"
    lg = None
    try:
        wait_until(link.is_symlink, 10, "orientd's pty")
        slave = os.path.realpath(link)
        lg = subprocess.Popen([PY, "-m", "orient.cli", "log", "--port", slave, "-o", str(out), "-q",
                               "--duration", "60"], stderr=subprocess.PIPE)
        wait_until(lambda: Path(str(out) + ".part").exists(), 20, "orient log to open the pty")
        fd = os.open(slave, os.O_WRONLY | os.O_NOCTTY)
        os.write(fd, b"\0" + P.Encoder(seq=1).command(P.CMD_START))  # writing does not take the logger's bytes
        os.close(fd)
        wait_until(lambda: len(logged_seqs(str(out) + ".part")) > 60 or d.poll() is not None, 30,
                   "orient log to write rows")
        assert d.poll() is None, "orientd ended before it was killed"
        d.kill()
        d.wait(5)
        _, err = lg.communicate(timeout=15)
    finally:
        for p in (d, lg):
            if p is not None and p.poll() is None:
                p.kill()
    err = err.decode()
    # The device died before the requested 60 s: exit 4 (cut short), the rows received are kept.
    assert lg.returncode == 4 and "Traceback" not in err, err
    assert out.exists() and not Path(str(out) + ".part").exists()
    seq, t, q = log_columns(out)
    assert len(seq) > 60, f"only {len(seq)} rows"
    steps = np.rint(np.diff(t) * 200).astype(int)
    assert np.all(steps == 1), "a hole in the logged timestamps"
    assert np.allclose(np.linalg.norm(q, axis=1), 1, atol=1e-6)
    assert "dropped 0," in err


@needs_orientd
def test_garbage_on_orientds_command_path(long_trace, tmp_path):
    """Random bytes written to orientd's port (its command input) while it streams: it keeps streaming without a
    gap, counts them, and still answers a valid command afterwards."""
    link = tmp_path / "pty"
    d = subprocess.Popen([str(ORIENTD), "--imu", "sim", "--trace", str(long_trace), "--realtime", "--port", "pty",
                          "--pty-link", str(link), "--status-period", "200"], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    dec = P.Decoder()
    msgs = []
    try:
        wait_until(link.is_symlink, 10, "orientd's pty")
        fd = os.open(os.path.realpath(link), os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        tty.setraw(fd)

        def pump(seconds, until=None):
            """Read for `seconds`, or until until() holds (then `seconds` is a generous deadline), or to the end of
            the stream (orientd gone: the pty hangs up, reads return nothing)."""
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                if until is not None and until():
                    return
                try:
                    chunk = os.read(fd, 65536)
                except BlockingIOError:
                    time.sleep(0.005)
                    continue
                except OSError:  # EIO: the other side is closed
                    return
                if not chunk:
                    return
                msgs.extend(dec.feed(chunk))
            assert until is None or until(), "timed out after %.0f s reading orientd's pty" % seconds

        def reply():
            return [m for m in msgs if isinstance(m, P.Reply) and m.cmd_seq == 500]

        def orientations():
            return sum(isinstance(m, P.Orientation) for m in msgs)

        pump(0.3)
        rng = np.random.default_rng(2)
        for _ in range(8):
            os.write(fd, bytes(rng.integers(0, 256, 512, dtype=np.uint8)))
            pump(0.05)
        os.write(fd, b"\0" + P.Encoder(seq=500).command(P.CMD_GET_STATUS))
        pump(20, until=lambda: reply() or d.poll() is not None)
        assert d.poll() is None, "orientd died on garbage: " + d.stderr.read().decode()
        # Streaming goes on after the garbage and the reply: 100 more frames (half a second of them).
        n = orientations()
        pump(20, until=lambda: orientations() >= n + 100 or d.poll() is not None)
        assert d.poll() is None, "orientd died on garbage: " + d.stderr.read().decode()
        d.send_signal(signal.SIGTERM)
        pump(20)  # to the end of the stream
        os.close(fd)
        assert d.wait(10) == 0
    finally:
        if d.poll() is None:
            d.kill()
    replies = reply()
    assert replies and replies[0].ok, "no OK reply to GET_STATUS after the garbage"
    st = P._status_from(replies[0].seq, replies[0].t_us, replies[0].results)
    assert st.cmd_crc_errors + st.cmd_rejected > 0, "the garbage was not counted"
    assert dec.counters.rejected == 0 and dec.counters.dropped_frames == 0, dec.counters.as_dict()
    assert sum(isinstance(m, P.Orientation) for m in msgs) > 200


# ----------------------------------------------------------------------------------------------- I2C
# fakebus has no fault injection of its own; a device that stops answering is one that leaves the bus (an absent
# address NACKs: OSError ENXIO, like i2c-dev). The wrapper removes every device once the simulated clock passes
# DIE_AT and then runs the real `orient record` main.
DYING_BUS = r"""
import sys
import orient.cli as cli
die_at = float(sys.argv[1])
real_open = cli.open_bus
class Dying:
    def __init__(self, bus):
        self.bus = bus
    def __getattr__(self, name):
        attr = getattr(self.bus, name)
        if name in ("clock", "sleep", "close") or not callable(attr):
            return attr
        def call(*a, **kw):
            if self.bus.t >= die_at:
                self.bus.devices.clear()
                self.bus.ak = None
            return attr(*a, **kw)
        return call
cli.open_bus = lambda spec: Dying(real_open(spec))
sys.exit(cli.main(sys.argv[2:]))
"""


def test_i2c_device_absent_is_a_clear_error(tmp_path):
    out = tmp_path / "rec.csv"
    r = orient("record", "--bus", "fake:lsm6dso", "--imu", "mpu9250", "-o", out, "--count", "10")
    assert_one_clear_line(r, "orient record", "0x68")
    assert not out.exists()


def test_i2c_device_stops_answering_mid_record(tmp_path):
    """The sensor NACKs from t = 1 s on (simulated bus time) of a 3 s recording at 200 Hz: a clear message naming
    the part and the failure, a non-zero exit, and the ~180 samples read before it are not thrown away."""
    out = tmp_path / "rec.csv"
    r = run([PY, "-c", DYING_BUS, "1.0", "record", "--bus", "fake:mpu9250", "--imu", "mpu9250", "-o", out,
             "--duration", "3"])
    line = assert_one_clear_line(r, "orient record", "mpu9250")
    assert "acknowledge" in line or "fail" in line, line
    # The samples recorded before the device went away must be kept (as Ctrl-C keeps them), as a valid trace.
    assert out.exists(), ("orient record discarded every sample recorded before the device stopped answering "
                          f"({line!r})")
    from orient.trace import read_trace

    tr = read_trace(str(out))
    assert 150 <= len(tr) <= 200 and np.all(np.diff(tr.t) > 0)


# ----------------------------------------------------------------------------------------------- full disk
@pytest.fixture
def tiny_disk(tmp_path):
    """A 16 KiB tmpfs (root can mount one); else None (the /dev/full case below still runs)."""
    mnt = tmp_path / "tiny"
    mnt.mkdir()
    r = (subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16k", "tmpfs", str(mnt)], capture_output=True)
         if shutil.which("mount") and os.geteuid() == 0 else None)
    if r is None or r.returncode != 0:
        yield None
        return
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_disk_full_while_logging(capture, tmp_path, tiny_disk):
    """orient log onto a disk that fills up (a 16 KiB tmpfs; the 400-frame log is 60-80 KiB): a clear message,
    exit 1, the file renamed into place, whole lines only, and every row in it exactly the device's frame."""
    if tiny_disk is None:
        pytest.skip("cannot mount a tmpfs here (not root?); the /dev/full case covers the message")
    stream = join_frames([raw for raw, _ in capture])
    cap = tmp_path / "cap.bin"
    cap.write_bytes(stream)
    full = orient("log", "--port", cap, "-o", tmp_path / "all.csv", "-q")
    assert full.returncode == 0
    out = tiny_disk / "log.csv"
    r = orient("log", "--port", cap, "-o", out, "-q")
    err = r.stderr.decode()
    assert r.returncode == 1 and "Traceback" not in err, err
    assert "disk is full" in err and str(out) in err, err
    assert out.exists() and not Path(str(out) + ".part").exists()
    seq, t, q = log_columns(out)
    seq_all, t_all, q_all = log_columns(tmp_path / "all.csv")
    assert 20 < len(seq) < len(seq_all), f"{len(seq)} of {len(seq_all)} rows"
    assert np.array_equal(seq, seq_all[: len(seq)]) and np.array_equal(q, q_all[: len(seq)])
    assert f"; {len(seq)} rows in" in err


def test_unwritable_log_target_dev_full(capture, tmp_path):
    """A .part name that is a planted symlink (here to /dev/full) is never written through (issue 12, item 6): a
    clear message, exit 1, nothing hangs, the link and its target untouched. (The disk filling up while logging is
    test_disk_full_while_logging.)"""
    cap = tmp_path / "cap.bin"
    cap.write_bytes(join_frames([raw for raw, _ in capture]))
    out = tmp_path / "log.csv"
    os.symlink("/dev/full", str(out) + ".part")
    r = orient("log", "--port", cap, "-o", out, "-q")
    err = r.stderr.decode()
    assert r.returncode == 1 and "Traceback" not in err, err
    assert ".part exists" in err and os.readlink(str(out) + ".part") == "/dev/full" and not out.exists()


def test_log_to_a_folder_that_does_not_exist(capture, tmp_path):
    cap = tmp_path / "cap.bin"
    cap.write_bytes(join_frames([raw for raw, _ in capture]))
    out = tmp_path / "no" / "such" / "dir" / "log.csv"
    assert_one_clear_line(orient("log", "--port", cap, "-o", out, "-q"), "orient log", str(out))
