# SPDX-License-Identifier: MIT
"""orientd streaming end to end: `orientd --imu sim --trace T` (trace rows -> simulated IMU registers -> the real
driver -> calibration/mounting -> estimator -> frames) read back through a pseudo-terminal, a tty and a pipe.

Checks sequence continuity, timestamps, that the orientation matches the trace's truth, commands on the same port,
whole-frame dropping when the reader is too slow, config files, bad input, and clean shutdown on SIGINT/SIGTERM
(exit 0, tty settings restored, pty link removed, no partial frame). Frames are decoded with the host's
orient.protocol. The binary is $ORIENT_BUILD_DIR/orientd (default <repo>/build/orientd).
"""
import os
import select
import signal
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import numpy as np
import pytest

from orient import protocol as P
from orient import rotation as R
from orient.trace import read_trace

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ORIENT_BUILD_DIR", ROOT / "build"))
ORIENTD = BUILD / "orientd"


def _has_streaming() -> bool:
    if not ORIENTD.exists():
        return False
    r = subprocess.run([str(ORIENTD), "--help"], capture_output=True, text=True, timeout=10)
    return r.returncode == 0 and "--imu" in r.stdout and "--trace" in r.stdout


pytestmark = pytest.mark.skipif(not _has_streaming(),
                                reason=f"{ORIENTD} missing or without --imu sim streaming (build the firmware first)")


# ------------------------------------------------------------------------------------------------ traces
def _write_exact_trace(path: Path, rate: float, duration: float) -> None:
    """A constant body rate from a tilted start, with exact truth (used when imusim is not importable)."""
    n = int(round(rate * duration))
    t = np.arange(n) / rate
    w = np.array([0.3, -0.2, 0.5])  # rad/s, body frame
    q0 = R.quat_from_rpy(np.array([0.2, -0.1, 0.4]))
    q = R.quat_mul(q0, R.quat_exp(w[None, :] * t[:, None]))
    g_world = np.array([0.0, 0.0, 9.80665])
    b_world = np.array([0.0, 20.0, -45.0])
    acc = R.quat_rotate(R.quat_conj(q), g_world)
    mag = R.quat_rotate(R.quat_conj(q), b_world)
    with open(path, "w") as fh:
        fh.write("# source: test_orientd_stream constant rate\n# rate_hz: %g\n# frame: ENU\n" % rate)
        fh.write("t,gx,gy,gz,ax,ay,az,mx,my,mz,qw,qx,qy,qz\n")
        for i in range(n):
            fh.write(",".join("%.9g" % v for v in (t[i], *w, *acc[i], *mag[i], *q[i])) + "\n")


def make_trace(tmp: Path, name: str, rate: float, duration: float, scenario: str = "random") -> Path:
    path = tmp / name
    try:
        from imusim.cli import main as imusim_main
    except ImportError:
        _write_exact_trace(path, rate, duration)
        return path
    rc = imusim_main(["generate", scenario, "--preset", "noise_free", "--rate", str(rate), "--duration",
                      str(duration), "--seed", "3", "-o", str(path)])
    assert rc in (0, None) and path.exists()
    return path


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("orientd")


@pytest.fixture(scope="module")
def trace3(tmp):
    return make_trace(tmp, "random200.csv", 200, 3.0)


@pytest.fixture(scope="module")
def trace_long(tmp):
    return make_trace(tmp, "random1000.csv", 1000, 10.0)


# ------------------------------------------------------------------------------------------------ helpers
def start(args, **kw):
    return subprocess.Popen([str(ORIENTD), *map(str, args)], stdout=kw.pop("stdout", subprocess.PIPE),
                            stderr=subprocess.PIPE, **kw)


def wait_for(path: Path, proc, timeout=10.0):
    end = time.monotonic() + timeout
    while not os.path.lexists(path):
        if proc.poll() is not None:
            raise AssertionError("orientd exited early: %s" % proc.stderr.read().decode())
        if time.monotonic() > end:
            raise AssertionError("no %s after %.0f s" % (path, timeout))
        time.sleep(0.01)


def read_fd(fd, proc, until=None, seconds=None, on_chunk=None):
    """Read fd until proc exits (and the fd is drained), `seconds` pass, or until(data) is true."""
    buf = bytearray()
    end = time.monotonic() + (seconds if seconds is not None else 60.0)
    while time.monotonic() < end:
        r, _, _ = select.select([fd], [], [], 0.05)
        if r:
            try:
                chunk = os.read(fd, 65536)
            except (BlockingIOError, InterruptedError):
                continue
            except OSError:  # EIO: the pty's last writer closed
                break
            if not chunk:
                break
            buf += chunk
            if on_chunk:
                on_chunk(bytes(chunk))
            if until and until(buf):
                break
        elif proc.poll() is not None:
            break
    return bytes(buf)


