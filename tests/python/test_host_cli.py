# SPDX-License-Identifier: MIT
"""The ``orient`` command line: every command through ``main(argv)``, against captured streams, a pseudo-terminal
fed by an encoder (with a simulated device answering commands), pyserial's loop://, and the simulated I2C bus."""
from __future__ import annotations

import errno
import os
import threading
import time
import tty

import numpy as np
import pytest

from orient import protocol as P
from orient.cli import main
from orient.rotation import quat_from_axis_angle, quat_from_rpy, quat_mul

COMMANDS = ("ports", "listen", "log", "plot", "eval", "send", "probe", "record")


def _stream(n=400, dt_us=5000, t0_us=1_000_000, samples=True, seq=0):
    """Frames as orientd sends them: SAMPLE then ORIENTATION of the same instant, a STATUS now and then."""
    enc = P.Encoder(seq)
    out = bytearray()
    qs = []
    for i in range(n):
        t = t0_us + i * dt_us
        q = quat_from_rpy(np.array([0.3 * np.sin(i / 40), 0.2, 0.01 * i]))
        qs.append(q)
        if samples:
            out += enc.sample(t, (0.01 * i, 0.02, -0.03), (0.1, 0.2, 9.81), (20.0, 1.0, -40.0) if i % 3 == 0 else None)
        out += enc.orientation(t, q, bias=(1e-3, 0, 0), std=(0.01, 0.1), flags=0x11)
        if i % 100 == 0:
            out += enc.status(t, uptime_ms=t // 1000)
    return bytes(out), np.array(qs, dtype=np.float32).astype(float)


@pytest.mark.parametrize("cmd", COMMANDS)
def test_help_on_each_command(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert f"orient {cmd}" in out and len(out) > 100


def test_ports_lists_without_error(capsys):
    assert main(["ports"]) == 0


def test_listen_from_capture_prints_csv(tmp_path, capsys):
    data, qs = _stream(50)
    cap = tmp_path / "cap.bin"
    cap.write_bytes(data)
    assert main(["listen", "-i", str(cap), "--count", "10"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "t,seq,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg" and len(lines) == 11
    f = [float(v) for v in lines[3].split(",")]
    assert f[0] == pytest.approx(1.010) and np.allclose(f[2:6], qs[2], atol=1e-6)
    assert f[8] == pytest.approx(np.degrees(0.02), abs=1e-3)


def test_bad_port_is_a_clear_error(tmp_path, capsys):
    assert main(["listen", "--port", str(tmp_path / "nope")]) == 1
    assert "cannot open" in capsys.readouterr().err


def _read_log(path):
    from orient.evalfiles import read_estimate
    from orient.trace import read_trace

    return read_estimate(path), read_trace(path)


def test_log_from_capture_is_a_valid_trace(tmp_path):
    data, qs = _stream(300)
    cap = tmp_path / "cap.bin"
    cap.write_bytes(data)
    out = tmp_path / "log.csv"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 0
    assert out.exists() and not (tmp_path / "log.csv.part").exists()
    est, tr = _read_log(out)
    assert len(tr) == 300
    assert np.allclose(tr.t, 1.0 + 0.005 * np.arange(300))
    assert np.allclose(est.q, qs, atol=1e-7)
    assert np.allclose(tr.gyr[:, 0], 0.01 * np.arange(300), atol=1e-6)
    assert np.isnan(tr.mag[1]).all() and np.allclose(tr.mag[3], (20, 1, -40))
    assert np.allclose(est.columns["roll"], np.float32(0.3 * np.sin(np.arange(300) / 40)), atol=1e-6)
    assert np.allclose(est.columns["bias_gx"], 1e-3) and np.allclose(est.columns["flags"], 0x11)


def test_log_survives_garbage_and_counts_it(tmp_path, capsys):
    data, _ = _stream(100, samples=False)
    rng = np.random.default_rng(0)
    garbage = rng.integers(1, 256, 57, dtype=np.uint8).tobytes()
    cap = tmp_path / "cap.bin"
    cap.write_bytes(data[:500] + garbage + b"\0" + data[500:])
    out = tmp_path / "log.csv"
    # The garbage broke a frame: one is missing by sequence number, so the log is complete but lost data (5).
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 5
    err = capsys.readouterr().err
    est, _ = _read_log(out)
    assert 98 <= len(est.t) <= 100 and "garbage" in err
    assert np.isfinite(est.q).all() and np.allclose(np.linalg.norm(est.q, axis=1), 1, atol=1e-6)


class _Pty:
    """A pseudo-terminal: the test writes to the master, orient opens the slave path through pyserial."""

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


def _rows_on_disk(path) -> int:
    """Complete data rows `orient log` has written to path so far (whole lines; '#' lines and the header aside)."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        return 0
    return max(0, sum(1 for ln in text.split("\n")[:-1] if ln and not ln.startswith("#")) - 1)


def _wait_until(cond, what, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not cond():
        assert time.monotonic() < deadline, f"not within {timeout:g} s: {what}"
        time.sleep(0.01)


def _run_in_thread(argv):
    result = {}

    def target():
        result["rc"] = main(argv)

    th = threading.Thread(target=target, daemon=True)
    th.start()
    return th, result


def test_log_over_pty_ends_cleanly_when_pty_closes(tmp_path):
    data, qs = _stream(400)
    pty = _Pty()
    out = tmp_path / "pty.csv"
    th, res = _run_in_thread(["log", "--port", pty.path, "-o", str(out), "-q", "--duration", "30"])
    part = tmp_path / "pty.csv.part"
    _wait_until(part.exists, "orient log to open the pty")  # the .part file appears once the port is open
    os.close(pty.slave)  # only orient holds the slave now
    # Write in pieces that split frames, like a UART would.
    for i in range(0, len(data), 777):
        os.write(pty.master, data[i:i + 777])
        time.sleep(0.005)
    # Pull the cable only once orient has read everything: all rows but the last on disk (that one is written when
    # the next instant's frames arrive, or at the end).
    _wait_until(lambda: _rows_on_disk(part) >= 399 or not th.is_alive(), "orient log to read what was written")
    assert (tmp_path / "pty.csv.part").exists() and not out.exists()
    os.close(pty.master)  # the "pulled cable"
    th.join(10)
    # Cut short before the requested 30 s: exit 4, and every row received is in the complete, renamed file.
    assert not th.is_alive() and res["rc"] == 4
    assert out.exists() and not (tmp_path / "pty.csv.part").exists()
    text = out.read_text()
    assert text.endswith("\n")
    est, tr = _read_log(out)
    assert len(tr) == 400 and np.allclose(est.q, qs, atol=1e-7)


def test_log_ctrl_c_and_disk_full_keep_complete_file(tmp_path, monkeypatch, capsys):
    from orient import log as L
    from orient.link import Link

    data, _ = _stream(200, samples=False)

    class Chunks(Link):
        name = "chunks"

        def __init__(self, chunks, then):
            self.chunks = list(chunks)
            self.then = then

        def read(self):
            if self.chunks:
                return self.chunks.pop(0)
            raise self.then

    chunks = [data[i:i + 1000] for i in range(0, len(data), 1000)]
    out = tmp_path / "int.csv"
    assert L.run_log(Chunks(chunks, KeyboardInterrupt()), str(out), quiet=True) == 0
    assert "interrupted" in capsys.readouterr().err
    est, _ = _read_log(out)
    assert len(est.t) == 200

    # Disk full after ~3000 bytes: a clear message, complete rows kept, still renamed.
    real_write = os.write
    budget = {"left": 3000}

    def full_write(fd, b):
        if fd <= 2:
            return real_write(fd, b)
        if budget["left"] <= 0:
            raise OSError(errno.ENOSPC, "No space left on device")
        n = min(len(b), budget["left"])
        budget["left"] -= n
        return real_write(fd, b[:n])

    monkeypatch.setattr(L.os, "write", full_write)
    monkeypatch.setattr(L, "FLUSH_PERIOD_S", 0.0)  # flush every row so the disk fills mid-log
    out2 = tmp_path / "full.csv"
    assert L.run_log(Chunks(chunks, KeyboardInterrupt()), str(out2), quiet=True) == 1
    err = capsys.readouterr().err
    assert "disk is full" in err and "kept" in err
    monkeypatch.undo()
    text = out2.read_text()
    assert text.endswith("\n") and len(text) <= 3000
    est2, _ = _read_log(out2)
    assert 5 < len(est2.t) < 200
    assert f"; {len(est2.t)} rows in" in err
    assert np.allclose(est2.q, est.q[:len(est2.t)])


def test_listen_over_pyserial_loop_url():
    import serial

    from orient.link import wrap_port
    from orient.listen import run_listen

    port = serial.serial_for_url("loop://", timeout=0.05)
    data, qs = _stream(20, samples=False)
    port.write(data)

    class Out:
        def __init__(self):
            self.lines = []

        def write(self, s):
            self.lines.append(s)

        def flush(self):
            pass

        def isatty(self):
            return False

    out = Out()
    assert run_listen(wrap_port(port, "loop://"), count=20, out=out, err=Out()) == 0
    rows = "".join(out.lines).splitlines()[1:]
    assert len(rows) == 20
    assert np.allclose([float(v) for v in rows[-1].split(",")[2:6]], qs[-1], atol=1e-6)


class _FakeDevice(threading.Thread):
    """Answers COMMAND frames on a pty master like orientd would (a few commands), streaming orientation."""

    def __init__(self, master):
        super().__init__(daemon=True)
        self.master = master
        self.enc = P.Encoder(1000)
        self.dec = P.Decoder()
        self.stop = threading.Event()
        self.seen = []

    def _send(self, frame):
        try:
            os.write(self.master, frame)
        except BlockingIOError:
            pass  # nobody reading and the pty buffer full: drop the frame, as orientd does

    def run(self):
        import select

        os.set_blocking(self.master, False)
        t = 0
        while not self.stop.is_set():
            r, _, _ = select.select([self.master], [], [], 0.01)
            t += 10_000
            try:
                self._send(self.enc.orientation(t, (1, 0, 0, 0)))
                if not r:
                    continue
                data = os.read(self.master, 4096)
            except BlockingIOError:
                continue
            except OSError:
                return
            for m in self.dec.feed(data):
                if not isinstance(m, P.Command):
                    continue
                self.seen.append(m)
                if m.cmd == P.CMD_GET_VERSION:
                    res = bytes([1, 0, 1, 0]) + b"mpu9250".ljust(16, b"\0")
                    self._send(self.enc.reply(t, m.cmd, 0, m.seq, res))
                elif m.cmd == P.CMD_SET_RATE:
                    hz = np.frombuffer(m.args, "<f4")[0]
                    st = 0 if 0 < hz <= 1000 else 2
                    self._send(self.enc.reply(t, m.cmd, st, m.seq, m.args if st == 0 else b""))
                elif m.cmd == P.CMD_ZERO_HEADING:
                    pass  # this fake never answers ZERO_HEADING: the host must time out cleanly
                else:
                    self._send(self.enc.reply(t, m.cmd, 1, m.seq))


def test_send_commands_replies_and_timeout(capsys):
    pty = _Pty()
    dev = _FakeDevice(pty.master)
    dev.start()
    try:
        assert main(["send", "--port", pty.path, "version"]) == 0
        out = capsys.readouterr().out
        assert "GET_VERSION: OK" in out and "part: mpu9250" in out and "fw: 0 1 0" in out
        assert main(["send", "--port", pty.path, "rate", "250"]) == 0
        assert "hz: 250" in capsys.readouterr().out
        assert main(["send", "--port", pty.path, "rate", "5000"]) == 1
        assert "BAD_ARGUMENT" in capsys.readouterr().out
        t0 = time.monotonic()
        assert main(["send", "--port", pty.path, "--timeout", "0.5", "zero-heading"]) == 3
        # It waited the timeout given, and then gave up (the upper bound only tells that from a hang: how long a
        # loaded machine takes beyond the timeout is not checked).
        waited = time.monotonic() - t0
        assert 0.5 <= waited < 30, waited
        err = capsys.readouterr().err
        assert "no reply to ZERO_HEADING" in err and "within 0.5 s" in err
        assert main(["send", "--port", pty.path, "rate"]) == 2
        assert "takes 1 number" in capsys.readouterr().err
        assert main(["send", "--port", pty.path, "frobnicate"]) == 2
        # The device thread reads on its own schedule: the unanswered ZERO_HEADING may still be on its way to it.
        # (`rate` asks GET_CONFIG for the sensor rate first; this fake does not know it and answers UNKNOWN_COMMAND.)
        _wait_until(lambda: len(dev.seen) >= 6, "the fake device to read the commands", timeout=10)
        assert [m.cmd for m in dev.seen] == [P.CMD_GET_VERSION, P.CMD_GET_CONFIG, P.CMD_SET_RATE, P.CMD_GET_CONFIG,
                                             P.CMD_SET_RATE, P.CMD_ZERO_HEADING]
        assert dev.dec.counters.rejected == 0
    finally:
        dev.stop.set()
        dev.join(2)
        pty.close()


def test_send_on_a_capture_file_is_refused(tmp_path, capsys):
    cap = tmp_path / "cap.bin"
    cap.write_bytes(_stream(3)[0])
    assert main(["send", "-i", str(cap), "version"]) == 2
    assert "cannot send" in capsys.readouterr().err


def test_send_to_silent_port_says_so(capsys):
    pty = _Pty()
    try:
        assert main(["send", "--port", pty.path, "--timeout", "0.3", "status"]) == 3
        assert "heard no valid frame" in capsys.readouterr().err
    finally:
        pty.close()


def test_command_encoding_matches_protocol():
    cmd, args = P.command_args("set_content", ["euler,std", "1", "500"])
    assert cmd == P.CMD_SET_CONTENT and args == bytes([5, 1]) + (500).to_bytes(2, "little")
    assert P.command_args("set_mounting", ["1", "0", "0", "0"])[1] == np.array([1, 0, 0, 0], "<f4").tobytes()
    assert P.command_args("set_mode", ["6d"]) == (P.CMD_SET_MODE, b"\x01")
    with pytest.raises(ValueError, match="unknown mode"):
        P.command_args("set_mode", ["7d"])
    cmd, args = P.command_args("set_calibration", ["acc"] + ["0"] * 3 + ["1", "0", "0", "0", "1", "0", "0", "0", "1"])
    assert args[0] == 1 and len(args) == 49


def _png_ok(path, w, h):
    import matplotlib.image as mpimg

    img = mpimg.imread(str(path))
    assert img.shape[:2] == (h, w)
    assert float(img[..., :3].std()) > 0.05  # not blank


def test_plot_offline_png_svg_and_live_headless(tmp_path):
    data, _ = _stream(300)
    cap = tmp_path / "cap.bin"
    cap.write_bytes(data)
    log = tmp_path / "log.csv"
    assert main(["log", "-i", str(cap), "-o", str(log), "-q"]) == 0
    png = tmp_path / "p.png"
    assert main(["plot", str(log), "-o", str(png), "--size", "900x600"]) == 0
    _png_ok(png, 900, 600)
    svg = tmp_path / "p.svg"
    assert main(["plot", str(log), "-o", str(svg)]) == 0
    assert svg.read_text().lstrip().startswith("<?xml") and "<svg" in svg.read_text()[:2000]
    live = tmp_path / "live.png"
    assert main(["plot", "-i", str(cap), "-o", str(live), "--duration", "5"]) == 0
    _png_ok(live, 1200, 800)
    bad = tmp_path / "bad.csv"
    bad.write_text("t,qw,qx,qy,qz\n0,1,0,0,0\n1,abc,0,0,0\n")
    assert main(["plot", str(bad), "-o", str(tmp_path / "x.png")]) == 1


def test_euler_lines_break_at_the_wrap():
    """A roll passing +-180 deg is drawn as two line pieces, not a vertical stroke across the plot."""
    from orient.plot import _break_wraps

    t = np.arange(5.0)
    deg = np.array([170.0, 178.0, -179.0, -170.0, -160.0])
    tt, dd = _break_wraps(t, deg)
    assert len(tt) == len(dd) == 6
    assert np.isnan(dd[2]) and np.isnan(tt[2])
    assert np.array_equal(dd[[0, 1, 3, 4, 5]], deg) and np.array_equal(tt[[0, 1, 3, 4, 5]], t)
    same_t, same_d = _break_wraps(t, np.array([0.0, 90.0, 179.0, 0.0, -179.0]))  # 179 -> 0 -> -179: no wrap
    assert not np.isnan(same_d).any() and len(same_t) == 5


def test_live_plot_blit_update(tmp_path):
    from orient.link import Link
    from orient.plot import LivePlot

    class Nothing(Link):
        name = "none"

        def read(self):
            return b""

    lp = LivePlot(Nothing(), window=2.0, max_rate=100)
    fig = lp.build()
    for i in range(150):
        lp.buf.add(i * 0.01, quat_from_rpy(np.array([0, 0, i * 0.01])), (0, 0, i * 0.01))
    artists = lp.update()
    assert len(artists) == 10 and "frames/s" in lp.status
    x, y = lp.q_lines[0].get_data()
    assert len(x) == 150 and x[-1] == 0 and x[0] == pytest.approx(-1.49)
    fig.canvas.draw()


def _truth_trace(tmp_path, n=600, rate=100.0):
    from orient.trace import Trace, write_trace

    t = np.arange(n) / rate
    axis = np.array([0.3, -0.5, 0.8])
    q = quat_from_axis_angle(axis / np.linalg.norm(axis), 0.8 * np.sin(t))
    moving = np.ones(n, bool)
    moving[:50] = False
    tr = Trace(t, np.zeros((n, 3)), np.tile([0, 0, 9.81], (n, 1)), None, q, moving, {"source": "test"})
    path = tmp_path / "truth.csv"
    write_trace(str(path), tr)
    return path, t, q


def test_eval_replay_output_and_device_log(tmp_path, capsys):
    path, t, q = _truth_trace(tmp_path)
    # Replay-style estimate: same t, a constant 2 deg heading error (rotation about world z).
    err = quat_from_axis_angle(np.array([0, 0, 1.0]), np.radians(2.0))
    est = quat_mul(err, q)
    rep = tmp_path / "replay.csv"
    rep.write_text("t,qw,qx,qy,qz,extra\n" + "".join(f"{float(ti)!r},{a},{b},{c},{d},7\n" for ti, (a, b, c, d)
                                                      in zip(t, est)))
    png = tmp_path / "report.png"
    assert main(["eval", str(rep), str(path), "-o", str(png)]) == 0
    out = capsys.readouterr().out
    assert "matched 600 of 600" in out and "scored 550 samples" in out
    vals = {line.split()[0]: float(line.split()[2]) for line in out.splitlines() if "RMSE" in line}
    assert vals["total"] == pytest.approx(2.0, abs=1e-3) and vals["heading"] == pytest.approx(2.0, abs=1e-3)
    assert vals["inclination"] == pytest.approx(0.0, abs=1e-3)
    _png_ok(png, 1200, 600)
    # Device log: its own clock (starts at 100 s), half the rate; an inclination error of 3 deg about east.
    err2 = quat_from_axis_angle(np.array([1.0, 0, 0]), np.radians(3.0))
    est2 = quat_mul(err2, q)[::2]
    enc = P.Encoder()
    data = b"".join(enc.orientation(int(round((100 + ti) * 1e6)), qq) for ti, qq in zip(t[::2], est2))
    cap = tmp_path / "cap.bin"
    cap.write_bytes(data)
    log = tmp_path / "log.csv"
    assert main(["log", "-i", str(cap), "-o", str(log), "-q"]) == 0
    capsys.readouterr()
    assert main(["eval", str(log), str(path)]) == 0
    out = capsys.readouterr().out
    assert "matched 300 of 600" in out and "shifted by -100.000000 s" in out
    vals = {line.split()[0]: float(line.split()[2]) for line in out.splitlines() if "RMSE" in line}
    assert vals["inclination"] == pytest.approx(3.0, abs=1e-3) and vals["heading"] < 0.01
    # Bad input: clear errors, not tracebacks.
    bad = tmp_path / "bad.csv"
    bad.write_text("t,qw,qx,qy\n0,1,0,0\n")
    assert main(["eval", str(bad), str(path)]) == 1
    assert "lacks column(s) qz" in capsys.readouterr().err
    assert main(["eval", str(rep), str(tmp_path / "missing.csv")]) == 1
    assert "cannot read" in capsys.readouterr().err


def test_eval_and_plot_need_neither_pyserial_nor_smbus2(tmp_path):
    import subprocess
    import sys

    path, t, q = _truth_trace(tmp_path, n=120)
    code = (
        "import sys\n"
        "class Block:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        "        if name.split('.')[0] in ('serial', 'smbus2'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "from orient.cli import main\n"
        f"rc = main(['eval', {str(path)!r}, {str(path)!r}])\n"
        f"rc |= main(['plot', {str(path)!r}, '-o', {str(tmp_path / 'p.png')!r}])\n"
        "assert 'serial' not in sys.modules and 'smbus2' not in sys.modules\n"
        "sys.exit(rc)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "total RMSE" in r.stdout


def test_listen_terminal_display():
    from orient.link import Link
    from orient.listen import run_listen

    data, _ = _stream(30, samples=False)

    class Once(Link):
        name = "once"

        def __init__(self):
            self.sent = False

        def read(self):
            from orient.link import EndOfStream

            if self.sent:
                time.sleep(0.12)
                raise EndOfStream("once: end")
            self.sent = True
            return data

    class Out:
        def __init__(self):
            self.text = ""

        def write(self, s):
            self.text += s

        def flush(self):
            pass

    out, err = Out(), Out()
    assert run_listen(Once(), out=out, err=err, tty=True) == 0
    assert "roll" in out.text and "frames/s" in out.text and "\x1b[K" in out.text
    assert "once: end" in err.text


def test_eval_on_a_broad_trial(tmp_path, capsys):
    from pathlib import Path

    shared = Path(__file__).resolve().parents[2].parent / "shared" / "datasets" / "broad"
    trial = shared / "02_undisturbed_slow_rotation_B.hdf5"
    if not trial.exists():
        pytest.skip(f"BROAD data not found at {trial} (../shared is absent)")
    pytest.importorskip("h5py")
    from imusim.importers import import_broad
    from orient.trace import write_trace

    tr = import_broad(trial)
    tpath = tmp_path / "broad.csv"
    write_trace(str(tpath), tr)
    # The truth turned 1 deg about world z, written as orientd --replay would (NaN rows where truth is lost).
    est = quat_mul(quat_from_axis_angle(np.array([0, 0, 1.0]), np.radians(1.0)), tr.quat)
    rows = [f"{float(t)!r}," + ",".join("" if not np.isfinite(v) else repr(float(v)) for v in q)
            for t, q in zip(tr.t, est)]
    epath = tmp_path / "est.csv"
    epath.write_text("t,qw,qx,qy,qz\n" + "\n".join(rows) + "\n")
    assert main(["eval", str(epath), str(tpath)]) == 0
    out = capsys.readouterr().out
    scored = int((tr.moving & np.isfinite(tr.quat).all(axis=1)).sum())
    assert f"scored {scored} samples" in out
    vals = {line.split()[0]: float(line.split()[2]) for line in out.splitlines() if "RMSE" in line}
    assert vals["heading"] == pytest.approx(1.0, abs=1e-3) and vals["inclination"] < 1e-3
