# SPDX-License-Identifier: MIT
"""Issue 12, host side: each reproduction of the issue, as a regression test.

1. device restarts (a new segment, nothing dropped; --on-restart stop exits 7), 2. exclusive port open ("port
busy: PID ...", exit 6) and cut-short logs (exit 4), 4. NaN/inf/zero quaternions (flagged, never made-up angles;
plot and eval still read the log), 5. `orient send` value checks (the shared vectors of
tests/vectors/protocol/command_limits.txt), 6. output files (O_EXCL|O_NOFOLLOW part file, --force, -o a directory,
plot -o DIR/), 7. nothing lost at start (the port is not flushed at open), 8. diagnoses (a delimiter-less stream
exits 8, eval without time overlap, a log refused as truth, permission hints, no interactive matplotlib backend).
Fake devices are pseudo-terminals fed by an encoder; the real orientd where it is built ($ORIENT_BUILD_DIR).
"""
from __future__ import annotations

import errno
import os
import subprocess
import sys
import threading
import time
import tty
from pathlib import Path

import numpy as np
import pytest

from orient import protocol as P
from orient.cli import main
from orient.rotation import quat_from_rpy

ROOT = Path(__file__).resolve().parents[2]
ORIENTD = Path(os.environ.get("ORIENT_BUILD_DIR", ROOT / "build")) / "orientd"
PY = sys.executable
VECTORS = ROOT / "tests" / "vectors" / "protocol" / "command_limits.txt"