def open_pty_reader(link: Path):
    fd = os.open(os.path.realpath(link), os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    return fd


def decode(data: bytes):
    dec = P.Decoder()
    msgs = dec.feed(data)
    return dec, msgs


def by_type(msgs, cls):
    return [m for m in msgs if isinstance(m, cls)]


def truth_at(trace, t):
    """The truth of the row at or before t (the simulated sensor holds each row until the next)."""
    i = np.searchsorted(trace.t, np.asarray(t) + 1e-9) - 1
    return trace.quat[np.clip(i, 0, len(trace.t) - 1)]


def inclination_err_deg(q, qt):
    up = np.array([0.0, 0.0, 1.0])
    a = R.quat_rotate(R.quat_conj(q), up)
    b = R.quat_rotate(R.quat_conj(qt), up)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def check_stream(dec, msgs, rate):
    """Valid frames only, consecutive seq, evenly spaced increasing timestamps."""
    c = dec.counters
    assert c.rejected == 0 and c.garbage_bytes == 0, c.as_dict()
    assert c.dropped_frames == 0 and c.duplicates == 0 and c.reordered == 0 and c.seq_resets == 0, c.as_dict()
    seqs = np.array([m.seq for m in msgs])
    assert seqs[0] == 0 and np.all(np.diff(seqs) % 65536 == 1)
    ori = by_type(msgs, P.Orientation)
    t_us = np.array([o.t_us for o in ori], dtype=np.int64)
    dt = np.diff(t_us)
    assert np.all(dt > 0)
    assert np.all(np.abs(dt - 1e6 / rate) <= 1), np.unique(dt)
    return ori


# ------------------------------------------------------------------------------------------------ tests
def test_pty_stream_matches_truth(tmp, trace3):
    """Real-time streaming to a pty it creates: every frame arrives, in order, and the orientation is right."""
    link = tmp / "pty_a"
    t0 = time.monotonic()  # before the start: the trace's pacing begins after it, whenever the reader gets going
    p = start(["--imu", "sim", "--trace", trace3, "--port", "pty", "--pty-link", link, "--realtime",
               "--mode", "6d", "--content", "all"])
    try:
        wait_for(link, p)
        fd = open_pty_reader(link)
        data = read_fd(fd, p, seconds=20)
        wall = time.monotonic() - t0
        os.close(fd)
        assert p.wait(10) == 0
    finally:
        if p.poll() is None:
            p.kill()
    err = p.stderr.read().decode()
    assert "pty /dev/" in err
    assert not os.path.lexists(link), "the pty link must be removed at exit"
    dec, msgs = decode(data)
    assert dec.pending == 0, "the stream ended inside a frame"
    ori = check_stream(dec, msgs, 200)
    trace = read_trace(trace3)
    # Real time: 3 s of trace take at least about 3 s (the part's simulated start-up aside). Not slower than real
    # time is test_realtime_timestamps_map_to_monotonic's (on the frames' lateness: a wall-clock bound here would
    # measure how fast a loaded machine starts a process).
    assert wall > 2.5, wall
    status = by_type(msgs, P.Status)
    assert status and status[-1].samples == len(ori) and status[-1].tx_dropped_frames == 0
    assert status[-1].cmd_crc_errors == 0 and status[-1].bus_errors == 0 and status[-1].dropped_samples == 0
    assert 195 < status[-1].sample_rate_hz < 205
    texts = [m.text for m in by_type(msgs, P.Text)]
    assert texts and texts[0].startswith("orientd ") and "mpu9250" in texts[0]
    # Every sample after the driver's start-up became one orientation frame.
    assert len(ori) >= 0.9 * len(trace.t)
    t = np.array([o.t for o in ori])
    q = np.array([o.q for o in ori])
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-5)
    assert all(o.content == 7 and o.mode == 1 and o.euler is not None and o.std is not None for o in ori)
    assert t[0] >= trace.t[0] and t[-1] <= trace.t[-1] + 0.02
    # 6d on a noise-free trace: inclination within a degree (the sim's 1st-order DLPF lags the motion a little).
    inc = inclination_err_deg(q, truth_at(trace, t))
    assert np.median(inc) < 0.2 and inc.max() < 1.5, (np.median(inc), inc.max())
    # The Euler angles in the frame are those of its quaternion.
    e = np.array([o.euler for o in ori])
    assert np.allclose(R.quat_angle_between(R.quat_from_rpy(e), q), 0, atol=1e-4)


def test_gyro_mode_fast_pipe_follows_truth(trace3):
    """--fast to a pipe never drops (it waits for the reader); --mode gyro starts from the truth and tracks it."""
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace3), "--port", "-", "--fast", "--mode",
                        "gyro", "--samples"], capture_output=True, timeout=60)
    assert p.returncode == 0, p.stderr.decode()
    dec, msgs = decode(p.stdout)
    ori = check_stream(dec, [m for m in msgs], 200)
    samples = by_type(msgs, P.Sample)
    # Gyro and accelerometer always; the AK8963 magnetometer (100 Hz) on about every other 200 Hz sample.
    assert len(samples) == len(ori) and all(s.content in (3, 7) for s in samples)
    n_mag = sum(s.content == 7 for s in samples)
    assert 0.4 * len(samples) < n_mag < 0.6 * len(samples)
    trace = read_trace(trace3)
    t = np.array([o.t for o in ori])
    q = np.array([o.q for o in ori])
    ang = np.degrees(R.quat_angle_between(q, truth_at(trace, t)))
    # Gyro integration of a noise-free sensor through int16 quantization and the sim's low-pass: small drift only.
    assert np.median(ang) < 0.5 and ang.max() < 2.0, (np.median(ang), ang.max())
    # SAMPLE frames are the body-frame sensor values: they reproduce the trace's gyro within quantization + filter.
    g = np.array([s.gyr for s in samples])
    i = np.searchsorted(trace.t, t + 1e-9) - 1
    assert np.median(np.abs(g - trace.gyr[i])) < 0.02