def _stream(n=300, dt_us=5000, t0_us=1_000_000, seq=0, samples=True, uptime0_ms=None, bad=None):
    """Frames as orientd sends them (SAMPLE then ORIENTATION of an instant, a STATUS every 100). bad: {i: q}."""
    enc = P.Encoder(seq)
    out = bytearray()
    for i in range(n):
        t = t0_us + i * dt_us
        q = quat_from_rpy(np.array([0.3 * np.sin(i / 40), 0.2, 0.01 * i]))
        if bad and i in bad:
            q = bad[i]
        if samples:
            out += enc.sample(t, (0.01 * i, 0.02, -0.03), (0.1, 0.2, 9.81), (20.0, 1.0, -40.0))
        out += enc.orientation(t, q, bias=(1e-3, 0, 0), std=(0.01, 0.1), flags=0x11)
        if i % 100 == 0:
            up = (t // 1000) if uptime0_ms is None else uptime0_ms + i * dt_us // 1000
            out += enc.status(t, uptime_ms=up)
    return bytes(out)


def _log_columns(path):
    """The log's columns by name (NaN where empty)."""
    lines = [ln for ln in Path(path).read_text().splitlines() if not ln.startswith("#")]
    head = lines[0].split(",")
    rows = [[float(x) if x else np.nan for x in ln.split(",")] for ln in lines[1:]]
    a = np.array(rows, dtype=float).reshape(len(rows), len(head))
    return {h: a[:, k] for k, h in enumerate(head)}


def _rows_on_disk(path) -> int:
    """Complete data rows on disk so far ('#' lines and the header aside)."""
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        return 0
    return max(0, sum(1 for ln in text.split("\n")[:-1] if ln and not ln.startswith("#")) - 1)


class _Pty:
    def __init__(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def close(self):
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


def _wait_until(cond, what, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"not within {timeout:g} s: {what}"
        time.sleep(0.01)


def _orient(*args, **kw):
    return subprocess.run([PY, "-m", "orient.cli", *map(str, args)], capture_output=True, timeout=60, **kw)


# ---- 1. device restarts ------------------------------------------------------------------------------------

def test_restart_continues_as_a_new_segment_nothing_dropped(tmp_path, capsys):
    # Session 1: 10 s of device time at seq 0..; session 2 starts again at t = 1 s, seq 0 (the splice).
    a = _stream(2000, t0_us=1_000_000)
    b = _stream(300, t0_us=1_000_000)
    cap = tmp_path / "two.bin"
    cap.write_bytes(a + b)
    out = tmp_path / "r.csv"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 0
    err = capsys.readouterr().err
    assert "device restarted" in err and "segment 1" in err and "not written" not in err
    c = _log_columns(out)
    assert len(c["t"]) == 2300  # every row received
    assert list(np.unique(c["segment"])) == [0, 1] and (c["segment"][:2000] == 0).all()
    assert np.allclose(c["device_t"][2000:], 1.0 + 0.005 * np.arange(300))
    assert np.allclose(c["device_t"][:2000], c["t"][:2000])
    assert np.all(np.diff(c["t"]) > 0) and np.all(np.diff(c["host_mono"]) >= 0)
    from orient.trace import read_trace

    assert len(read_trace(str(out))) == 2300  # still one valid trace

    # Asked to stop at a restart: exit 7, the first session's rows kept.
    out2 = tmp_path / "stop.csv"
    assert main(["log", "-i", str(cap), "-o", str(out2), "-q", "--on-restart", "stop"]) == 7
    assert "--on-restart stop" in capsys.readouterr().err
    assert len(_log_columns(out2)["t"]) == 2000


def test_restart_seen_by_sequence_and_by_status_uptime(tmp_path, capsys):
    # A device clock that keeps running across the restart (time goes on), but the sequence starts over far back.
    a = _stream(1500, t0_us=1_000_000, seq=0)
    b = _stream(100, t0_us=1_000_000 + 1500 * 5000 + 5000, seq=0)
    cap = tmp_path / "seq.bin"
    cap.write_bytes(a + b)
    out = tmp_path / "seq.csv"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 0
    assert "sequence number fell back" in capsys.readouterr().err
    c = _log_columns(out)
    assert len(c["t"]) == 1600 and (c["segment"][1500:] == 1).all() and (c["segment"][:1500] == 0).all()
    # Time and sequence both go on (the seq just continues), only STATUS says the device started over.
    a = _stream(300, t0_us=1_000_000, seq=0, uptime0_ms=500_000)
    b = _stream(300, t0_us=1_000_000 + 300 * 5000, seq=(300 * 2 + 3) & 0xFFFF, uptime0_ms=10)
    cap.write_bytes(a + b)
    out = tmp_path / "up.csv"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 0
    assert "uptime fell" in capsys.readouterr().err
    c = _log_columns(out)
    assert len(c["t"]) == 600 and c["segment"][0] == 0 and c["segment"][-1] == 1


def test_orientd_restart_piped_repro(tmp_path):
    """The issue's reproduction: two orientd runs through one pipe into orient log --input -."""
    if not ORIENTD.exists():
        pytest.skip(f"{ORIENTD} not built")
    from orient.trace import Trace, read_trace, write_trace

    n = 600
    t = np.arange(n) / 200.0
    write_trace(str(tmp_path / "t.csv"), Trace(t, np.zeros((n, 3)) + [0.01, 0, 0], np.tile([0, 0, 9.81], (n, 1)),
                                              None, None, None, {"source": "test_host_hardening"}))
    d = f"{ORIENTD} --imu sim --trace {tmp_path / 't.csv'} --fast --port - --samples"
    out = tmp_path / "r.csv"
    r = subprocess.run(f"({d} --duration 2; {d}) | {PY} -m orient.cli log --input - -o {out} -q", shell=True,
                       capture_output=True, timeout=120)
    err = r.stderr.decode()
    assert r.returncode == 0, err
    assert "device restarted" in err and "not written" not in err
    c = _log_columns(out)
    seg = c["segment"]
    assert (seg == 0).sum() >= 350 and (seg == 1).sum() >= 550, (seg == 0).sum()
    assert len(read_trace(str(out))) == len(seg)


# ---- 2. exclusive open, cut short --------------------------------------------------------------------------

def test_second_logger_on_a_port_is_refused_with_the_pid(tmp_path, capsys):
    pty = _Pty()
    out = tmp_path / "a.csv"
    first = subprocess.Popen([PY, "-m", "orient.cli", "log", "--port", pty.path, "-o", str(out), "-q",
                              "--duration", "30"], stderr=subprocess.PIPE)
    try:
        _wait_until(lambda: Path(str(out) + ".part").exists(), "the first logger to open the port")
        rc = main(["log", "--port", pty.path, "-o", str(tmp_path / "b.csv"), "-q", "--duration", "1"])
        err = capsys.readouterr().err
        assert rc == 6, err
        line = [ln for ln in err.splitlines() if ln.strip()]
        assert len(line) == 1 and f"port busy: PID {first.pid}" in line[0] and "orient" in line[0], err
        assert not (tmp_path / "b.csv").exists() and not (tmp_path / "b.csv.part").exists()
        assert main(["listen", "--port", pty.path, "--duration", "1"]) == 6
        # The first one still gets everything: nobody took its bytes.
        os.write(pty.master, _stream(100))
        _wait_until(lambda: _rows_on_disk(Path(str(out) + ".part")) >= 100, "the first logger's rows")
    finally:
        first.terminate()
        _, err = first.communicate(timeout=20)
        pty.close()
    assert first.returncode == 4, err  # SIGTERM before the requested 30 s: cut short, rows kept
    assert len(_log_columns(out)["t"]) == 100
    # Once it is gone the port opens again.
    pty = _Pty()
    try:
        os.write(pty.master, _stream(20))
        assert main(["listen", "--port", pty.path, "--count", "5"]) == 0
    finally:
        pty.close()


def test_another_program_holding_the_port_is_named(capsys):
    """A program that takes no lock (root may open a TIOCEXCL port too) can read bytes meant for the log: named."""
    pty = _Pty()
    with open(pty.path, "rb") as f:
        holder = subprocess.Popen(["sleep", "30"], stdin=f)
    try:
        os.write(pty.master, _stream(10))
        assert main(["listen", "--port", pty.path, "--count", "3"]) == 0
        err = capsys.readouterr().err
        assert f"is also open in PID {holder.pid} (sleep 30)" in err
    finally:
        holder.kill()
        holder.wait()
        pty.close()


def test_killed_logger_leaves_no_reader_holding_the_port(tmp_path, capsys):
    """orient log reads a port through a child process (orient.log.ForkReader): SIGKILL of the logger must not
    leave that child holding the port (and its lock)."""
    pty = _Pty()
    out = tmp_path / "k.csv"
    lg = subprocess.Popen([PY, "-m", "orient.cli", "log", "--port", pty.path, "-o", str(out), "-q"],
                          stderr=subprocess.DEVNULL)
    try:
        _wait_until(lambda: Path(str(out) + ".part").exists(), "the logger to open the port")
        os.write(pty.master, _stream(20))
        _wait_until(lambda: _rows_on_disk(Path(str(out) + ".part")) >= 19, "the logger's rows")
        lg.kill()
        lg.wait(10)
        deadline = time.monotonic() + 10
        while True:
            os.write(pty.master, _stream(5))
            rc = main(["listen", "--port", pty.path, "--count", "2"])
            if rc != 6 or time.monotonic() > deadline:
                break
            time.sleep(0.2)
        assert rc == 0, capsys.readouterr().err
    finally:
        if lg.poll() is None:
            lg.kill()
        pty.close()


@pytest.mark.parametrize("reader", ["fork", "thread"])
def test_host_time_is_each_frames_arrival(tmp_path, monkeypatch, reader):
    """host_time/host_mono are when the frame's bytes arrived (the read that brought them), not when a batch was
    decoded: two bursts 0.4 s apart keep their own times, whichever reader copies the port."""
    if reader == "thread":
        monkeypatch.setenv("ORIENT_LOG_READER", "thread")
    pty = _Pty()
    out = tmp_path / "h.csv"
    res = {}
    th = threading.Thread(target=lambda: res.setdefault("rc", main(["log", "--port", pty.path, "-o", str(out), "-q",
                                                                    "--count", "40"])), daemon=True)
    th.start()
    _wait_until(lambda: Path(str(out) + ".part").exists(), "the logger to open the port")
    first = _stream(20, samples=False)  # 20 ORIENTATION frames and a STATUS: seq 0..20
    second = _stream(20, t0_us=1_000_000 + 20 * 5000, seq=21, samples=False)
    t1 = time.monotonic()
    os.write(pty.master, first)
    time.sleep(0.4)
    t2 = time.monotonic()
    os.write(pty.master, second)
    th.join(20)
    pty.close()
    assert res.get("rc") == 0
    c = _log_columns(out)
    m = c["host_mono"]
    assert len(m) == 40
    assert np.all(np.abs(m[:20] - t1) < 0.2) and np.all(np.abs(m[20:] - t2) < 0.2), (m - t1).round(3)
    assert m[20] - m[19] > 0.3
    assert np.allclose(c["host_time"] - m, c["host_time"][0] - m[0], atol=0.05)


def test_listen_cut_short_and_complete(tmp_path, capsys):
    cap = tmp_path / "c.bin"
    cap.write_bytes(_stream(50))
    assert main(["listen", "-i", str(cap)]) == 0  # the input read to its end
    pty = _Pty()
    res = {}
    th = threading.Thread(target=lambda: res.setdefault("rc", main(["listen", "--port", pty.path, "--duration",
                                                                    "30"])), daemon=True)
    th.start()
    time.sleep(0.5)
    os.write(pty.master, _stream(20))
    time.sleep(0.3)
    os.close(pty.slave)
    os.close(pty.master)
    th.join(15)
    assert res.get("rc") == 4 and "cut short" in capsys.readouterr().err


# ---- 4. invalid quaternions --------------------------------------------------------------------------------

def test_nan_inf_zero_quaternion_rows_are_flagged_not_made_up(tmp_path, capsys):
    nan, inf = float("nan"), float("inf")
    bad = {10: (nan, 0, 0, 0), 11: (inf, 0, 0, 0), 12: (0, 0, 0, 0), 13: (nan, nan, nan, nan), 14: (2, 0, 0, 0)}
    cap = tmp_path / "bad.bin"
    cap.write_bytes(_stream(100, bad=bad))
    out = tmp_path / "bad.csv"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 0
    assert "5 rows with an invalid quaternion" in capsys.readouterr().err
    c = _log_columns(out)
    assert len(c["t"]) == 100
    q = np.stack([c[k] for k in ("qw", "qx", "qy", "qz")], axis=1)
    rpy = np.stack([c[k] for k in ("roll", "pitch", "yaw")], axis=1)
    for i in range(100):
        if i in bad:
            assert np.isnan(q[i]).all() and np.isnan(rpy[i]).all() and c["invalid"][i] == 1
            assert c["gx"][i] == pytest.approx(0.01 * i)  # the row's other data is kept
        else:
            assert np.isfinite(q[i]).all() and np.isfinite(rpy[i]).all() and c["invalid"][i] == 0
    data = "".join(ln for ln in out.read_text().splitlines(True) if not ln.startswith("#"))
    assert "inf" not in data and "nan" not in data
    # plot and eval read the whole log.
    png = tmp_path / "bad.png"
    assert main(["plot", str(out), "-o", str(png)]) == 0 and png.stat().st_size > 1000
    from orient.evalfiles import read_estimate

    assert np.isfinite(read_estimate(str(out)).q).all(axis=1).sum() == 95
    # listen: empty fields, never angles of an identity it made up.
    cap.write_bytes(_stream(20, bad={3: (0, 0, 0, 0)}))
    assert main(["listen", "-i", str(cap)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[4].split(",")[2:] == [""] * 7


# ---- 5. orient send checks -----------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, what", [
    (["calibration", "acc", "1e38", "0", "0", "1e38", "0", "0", "0", "1e38", "0", "0", "0", "1e38"], "beyond"),
    (["calibration", "acc", "0", "0", "0", "1", "2", "3", "1", "2", "3", "0", "0", "1"], "singular"),
    (["rate", "1e39"], "float32"),
    (["rate", "1e-30"], "lowest output rate"),
    (["rate", "nan"], "positive finite"),
    (["calibrate", "100"], "0.1 .. 60"),
    (["mounting", "1", "1", "0", "0"], "unit quaternion"),
    (["content", "euler,,bias"], "empty item"),
])
def test_send_refuses_bad_values_before_sending(argv, what, capsys):
    assert main(["send", "--port", "loop://", *argv]) == 2
    err = capsys.readouterr().err
    assert what in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_send_matches_the_shared_command_limits():
    """tests/vectors/protocol/command_limits.txt is read by the device's tests too (tests/c/test_command.c)."""
    from orient.send import check_values, content_bits, rate_problem

    if not VECTORS.exists():
        pytest.skip(f"{VECTORS} not there")
    n = 0
    for raw in VECTORS.read_text().splitlines():
        f = raw.split("#")[0].split()
        if not f:
            continue
        n += 1
        if f[0] == "content":
            try:
                got = content_bits(f[1])
            except ValueError:
                got = -1
            assert got == int(f[2]), raw
        elif f[0] == "rate":
            assert (rate_problem(float(f[2]), float(f[3])) is None) == (f[1] == "ok"), raw
        elif f[0] == "calib":
            try:
                check_values("set_calibration", ["mag"] + f[3:])
                ok = True
            except ValueError:
                ok = False
            assert ok == (f[1] == "ok"), raw
    assert n > 40
    # `content all` goes on the wire as all three bits, as orientd --content all.
    vals = check_values("set_content", ["all", "1"])
    assert P.command_args("set_content", vals)[1][0] == 7


def test_send_rate_above_the_sensor_rate_is_refused(tmp_path):
    if not ORIENTD.exists():
        pytest.skip(f"{ORIENTD} not built")
    from orient.trace import Trace, write_trace

    n = 4000
    write_trace(str(tmp_path / "t.csv"), Trace(np.arange(n) / 200.0, np.zeros((n, 3)), np.tile([0, 0, 9.81], (n, 1)),
                                              None, None, None, {"source": "x"}))
    link = tmp_path / "pty"
    d = subprocess.Popen([str(ORIENTD), "--imu", "sim", "--trace", str(tmp_path / "t.csv"), "--realtime", "--port",
                          "pty", "--pty-link", str(link), "--stopped"], stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    try:
        _wait_until(link.is_symlink, "orientd's pty")
        r = _orient("send", "--port", link, "rate", "100000")
        assert r.returncode == 2 and b"above the device's sensor rate 200" in r.stderr, r.stderr
        r = _orient("send", "--port", link, "rate", "50")
        assert r.returncode == 0 and b"hz: 50" in r.stdout, r.stderr
    finally:
        d.terminate()
        d.wait(10)


# ---- 6. files ----------------------------------------------------------------------------------------------

def test_log_output_files_are_safe(tmp_path, capsys):
    cap = tmp_path / "c.bin"
    cap.write_bytes(_stream(50))
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    out = tmp_path / "log.csv"
    os.symlink(victim, str(out) + ".part")  # a planted symlink: never written through
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 1
    assert ".part exists" in capsys.readouterr().err and victim.read_text() == "keep me\n"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q", "--force"]) == 0
    assert victim.read_text() == "keep me\n" and not os.path.lexists(str(out) + ".part")
    assert len(_log_columns(out)["t"]) == 50
    # An existing log is not overwritten without --force, and is with it.
    cap.write_bytes(_stream(30))
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 1
    assert "exists; give --force" in capsys.readouterr().err and len(_log_columns(out)["t"]) == 50
    assert main(["log", "-i", str(cap), "-o", str(out), "-q", "-f"]) == 0
    assert len(_log_columns(out)["t"]) == 30
    # A directory as -o: refused at once, before reading anything.
    pty = _Pty()
    try:
        t0 = time.monotonic()
        assert main(["log", "--port", pty.path, "-o", str(tmp_path), "--duration", "20"]) == 1
        assert time.monotonic() - t0 < 10
        assert "is a directory" in capsys.readouterr().err
    finally:
        pty.close()
    r = _orient("log", "-i", cap, "-o", str(tmp_path) + "/", "-q")
    assert r.returncode == 1 and b"Traceback" not in r.stderr and b"is a directory" in r.stderr


def test_plot_output_checks(tmp_path, capsys):
    cap = tmp_path / "c.bin"
    cap.write_bytes(_stream(50))
    log = tmp_path / "l.csv"
    assert main(["log", "-i", str(cap), "-o", str(log), "-q"]) == 0
    d = tmp_path / "pics"
    d.mkdir()
    for bad, what in ((str(d) + "/", "is a directory"), (str(d), "is a directory"), (str(d / ".png"), "names no file"),
                      (str(d / "x.jpeg"), "must end in"), (str(tmp_path / "nope" / "x.png"), "does not exist")):
        assert main(["plot", str(log), "-o", bad]) == 1, bad
        assert what in capsys.readouterr().err
    assert os.listdir(d) == []
    assert main(["plot", "--port", str(cap), "-o", str(d) + "/"]) == 1
    assert main(["plot", str(log), "-o", str(d / "ok.svg")]) == 0 and (d / "ok.svg").stat().st_size > 1000


def test_plot_without_an_interactive_backend_says_so(tmp_path):
    cap = tmp_path / "c.bin"
    cap.write_bytes(_stream(50))
    log = tmp_path / "l.csv"
    assert main(["log", "-i", str(cap), "-o", str(log), "-q"]) == 0
    env = dict(os.environ, DISPLAY=":99", MPLBACKEND="agg")  # a display, but only a non-interactive backend
    r = _orient("plot", log, env=env)
    assert r.returncode == 2 and b"no interactive backend" in r.stderr, r.stderr
    env.pop("DISPLAY")
    env.pop("WAYLAND_DISPLAY", None)
    r = _orient("plot", log, env=env)
    assert r.returncode == 2 and b"no display" in r.stderr


# ---- 7. nothing lost at start ------------------------------------------------------------------------------

def test_frames_waiting_in_the_port_at_open_are_logged(tmp_path):
    """Frames the device sent just before the logger opened the port are the log's too (pyserial's flush at open
    is not done)."""
    pty = _Pty()
    os.write(pty.master, _stream(40))  # waiting in the pty before anyone opened it
    out = tmp_path / "s.csv"
    res = {}
    th = threading.Thread(target=lambda: res.setdefault("rc", main(["log", "--port", pty.path, "-o", str(out),
                                                                    "-q", "--count", "40"])), daemon=True)
    th.start()
    th.join(20)
    pty.close()
    assert res.get("rc") == 0
    assert len(_log_columns(out)["t"]) == 40


def test_orientd_1khz_full_frames_nothing_lost_from_the_start(tmp_path):
    """orientd streams 1 kHz full frames (126 B per sample) over a pty from the moment it gets START, sent once the
    logger holds the port: the log has every sample from the first one after START to the trace's end, no hole, no
    sequence gap, and exits 0 (orientd announces the end of its trace)."""
    if not ORIENTD.exists():
        pytest.skip(f"{ORIENTD} not built")
    from orient.trace import Trace, write_trace

    n = 3000
    write_trace(str(tmp_path / "t.csv"), Trace(np.arange(n) / 1000.0, np.zeros((n, 3)) + [0.01, 0, 0],
                                              np.tile([0, 0, 9.81], (n, 1)), np.tile([20.0, 0, -40], (n, 1)), None,
                                              None, {"source": "x"}))
    link = tmp_path / "pty"
    d = subprocess.Popen([str(ORIENTD), "--imu", "sim", "--trace", str(tmp_path / "t.csv"), "--realtime", "--port",
                          "pty", "--pty-link", str(link), "--content", "all", "--samples", "--stopped"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = tmp_path / "k.csv"
    lg = None
    try:
        _wait_until(link.is_symlink, "orientd's pty")
        lg = subprocess.Popen([PY, "-m", "orient.cli", "log", "--port", link, "-o", str(out), "-q"],
                              stderr=subprocess.PIPE)
        _wait_until(lambda: Path(str(out) + ".part").exists(), "orient log to open the port")
        fd = os.open(os.path.realpath(link), os.O_WRONLY | os.O_NOCTTY)
        os.write(fd, b"\0" + P.Encoder(seq=1).command(P.CMD_START))  # a write takes none of the logger's bytes
        os.close(fd)
        _, err = lg.communicate(timeout=60)
    finally:
        for p in (d, lg):
            if p is not None and p.poll() is None:
                p.kill()
    err = err.decode()
    assert lg.returncode == 0 and "dropped 0," in err, err
    c = _log_columns(out)
    steps = np.rint(np.diff(c["t"]) * 1000).astype(int)
    assert len(c["t"]) > 500 and np.all(steps == 1), "a hole in the log"
    assert c["t"][-1] == pytest.approx((n - 1) / 1000.0)
    assert np.isfinite(c["gx"]).all() and np.isfinite(c["qw"]).all() and np.isfinite(c["mx"]).any()


# ---- 8. diagnoses ------------------------------------------------------------------------------------------

def test_text_mode_or_wrong_baud_is_diagnosed(tmp_path, capsys):
    cap = tmp_path / "text.bin"
    cap.write_bytes(b"".join(b"t=%.3f q=1.0000 0.0000 0.0000 0.0000\n" % (i / 100) for i in range(300)))
    out = tmp_path / "x.csv"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 8
    err = capsys.readouterr().err
    assert "no valid Orient frame" in err and "--format text" in err and "garbage 0 B" in err
    rng = np.random.default_rng(1)
    cap.write_bytes(rng.integers(0, 256, 20000, dtype=np.uint8).tobytes())
    assert main(["log", "-i", str(cap), "-o", str(tmp_path / "y.csv"), "-q"]) == 8
    assert "baud" in capsys.readouterr().err
    assert main(["listen", "-i", str(cap)]) == 8
    if ORIENTD.exists():
        from orient.trace import Trace, write_trace

        n = 400
        write_trace(str(tmp_path / "t.csv"), Trace(np.arange(n) / 200.0, np.zeros((n, 3)),
                                                  np.tile([0, 0, 9.81], (n, 1)), None, None, None, {"source": "x"}))
        r = subprocess.run(f"{ORIENTD} --imu sim --trace {tmp_path / 't.csv'} --fast --port - --format text | "
                           f"{PY} -m orient.cli log --input - -o {tmp_path / 'z.csv'} -q", shell=True,
                           capture_output=True, timeout=60)
        assert r.returncode == 8 and b"--format text" in r.stderr, r.stderr


def test_eval_no_overlap_and_log_as_truth(tmp_path, capsys):
    from orient.trace import Trace, write_trace

    n = 200
    t = np.arange(n) / 100.0
    q = quat_from_rpy(np.stack([np.zeros(n), np.zeros(n), 0.01 * np.arange(n)], axis=1))
    write_trace(str(tmp_path / "truth.csv"), Trace(t + 100.0, np.zeros((n, 3)), np.tile([0, 0, 9.81], (n, 1)), None,
                                                   q, None, {"source": "x"}))
    est = tmp_path / "est.csv"
    est.write_text("t,qw,qx,qy,qz\n" + "".join(f"{ti:.6f},1,0,0,0\n" for ti in t[:50] + 10.0))
    assert main(["eval", str(est), str(tmp_path / "truth.csv"), "--align", "none"]) == 1
    err = capsys.readouterr().err
    assert "do not overlap in time" in err and "--align start" in err and "truth is missing" not in err
    # A log's quaternions are the device's own estimate: refused as truth.
    cap = tmp_path / "c.bin"
    cap.write_bytes(_stream(50))
    log = tmp_path / "l.csv"
    assert main(["log", "-i", str(cap), "-o", str(log), "-q"]) == 0
    assert main(["eval", str(log), str(log)]) == 1
    assert "device's own estimate" in capsys.readouterr().err


def test_permission_errors_say_what_to_do(monkeypatch, capsys):
    from orient import link as L

    e = OSError(errno.EACCES, "Permission denied")
    assert "dialout" in L.os_error_text("/dev/ttyUSB0", e)
    assert "i2c group" in L.os_error_text("/dev/i2c-1", e)
    assert "gpio group" in L.os_error_text("/dev/gpiochip0", e)
    assert "modprobe i2c-dev" in L.os_error_text("/dev/i2c-7", OSError(errno.ENOENT, "No such file or directory"))
    # Through the commands: a port and an I2C bus that refuse us.
    import serial

    def refuse(*a, **k):
        raise serial.SerialException(errno.EACCES, "could not open port /dev/ttyUSB9: [Errno 13] Permission denied")

    monkeypatch.setattr(os, "stat", lambda p, _s=os.stat, **k: _s("/dev/null") if p == "/dev/ttyUSB9" else _s(p, **k))
    monkeypatch.setattr(serial, "serial_for_url", refuse)
    assert main(["listen", "--port", "/dev/ttyUSB9"]) == 1
    assert "usermod -aG dialout" in capsys.readouterr().err
    monkeypatch.undo()
    import smbus2

    def no_bus(*a, **k):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(smbus2, "SMBus", no_bus)
    assert main(["probe", "--bus", "1"]) == 1
    err = capsys.readouterr().err
    assert "/dev/i2c-1" in err and "i2c group" in err