def test_count_duration_and_text_mode(trace3):
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace3), "--port", "-", "--fast", "--count",
                        "25", "--out-rate", "50"], capture_output=True, timeout=60)
    assert p.returncode == 0, p.stderr.decode()
    dec, msgs = decode(p.stdout)
    ori = by_type(msgs, P.Orientation)
    assert len(ori) == 25
    assert np.all(np.diff([o.t_us for o in ori]) == 20000)  # 200 Hz / 4
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace3), "--port", "-", "--fast",
                        "--format", "text", "--duration", "1.0"], capture_output=True, timeout=60, text=True)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "t,qw,qx,qy,qz,roll_deg,pitch_deg,yaw_deg"
    rows = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    assert rows.shape[1] == 8 and 195 <= len(rows) <= 202
    assert np.allclose(np.linalg.norm(rows[:, 1:5], axis=1), 1.0, atol=1e-4)
    assert rows[-1, 0] - rows[0, 0] == pytest.approx(1.0, abs=0.006)


def test_config_file_and_flags_override(tmp, trace3):
    cfg = tmp / "orientd.conf"
    cfg.write_text("# orientd test config\nimu = sim\ntrace = %s\nfast = yes\nport = -\nout-rate = 100\n"
                   "content = euler,bias\nmode = 9d\nsamples = 1\n" % trace3)
    p = subprocess.run([str(ORIENTD), "--config", str(cfg), "--count", "10", "--out-rate", "40"],
                       capture_output=True, timeout=60)
    assert p.returncode == 0, p.stderr.decode()
    dec, msgs = decode(p.stdout)
    ori = by_type(msgs, P.Orientation)
    assert len(ori) == 10 and all(o.content == 3 and o.mode == 2 for o in ori)
    assert np.all(np.diff([o.t_us for o in ori]) == 25000)  # --out-rate 40 on the command line wins
    assert len(by_type(msgs, P.Sample)) == 10
    bad = tmp / "bad.conf"
    bad.write_text("imu = sim\n\ncolour = blue\n")
    p = subprocess.run([str(ORIENTD), "--config", str(bad)], capture_output=True, timeout=30, text=True)
    assert p.returncode == 2 and p.stderr.strip() == "orientd: %s:3: unknown key 'colour'" % bad


@pytest.mark.parametrize("args, code, message", [
    (["--imu", "sim", "--trace", "/nonexistent/x.csv"], 1, "/nonexistent/x.csv"),
    (["--imu", "sim"], 1, "--trace"),
    (["--imu", "bogus"], 1, "not a supported part"),
    (["--imu", "mpu9250", "--bus", "/nonexistent/i2c-9"], 1, "No such file"),
    (["--imu", "mpu9250", "--bus", "/dev/null"], 1, "I2C_FUNCS"),
    (["--imu", "sim", "--rate", "fast"], 2, "--rate"),
    (["--imu", "sim", "--mode", "12d"], 2, "--mode"),
    (["--imu", "sim", "--addr", "0x99"], 2, "--addr"),
    (["--imu", "sim", "--frobnicate"], 2, "unknown option"),
    (["--port"], 2, "missing value"),
    (["--imu", "mpu6050", "--sim-fault", "reset@1"], 1, "--sim-fault needs --imu sim"),
    (["--imu", "sim", "--sim-fault", "reset@1:2"], 2, "only nack and short-read take :N"),
])
def test_bad_input_clear_error(args, code, message):
    p = subprocess.run([str(ORIENTD), *args], capture_output=True, timeout=30, text=True)
    assert p.returncode == code, (p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("orientd: ") and message in lines[0], p.stderr
    assert "Traceback" not in p.stderr and "Sanitizer" not in p.stderr


def test_bad_port_and_baud(tmp, trace3):
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace3), "--port", str(trace3)],
                       capture_output=True, timeout=30, text=True)
    assert p.returncode == 1 and "not a terminal" in p.stderr
    master, slave = os.openpty()
    try:
        p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace3), "--port", os.ttyname(slave),
                            "--baud", "12345"], capture_output=True, timeout=30, text=True)
        assert p.returncode == 1 and "unsupported baud rate 12345" in p.stderr
    finally:
        os.close(master)
        os.close(slave)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_shutdown_restores_tty(trace_long, sig):
    """A tty given by path: raw while streaming at 921600 baud, restored after SIGTERM/SIGINT; exit 0, and the
    stream ends at a frame boundary."""
    master, slave = os.openpty()
    try:
        before = termios.tcgetattr(slave)
        assert before[3] & termios.ICANON  # a fresh pty is in canonical (cooked) mode
        os.set_blocking(master, False)
        p = start(["--imu", "sim", "--trace", trace_long, "--port", os.ttyname(slave), "--baud", "921600",
                   "--realtime", "--content", "all"])
        data = read_fd(master, p, until=lambda b: len(b) > 20000, seconds=20)
        during = termios.tcgetattr(slave)
        assert not during[3] & (termios.ICANON | termios.ECHO), "port not in raw mode"
        assert during[4] == termios.B921600 and during[5] == termios.B921600
        assert p.poll() is None
        p.send_signal(sig)
        data += read_fd(master, p, seconds=10)
        assert p.wait(10) == 0
        data += read_fd(master, p, seconds=0.2)
        after = termios.tcgetattr(slave)
        assert after == before, "tty settings not restored"
    finally:
        if p.poll() is None:
            p.kill()
        os.close(master)
        os.close(slave)
    assert "signal received" in p.stderr.read().decode()
    dec, msgs = decode(data)
    assert dec.pending == 0, "partial frame at the end of the stream"
    assert dec.counters.rejected == 0 and dec.counters.dropped_frames == 0, dec.counters.as_dict()
    assert len(by_type(msgs, P.Orientation)) > 100


def test_commands_on_the_port(tmp, trace_long):
    """Commands on the same pty: replies with the command's seq, state changes, errors for bad commands."""
    link = tmp / "pty_cmd"
    p = start(["--imu", "sim", "--trace", trace_long, "--port", "pty", "--pty-link", link, "--realtime",
               "--out-rate", "100"])
    enc = P.Encoder(seq=1000)
    dec = P.Decoder()
    msgs = []
    try:
        wait_for(link, p)
        fd = open_pty_reader(link)

        def pump(seconds):
            msgs.extend(dec.feed(read_fd(fd, p, seconds=seconds)))

        def pump_until(cond, what, timeout=10.0):
            """Read until cond() holds (a generous deadline: a loaded machine is slow, not wrong)."""
            end = time.monotonic() + timeout
            while not cond():
                if time.monotonic() > end or p.poll() is not None:
                    raise AssertionError("%s: not within %.0f s" % (what, timeout))
                pump(0.05)

        def reply_index(seq):
            return next((i for i, m in enumerate(msgs) if isinstance(m, P.Reply) and m.cmd_seq == seq), None)

        def command(cmd, args=b""):
            seq = enc.seq
            os.write(fd, enc.command(cmd, args))
            pump_until(lambda: reply_index(seq) is not None, "no reply to command 0x%02x" % cmd)
            return msgs[reply_index(seq)]

        def orientations_after(i):
            return [m for m in msgs[i + 1:] if isinstance(m, P.Orientation)]

        pump(0.3)
        r = command(P.CMD_GET_VERSION)
        assert r.ok and r.results[0] == 1 and r.results[4:11] == b"mpu9250"
        r = command(P.CMD_SET_RATE, struct.pack("<f", 50.0))
        assert r.ok and struct.unpack("<f", r.results)[0] == 50.0
        r = command(P.CMD_GET_CONFIG)
        mode, content, samples, _, rate, sensor_rate = struct.unpack_from("<BBBBff", r.results)
        assert r.ok and (mode, rate, sensor_rate) == (1, 50.0, 1000.0)
        config_at = reply_index(r.cmd_seq)  # after SET_RATE's reply: every frame from here on is at 50 Hz
        pump_until(lambda: len(orientations_after(config_at)) > 10, "frames after SET_RATE")
        t = [m.t_us for m in orientations_after(config_at)]
        assert np.all(np.diff(t) == 20000), "SET_RATE 50 not in effect"
        r = command(P.CMD_SET_RATE, struct.pack("<f", 5000.0))
        assert r.status == 2  # BAD_ARGUMENT: above the sensor rate
        r = command(0x7E)
        assert r.status == 1  # UNKNOWN_COMMAND
        r = command(P.CMD_SET_MODE, b"\x05")
        assert r.status == 2
        os.write(fd, b"\x13\x37garbage\x00")  # a frame with bad COBS/CRC: counted, no reply
        r = command(P.CMD_STOP)
        assert r.ok
        stop_at = reply_index(r.cmd_seq)
        pump(0.5)  # time for frames that should not come (at 50 Hz, 25 of them)
        r = command(P.CMD_GET_STATUS)
        # Frames go out in order: one queued before STOP came precedes its reply, so none may follow it.
        assert not orientations_after(stop_at), "frames after STOP"
        st = P._status_from(r.seq, r.t_us, r.results)
        assert r.ok and st.streaming == 0 and st.cmd_rejected == 3 and st.cmd_crc_errors == 1
        r = command(P.CMD_START)
        assert r.ok
        start_at = reply_index(r.cmd_seq)
        pump_until(lambda: orientations_after(start_at), "no frames after START")
        p.send_signal(signal.SIGTERM)
        pump(2)
        assert p.wait(10) == 0
        os.close(fd)
    finally:
        if p.poll() is None:
            p.kill()
    assert dec.counters.rejected == 0 and dec.counters.dropped_frames == 0, dec.counters.as_dict()


def test_slow_reader_drops_whole_frames(tmp, trace_long):
    """1 kHz of full frames + samples into a pty nobody reads for a while: whole frames are dropped and counted,
    and what the late reader gets decodes without a single bad frame."""
    link = tmp / "pty_slow"
    p = start(["--imu", "sim", "--trace", trace_long, "--port", "pty", "--pty-link", link, "--realtime",
               "--content", "all", "--samples", "--duration", "2.5", "--status-period", "200"])
    try:
        wait_for(link, p)
        time.sleep(1.2)  # nobody reads: the pty buffer and orientd's ring fill up
        fd = open_pty_reader(link)
        data = read_fd(fd, p, seconds=20)
        os.close(fd)
        assert p.wait(10) == 0
    finally:
        if p.poll() is None:
            p.kill()
    dec, msgs = decode(data)
    c = dec.counters
    assert c.rejected == 0 and c.garbage_bytes == 0, c.as_dict()
    assert c.dropped_frames > 100, "expected gaps from frames dropped while nobody read"
    status = by_type(msgs, P.Status)
    assert status and status[-1].tx_dropped_frames > 100
    # Frames lost in orientd are exactly the gaps the receiver sees (nothing else is lost).
    assert c.dropped_frames <= status[-1].tx_dropped_frames + 1


def test_systemd_notify(tmp, trace3):
    """READY=1 at start, WATCHDOG=1 while samples flow, STOPPING=1 at the end (sd_notify protocol, no libsystemd)."""
    import socket
    path = str(tmp / "notify.sock")
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(path)
    s.settimeout(5)
    try:
        env = dict(os.environ, NOTIFY_SOCKET=path, WATCHDOG_USEC="200000")
        t0 = time.monotonic()
        p = start(["--imu", "sim", "--trace", trace3, "--port", "-", "--realtime", "--duration", "1.0"],
                  stdout=subprocess.DEVNULL, stdin=subprocess.DEVNULL, env=env)
        got = []
        t_rx = []
        s.settimeout(0.2)
        while p.poll() is None or not got or got[-1] != "STOPPING=1":
            try:
                got.append(s.recv(256).decode())
                t_rx.append(time.monotonic())
            except socket.timeout:
                if p.poll() is not None:
                    break
        assert p.wait(10) == 0, p.stderr.read().decode()
        wall = time.monotonic() - t0
    finally:
        s.close()
    assert got[0] == "READY=1" and got[-1] == "STOPPING=1", got
    # WATCHDOG=1 every WATCHDOG_USEC / 2 = 100 ms (orientd's CLOCK_MONOTONIC) while samples flow, over about 1 s:
    # never more often (at most one per 100 ms of this run's wall time, however long a loaded machine made it), and
    # not less often (two of them received 100 ms apart; a descheduled orientd or reader only delays some). How many
    # is how much of the run orientd was scheduled, not checked beyond a few.
    n = got.count("WATCHDOG=1")
    assert 3 <= n <= wall / 0.1 + 1, (n, wall, got)
    wd = np.array([t for t, m in zip(t_rx, got) if m == "WATCHDOG=1"])
    assert np.diff(wd).min() < 0.15, np.diff(wd)


@pytest.mark.parametrize("part", ["mpu6050", "mpu6500", "mpu9250", "lsm6dso", "lsm6dso+qmc5883l", "icm42688",
                                  "icm42688+qmc5883l"])
def test_every_simulated_part(trace3, part):
    """Each simulated board through its real driver: continuous stream at the part's rate, gyro integration on truth
    (LSM6DSO runs at its own 208 Hz ODR, resampling the 200 Hz trace; ICM-42688 timestamps from its FIFO)."""
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--sim-part", part, "--trace", str(trace3), "--port", "-",
                        "--fast", "--mode", "gyro"], capture_output=True, timeout=60)
    assert p.returncode == 0, p.stderr.decode()
    dec, msgs = decode(p.stdout)
    rate = 208.0 if part.startswith("lsm6dso") else 200.0
    ori = by_type(msgs, P.Orientation)
    assert dec.counters.rejected == 0 and dec.counters.dropped_frames == 0
    dt = np.diff([o.t_us for o in ori])
    assert np.all(np.abs(dt - 1e6 / rate) <= 1), np.unique(dt)
    assert len(ori) > 0.9 * 3.0 * rate
    trace = read_trace(trace3)
    t = np.array([o.t for o in ori])
    ang = np.degrees(R.quat_angle_between(np.array([o.q for o in ori]), truth_at(trace, t)))
    assert np.median(ang) < 0.5 and ang.max() < 1.5, (part, np.median(ang), ang.max())


def test_reader_goes_away(trace_long):
    """stdout closed by its reader: orientd stops at once with exit 0; a tty whose other end disappears (a pulled
    USB-serial cable): exit 1 with the reason, so that systemd restarts it."""
    p = start(["--imu", "sim", "--trace", trace_long, "--port", "-", "--fast"])
    p.stdout.read(5000)
    p.stdout.close()
    assert p.wait(10) == 0
    assert "output closed by the reader" in p.stderr.read().decode()
    master, slave = os.openpty()
    path = os.ttyname(slave)
    p = start(["--imu", "sim", "--trace", trace_long, "--port", path, "--realtime"])
    try:
        read_fd(master, p, until=lambda b: len(b) > 2000, seconds=20)
        os.close(slave)
        os.close(master)  # the other end is gone: writes to the tty fail with EIO
        assert p.wait(10) == 1
    finally:
        if p.poll() is None:
            p.kill()
    err = p.stderr.read().decode()
    assert "stopping" in err and path in err, err


def test_mounting_and_calibration_flags(trace3):
    """--mount and --*-offset/--*-matrix reach the samples: SAMPLE frames are M (raw - offset), then rotated into
    the body frame, and the estimate's inclination follows the mounting."""
    def run(*extra):
        p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace3), "--port", "-", "--fast",
                            "--samples", *extra], capture_output=True, timeout=60)
        assert p.returncode == 0, p.stderr.decode()
        _, msgs = decode(p.stdout)
        s = by_type(msgs, P.Sample)
        o = by_type(msgs, P.Orientation)
        return np.array([x.gyr for x in s]), np.array([x.acc for x in s]), np.array([x.q for x in o])

    g0, a0, q0 = run()
    g1, a1, q1 = run("--mount", "-y+x+z")  # body x = -sensor y, body y = +sensor x, body z = sensor z
    assert np.allclose(g1, np.stack([-g0[:, 1], g0[:, 0], g0[:, 2]], axis=1), atol=1e-6)
    assert np.allclose(a1, np.stack([-a0[:, 1], a0[:, 0], a0[:, 2]], axis=1), atol=1e-5)
    up = np.array([0.0, 0.0, 1.0])
    u0 = R.quat_rotate(R.quat_conj(q0), up)
    u1 = R.quat_rotate(R.quat_conj(q1), up)
    assert np.allclose(u1, np.stack([-u0[:, 1], u0[:, 0], u0[:, 2]], axis=1), atol=2e-3)
    g2, a2, _ = run("--gyro-offset", "0.01,-0.02,0.03", "--acc-matrix", "2,0,0,0,1,0,0,0,1",
                    "--mount", "0.70710678,0,0,0.70710678")  # the same 90 deg about z, as a quaternion
    assert np.allclose(g2, np.stack([-(g0[:, 1] + 0.02), g0[:, 0] - 0.01, g0[:, 2] - 0.03], axis=1), atol=1e-5)
    assert np.allclose(a2, np.stack([-a0[:, 1], 2 * a0[:, 0], a0[:, 2]], axis=1), atol=1e-4)


def _run_with_commands(argv, commands):
    """Run orientd with commands already in its stdin pipe when it starts, so --fast cannot replay part of the
    trace before it reads them (with input= the write races the replay: on a slow machine a calibration started a
    second late)."""
    rfd, wfd = os.pipe()
    try:
        os.write(wfd, commands)  # a few frames: far below the pipe's capacity
        os.close(wfd)
        wfd = -1
        return subprocess.run(argv, stdin=rfd, capture_output=True, timeout=60)
    finally:
        os.close(rfd)
        if wfd >= 0:
            os.close(wfd)


def test_calibrate_gyro_command_on_stdin(tmp):
    """Commands also come on stdin with --port -: CALIBRATE_GYRO at rest measures the bias, replies with it when
    the window ends, and the gyro offset then removes it from every sample."""
    bias = (0.01, -0.02, 0.005)
    path = tmp / "static.csv"
    try:
        from imusim.cli import main as imusim_main
    except ImportError:
        pytest.skip("imusim not importable: no noisy static trace")
    assert imusim_main(["generate", "static", "--preset", "mpu9250", "--rate", "200", "--duration", "3", "--seed",
                        "5", "--gyro-bias", "%g,%g,%g" % bias, "-o", str(path)]) in (0, None)
    enc = P.Encoder(seq=77)
    cmd = enc.command(P.CMD_CALIBRATE_GYRO, struct.pack("<f", 1.0)) + enc.command(P.CMD_SET_MODE, b"\x02")
    p = _run_with_commands([str(ORIENTD), "--imu", "sim", "--trace", str(path), "--port", "-", "--fast", "--samples"],
                           cmd)
    assert p.returncode == 0, p.stderr.decode()
    _, msgs = decode(p.stdout)
    replies = {r.cmd_seq: r for r in by_type(msgs, P.Reply)}
    assert replies[78].seq < 10, "the commands were not read at the start of the stream"
    assert replies[78].status == 4  # BUSY: the calibration was running when it arrived
    r = replies[77]
    assert r.ok and r.cmd == P.CMD_CALIBRATE_GYRO
    got = struct.unpack("<3f", r.results)
    assert np.allclose(got, bias, atol=1.5e-3), got
    after = [s for s in by_type(msgs, P.Sample) if s.seq > r.seq]
    assert len(after) > 200
    assert np.allclose(np.mean([s.gyr for s in after], axis=0), 0.0, atol=1.5e-3)


# ------------------------------------------------------------------------------------------------ issue-5 findings
def _imusim(args):
    try:
        from imusim.cli import main as imusim_main
    except ImportError:
        pytest.skip("imusim not importable")
    assert imusim_main(args) in (0, None)


@pytest.fixture(scope="module")
def noisy2(tmp):
    """A short realistic trace (MPU-9250 noise, bias, quantization in the trace itself), on the 200 Hz grid."""
    path = tmp / "handheld200.csv"
    _imusim(["generate", "handheld", "--preset", "mpu9250", "--rate", "200", "--duration", "2", "--seed", "4",
             "-o", str(path)])
    return path


def _stream_fast(trace, *extra):
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace), "--port", "-", "--fast", *map(str, extra)],
                       capture_output=True, timeout=60, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr.decode()
    dec, msgs = decode(p.stdout)
    return dec, msgs, p.stderr.decode()


def _replay(trace, mode):
    p = subprocess.run([str(ORIENTD), "--replay", str(trace), "--mode", mode], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 0, p.stderr
    return np.loadtxt(p.stdout.splitlines()[1:], delimiter=",", ndmin=2)


@pytest.mark.parametrize("mode, bound_deg", [("gyro", 0.2), ("6d", 0.2), ("9d", None)])
def test_stream_equals_replay(noisy2, mode, bound_deg):
    """`--imu sim` runs the estimator as `--replay` does: one sample per trace row from the first row on (the
    part's start-up is held at row 0), stamped with the trace's own t, same settings and start. What differs is
    the simulated sensor (int16 quantization, its low-pass; in 9d the AK8963's 100 Hz field on every other
    sample, its first reading on the third): the orientations agree within that."""
    dec, msgs, _ = _stream_fast(noisy2, "--mode", mode)
    ori = check_stream(dec, msgs, 200)
    trace = read_trace(noisy2)
    rep = _replay(noisy2, mode)
    assert len(ori) == len(trace.t) == len(rep)
    assert np.allclose([o.t for o in ori], trace.t, atol=1e-6)
    ang = np.degrees(R.quat_angle_between(np.array([o.q for o in ori]), rep[:, 1:5]))
    if bound_deg is not None:
        assert ang.max() < bound_deg, (mode, np.median(ang), ang.max())
    else:
        ang = ang[10:]  # from the third sample on the field is in; the first heading comes from it
        assert np.median(ang) < 1.5 and np.percentile(ang, 95) < 3.0, (np.median(ang), ang.max())


def test_trace_end_no_samples_past_it(noisy2):
    """The last sample is the trace's last row (the zero-order hold past the end produces nothing), and the end
    message counts what was streamed."""
    trace = read_trace(noisy2)
    for part, rate in (("mpu9250", 200.0), ("lsm6dso", 208.0), ("icm42688", 200.0)):
        _, msgs, err = _stream_fast(noisy2, "--sim-part", part)
        ori = by_type(msgs, P.Orientation)
        t = np.array([o.t for o in ori])
        assert t[0] == pytest.approx(trace.t[0], abs=1e-6) and t[-1] <= trace.t[-1] + 1e-6, (part, t[0], t[-1])
        assert t[-1] > trace.t[-1] - 1.0 / rate - 1e-6, part
        end = [m.text for m in by_type(msgs, P.Text) if "ended" in m.text]
        assert end and ("ended: %d samples streamed from its %d rows" % (len(ori), len(trace.t))) in end[0], end
        assert by_type(msgs, P.Status)[-1].samples == len(ori)


def test_1khz_trace_starts_at_its_first_row(tmp):
    """At 1 kHz the part's FIFO holds a sample taken while it started up (a copy of the held first row) before row
    0: it is not data. The stream starts at the trace's first t (never a negative time wrapped to 2^64 us) and
    carries exactly one sample per row, in time order."""
    path = tmp / "random1k.csv"
    _imusim(["generate", "random", "--rate", "1000", "--duration", "0.5", "--seed", "7", "-o", str(path)])
    trace = read_trace(path)
    _, msgs, _ = _stream_fast(path)
    t = np.array([o.t for o in by_type(msgs, P.Orientation)])
    assert len(t) == len(trace.t), (len(t), len(trace.t))
    assert t[0] == pytest.approx(trace.t[0], abs=1e-6) and np.all(np.diff(t) > 0), t[:3]


def test_realtime_timestamps_map_to_monotonic(tmp, trace3):
    """--realtime: a TEXT line gives CLOCK_MONOTONIC_us = timestamp_us + OFFSET, so a receiver's
    time.monotonic() minus the frame's time is the latency: small and never negative."""
    import re
    link = tmp / "pty_clock"
    p = start(["--imu", "sim", "--trace", trace3, "--port", "pty", "--pty-link", link, "--realtime",
               "--duration", "2.0"])
    lat = []
    off = []
    dec = P.Decoder()

    def on_chunk(chunk):
        now_us = time.monotonic_ns() // 1000
        for m in dec.feed(chunk):
            if isinstance(m, P.Text):
                g = re.search(r"CLOCK_MONOTONIC_us = timestamp_us \+ (-?\d+)", m.text)
                if g:
                    off.append(int(g.group(1)))
            elif isinstance(m, P.Orientation) and off:
                lat.append(now_us - (m.t_us + off[0]))
    try:
        wait_for(link, p)
        fd = open_pty_reader(link)
        read_fd(fd, p, seconds=20, on_chunk=on_chunk)
        os.close(fd)
        assert p.wait(10) == 0
    finally:
        if p.poll() is None:
            p.kill()
    assert len(off) == 1 and len(lat) > 350
    lat = np.array(lat)
    # A frame leaves after its sample's edge: never before it (2 us of rounding aside). And not long after: of the
    # frames of the last second, the promptest arrives within 0.1 s of its edge (a wrong offset, or pacing much
    # slower than real time, would make all of them late; a loaded machine only makes some late, unless it stops
    # orientd or this reader for the whole second). How late the typical frame is (the pty, this reader, the
    # machine's load; the first frames wait in the pty until the reader opens it) is not checked.
    assert lat.min() >= -2, lat.min()
    assert lat[len(lat) // 2:].min() < 100000, lat[len(lat) // 2:].min()
    _, msgs, _ = _stream_fast(trace3, "--count", "1")
    assert any("--fast: not paced" in m.text for m in by_type(msgs, P.Text))


def test_calibrate_gyro_fails_on_slow_rotation(tmp):
    """A slow steady rotation (5 deg/s: no rate variance at all) is not rest: CALIBRATE_GYRO answers FAILED and
    leaves the gyro offset alone (it used to answer OK with the rotation as the 'bias')."""
    path = tmp / "slow_rot.csv"
    _imusim(["generate", "constant_rate", "--param", "dps=5", "--preset", "mpu9250", "--rate", "200", "--duration",
             "2", "--seed", "1", "-o", str(path)])
    enc = P.Encoder(seq=90)
    p = _run_with_commands([str(ORIENTD), "--imu", "sim", "--trace", str(path), "--port", "-", "--fast"],
                           enc.command(P.CMD_CALIBRATE_GYRO, struct.pack("<f", 1.0)))
    assert p.returncode == 0, p.stderr.decode()
    _, msgs = decode(p.stdout)
    r = [m for m in by_type(msgs, P.Reply) if m.cmd_seq == 90]
    assert len(r) == 1 and r[0].status == 3, [(m.cmd_seq, m.status) for m in by_type(msgs, P.Reply)]


def test_sim_faults_recovery_and_details(trace3):
    """Faults injected into the simulated part at a trace time: a part that resets itself is a recovery (said in a
    TEXT line, no bus error counted, samples go on); samples read before a failed transfer are kept; error
    messages carry the driver's detail next to the error."""
    dec, msgs, err = _stream_fast(trace3, "--sim-fault", "reset@1.0", "--status-period", "0")
    texts = [m.text for m in by_type(msgs, P.Text)]
    assert any("reset itself" in t and "configured again" in t for t in texts), texts
    assert "read failed" not in err
    st = by_type(msgs, P.Status)[-1]
    assert st.bus_errors == 0
    t = np.array([o.t for o in by_type(msgs, P.Orientation)])
    assert t[-1] > 2.9 and np.all(np.diff(t) > 0)
    gap = np.diff(t).max()
    assert 0.005 < gap < 0.3  # the part's own reset and start-up (simulated time) is the only gap
    assert st.dropped_samples == int(round(gap / 0.005)) - 1
    # Cut transfers (retried, then reported): every sample the driver returned arrives, nothing is invented.
    dec, msgs, err = _stream_fast(trace3, "--sim-fault", "short-read@1.0:2")
    ori = by_type(msgs, P.Orientation)
    st = by_type(msgs, P.Status)[-1]
    assert st.bus_errors >= 1 and st.samples == len(ori) == len(read_trace(trace3).t) - st.dropped_samples
    # A FIFO overflow: the samples lost are counted once (the hole in the timeline), and the time stays sane (no
    # pile-up of samples 1 us apart) for parts stamped by the edge and by their own clock.
    n_rows = len(read_trace(trace3).t)
    for part in ("mpu9250", "icm42688", "lsm6dso"):
        dec, msgs, err = _stream_fast(trace3, "--sim-part", part, "--sim-fault", "overflow@1.0")
        assert any("FIFO overflow" in m.text for m in by_type(msgs, P.Text)), part
        st = by_type(msgs, P.Status)[-1]
        dt = np.diff([o.t_us for o in by_type(msgs, P.Orientation)])
        period_us = 1e6 / (208.0 if part == "lsm6dso" else 200.0)
        # (The LSM6DSO keeps the fault's copies, 30 samples in one period: spread evenly, 300 us apart.)
        assert dt.min() >= (100 if part == "lsm6dso" else period_us / 2), (part, dt.min())
        if part == "mpu9250":
            assert st.samples + st.dropped_samples == n_rows and 0 < st.dropped_samples < 10, \
                (st.samples, st.dropped_samples)
    # A bus that does not answer at start: the message says which device and how.
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--trace", str(trace3), "--sim-fault", "nack@-1"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 1
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "bus transfer failed (IMU: " in lines[0], p.stderr
    # 9d on a board without a magnetometer: streams as 6d and says why the field is missing (which device, not
    # "the device did not identify" alone).
    _, msgs, err = _stream_fast(trace3, "--sim-part", "mpu6050", "--mode", "9d", "--count", "5")
    assert "heading is not referenced; magnetometer: none answered" in err, err
    p = subprocess.run([str(ORIENTD), "--imu", "sim", "--sim-fault", "melt@1"], capture_output=True, text=True,
                       timeout=30)
    assert p.returncode == 2 and "--sim-fault" in p.stderr and "KIND@T" in p.stderr
