# SPDX-License-Identifier: MIT
"""orientd hardening (issue 12, device side): each reproduction of the issue, run against the real binary.

Item 5: SET_CALIBRATION with 1e38 entries (whose float determinant overflowed past the singularity check) and
SET_RATE 1e-30 / inf are refused with a BAD_ARGUMENT reply and a TEXT line saying why, the stream goes on
unchanged, STATUS carries the flags of the last sample; the --*-matrix flags pass the same check; `content all`
means the same in --content, the config file and SET_CONTENT.
Item 7: --rate beyond the part's range is refused instead of clamped; no "FIFO overflow: samples lost" at 4-8 kHz
when nothing was lost, and an overflow says what it cost.
Item 8: a device node that does not open says what to do (group, udev rule, enable I2C / modprobe i2c-dev).
Item 9: the simulated sensor's rate is the trace's median interval (a 1-hour gap does not make a 3.9 Hz sensor);
a second orientd refuses a --pty-link that points at the first one's live pty, and the first keeps it.
Item 10: the config file takes a UTF-8 BOM and `key = value # comment`; scripts/ci/systemd.sh passes.
The binary is $ORIENT_BUILD_DIR/orientd (default <repo>/build/orientd).
"""
import math
import os
import re
import select
import shutil
import signal
import struct
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from orient import protocol as P

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ORIENT_BUILD_DIR", ROOT / "build"))
ORIENTD = BUILD / "orientd"
SHIM = BUILD / "tests" / "shim" / "liborient_i2c_shim.so"

pytestmark = pytest.mark.skipif(not ORIENTD.exists(), reason=f"{ORIENTD} missing (build the firmware first)")

BAD_INPUT = 1 << 6
GAP = 1 << 5


# ------------------------------------------------------------------------------------------------ helpers
def shim_env():
    """LD_PRELOAD for the emulated i2c-dev adapter /dev/i2c-7 (under an ASan build, the sanitizer runtime first)."""
    libs = [str(SHIM)]
    r = subprocess.run(["ldd", str(ORIENTD)], capture_output=True, text=True)
    m = re.search(r"(\S*libasan\.so\S*) => (\S+)", r.stdout)
    if m:
        libs.insert(0, m.group(2))
    return dict(os.environ, LD_PRELOAD=":".join(libs), ORIENT_SHIM_DEV="/dev/i2c-7")


def write_trace(path: Path, t, rate_meta=None, tilt_deg=10.0, rate_z=0.2):
    """A trace turning at rate_z rad/s about z from a tilt about x, exact truth, at the times t."""
    t = np.asarray(t, dtype=float)
    a = math.radians(tilt_deg)
    with open(path, "w") as fh:
        fh.write("# source: test_orientd_hardening\n")
        if rate_meta:
            fh.write("# rate_hz: %g\n" % rate_meta)
        fh.write("t,gx,gy,gz,ax,ay,az,qw,qx,qy,qz\n")
        for ti in t:
            yaw = rate_z * ti
            # q = Rz(yaw) * Rx(a); body rate: rate_z about the world z, in the body frame Rx(a)^T z
            qz = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
            qx = (math.cos(a / 2), math.sin(a / 2), 0.0, 0.0)
            q = (qz[0] * qx[0], qz[0] * qx[1], qz[3] * qx[1], qz[3] * qx[0])  # Hamilton product qz * qx
            g = (0.0, rate_z * math.sin(a), rate_z * math.cos(a))
            acc = (0.0, 9.80665 * math.sin(a), 9.80665 * math.cos(a))
            fh.write("%.9f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n" % (ti, *g, *acc, *q))
    return path


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("hardening")


@pytest.fixture(scope="module")
def trace200(tmp):
    return write_trace(tmp / "turn200.csv", np.arange(600) / 200.0, rate_meta=200)


def run(args, stdin=subprocess.DEVNULL, timeout=60, **kw):
    return subprocess.run([str(ORIENTD), *map(str, args)], capture_output=True, timeout=timeout, stdin=stdin, **kw)


def run_with_commands(args, commands: bytes):
    """orientd with the commands already in its stdin pipe when it starts (so --fast cannot race them)."""
    rfd, wfd = os.pipe()
    try:
        os.write(wfd, commands)
        os.close(wfd)
        wfd = -1
        return run(args, stdin=rfd)
    finally:
        os.close(rfd)
        if wfd >= 0:
            os.close(wfd)


def decode(data: bytes):
    return P.Decoder().feed(data)


def of(msgs, cls):
    return [m for m in msgs if isinstance(m, cls)]


def incl_err_deg(q, qt):
    """Angle between the body-frame vertical of q and of qt (both (N,4) w,x,y,z)."""
    def up(q):
        w, x, y, z = q.T
        # third row of R(q): the world z axis seen in the body frame
        return np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1)
    c = np.clip(np.sum(up(q) * up(qt), axis=-1), -1, 1)
    return np.degrees(np.arccos(c))


def calib_args(sensor: int, offset, matrix) -> bytes:
    return struct.pack("<B3f9f", sensor, *offset, *matrix)


# ------------------------------------------------------------------------------------------------ item 5
def test_calibration_1e38_refused_and_stream_not_frozen(trace200):
    """`orient send calibration acc 1e38 0 0 1e38 0 0 0 1e38 0 0 0 1e38` was accepted (the float determinant
    overflowed past the singularity check): the orientation froze while STATUS still said healthy."""
    enc = P.Encoder(seq=100)
    big = 1e38
    cmds = (enc.command(P.CMD_SET_CALIBRATION, calib_args(1, (big, 0, 0), (big, 0, 0, 0, big, 0, 0, 0, big)))
            + enc.command(P.CMD_SET_CALIBRATION, calib_args(0, (0, 0, 0), (big, 0, 0, 0, big, 0, 0, 0, big)))
            + enc.command(P.CMD_SET_CALIBRATION, calib_args(2, (0, 0, 0), (1, 0, 0, 0, 1, 0, 1, 1, 1e-6)))
            + enc.command(P.CMD_SET_CALIBRATION, calib_args(1, (0.01, 0, 0), (1.01, 0, 0, 0, 0.99, 0, 0, 0, 1)))
            + enc.command(P.CMD_GET_STATUS))
    p = run_with_commands(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--status-period", "100"],
                          cmds)
    assert p.returncode == 0, p.stderr.decode()
    msgs = decode(p.stdout)
    replies = {r.cmd_seq: r for r in of(msgs, P.Reply)}
    assert [replies[s].status for s in (100, 101, 102, 103, 104)] == [2, 2, 2, 0, 0], replies
    texts = [m.text for m in of(msgs, P.Text)]
    assert sum("refused: calibration matrix entry beyond" in t or "refused: calibration offset beyond" in t
               for t in texts) == 2, texts
    assert any("refused: calibration matrix is singular or nearly so" in t for t in texts), texts
    # Not frozen: the orientation follows the trace to the end, and no sample was unusable.
    ori = of(msgs, P.Orientation)
    assert len(ori) == 600
    q = np.array([o.q for o in ori])
    assert np.ptp(q[:, 3]) > 0.2  # it kept turning (0.2 rad/s for 3 s)
    assert not any(o.flags & BAD_INPUT for o in ori)
    # STATUS reports the flags of the last sample: the same as the ORIENTATION frame before it.
    last_flags = {}
    for m in msgs:
        if isinstance(m, P.Orientation):
            last_flags["f"] = m.flags
        elif isinstance(m, P.Status) and "f" in last_flags:
            assert m.est_flags == last_flags["f"], (m.est_flags, last_flags["f"])


def test_status_flags_not_healthy_while_frozen(tmp):
    """STATUS est_flags are the last sample's (as its ORIENTATION frame carried them), and say GAP while no samples
    come (a bus that stopped answering): the estimate is not updated then, and STATUS used to say healthy."""
    trace = write_trace(tmp / "turn_flags.csv", np.arange(3 * 400) / 400.0, rate_meta=400)
    p = run(["--imu", "sim", "--sim-part", "icm42688", "--trace", trace, "--port", "-", "--fast",
             "--status-period", "100", "--sim-fault", "nack@1.0:0", "--sim-fault", "clear@2.0"])
    assert p.returncode == 0, p.stderr.decode()
    msgs = decode(p.stdout)
    status = of(msgs, P.Status)
    out = [s for s in status if 1.1e6 < s.t_us < 1.95e6]  # the bus is down from 1.0 to 2.0 s
    ok = [s for s in status if s.t_us < 0.95e6 or s.t_us > 2.1e6]
    assert len(out) >= 7 and all(s.est_flags & GAP for s in out), [(s.t_us, s.est_flags) for s in out]
    assert len(ok) >= 15 and not any(s.est_flags & GAP for s in ok), [(s.t_us, s.est_flags) for s in ok]
    flags = None
    for m in msgs:
        if isinstance(m, P.Orientation):
            flags = m.flags
        elif isinstance(m, P.Status) and flags is not None and not (m.est_flags & GAP):
            assert m.est_flags == flags


def test_calibration_flags_same_check(trace200):
    p = run(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--count", "1",
             "--acc-matrix", "1e38,0,0,0,1e38,0,0,0,1e38"])
    assert p.returncode == 1
    assert "--acc-offset / --acc-matrix: calibration matrix entry beyond" in p.stderr.decode()
    p = run(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--count", "1",
             "--mag-matrix", "1,2,3,1,2,3,0,0,1"])
    assert p.returncode == 1 and "singular" in p.stderr.decode()
    p = run(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--count", "1", "--gyro-offset", "1e5,0,0"])
    assert p.returncode == 1 and "offset beyond" in p.stderr.decode()


def test_rate_limits(trace200):
    """`rate 1e-30` was accepted (one frame per 1e6 samples: the stream looked dead); inf (what 1e39 becomes in a
    float32) and 0.05 Hz are refused too; 0.1 Hz is the lowest rate and is reported as the rate in effect."""
    enc = P.Encoder(seq=10)
    cmds = (enc.command(P.CMD_SET_RATE, struct.pack("<f", 1e-30))
            + enc.command(P.CMD_SET_RATE, struct.pack("<f", math.inf))
            + enc.command(P.CMD_SET_RATE, struct.pack("<f", 0.05))
            + enc.command(P.CMD_SET_RATE, struct.pack("<f", 250.0))
            + enc.command(P.CMD_GET_CONFIG)
            + enc.command(P.CMD_SET_RATE, struct.pack("<f", 0.1))
            + enc.command(P.CMD_GET_CONFIG))
    p = run_with_commands(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast"], cmds)
    assert p.returncode == 0, p.stderr.decode()
    msgs = decode(p.stdout)
    r = {m.cmd_seq: m for m in of(msgs, P.Reply)}
    assert [r[s].status for s in range(10, 17)] == [2, 2, 2, 2, 0, 0, 0]
    texts = [m.text for m in of(msgs, P.Text)]
    assert sum("refused: the rate is below the lowest output rate, 0.1 Hz" in t for t in texts) == 2, texts
    assert any("refused: the rate must be a positive finite number" in t for t in texts), texts
    assert any("refused: the rate is above the sensor rate" in t for t in texts), texts
    rate_before = struct.unpack_from("<ff", r[14].results, 4)
    assert rate_before == (200.0, 200.0)  # nothing refused changed the rate
    assert struct.unpack("<f", r[15].results)[0] == pytest.approx(0.1)
    assert struct.unpack_from("<f", r[16].results, 4)[0] == pytest.approx(0.1)
    for v in ("1e-30", "0.05"):
        p = run(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--out-rate", v])
        assert p.returncode == 1 and "below the lowest output rate" in p.stderr.decode(), p.stderr


def test_content_all_consistent(tmp, trace200):
    """`content all` is the same set of fields in --content, the config file and SET_CONTENT (bits 7)."""
    p = run(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--count", "3", "--content", "all"])
    assert p.returncode == 0, p.stderr.decode()
    assert {o.content for o in of(decode(p.stdout), P.Orientation)} == {7}
    cfg = tmp / "content.conf"
    cfg.write_text("content = ALL   # every field\n")
    p = run(["--config", cfg, "--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--count", "3"])
    assert p.returncode == 0, p.stderr.decode()
    assert {o.content for o in of(decode(p.stdout), P.Orientation)} == {7}
    enc = P.Encoder(seq=1)
    p = run_with_commands(["--imu", "sim", "--trace", trace200, "--port", "-", "--fast", "--count", "5"],
                          enc.command(P.CMD_SET_CONTENT, struct.pack("<BBH", 7, 0, 1000)))
    msgs = decode(p.stdout)
    assert of(msgs, P.Reply)[0].status == 0
    assert of(msgs, P.Orientation)[-1].content == 7
    for bad in ("none,euler", "euler,,bias", "quat", "7"):
        p = run(["--imu", "sim", "--trace", trace200, "--port", "-", "--content", bad])
        assert p.returncode == 2 and "is not a content list" in p.stderr.decode(), (bad, p.stderr)


# ------------------------------------------------------------------------------------------------ item 7
def test_rate_beyond_part_refused(tmp, trace200):
    """`--rate 100000` was silently clamped to the part's fastest rate."""
    for part, top in (("icm42688", 8000), ("mpu9250", 1000)):
        p = run(["--imu", "sim", "--sim-part", part, "--trace", trace200, "--port", "-", "--fast", "--rate", "100000"])
        err = p.stderr.decode()
        assert p.returncode == 1, err
        assert "--rate 100000 Hz is beyond the %s's range" % part in err and "%g Hz" % top in err, err
    p = run(["--imu", "sim", "--sim-part", "icm42688", "--trace", trace200, "--port", "-", "--fast", "--rate", "1"])
    assert p.returncode == 1 and "beyond the icm42688's range" in p.stderr.decode()
    # A rate the part rounds is said at start.
    p = run(["--imu", "sim", "--sim-part", "icm42688", "--trace", trace200, "--port", "-", "--fast", "--rate", "300",
             "--count", "3"])
    assert p.returncode == 0
    assert "200.0 Hz (--rate 300 Hz: the part's nearest rate)" in p.stderr.decode()


@pytest.mark.parametrize("rate", [4000, 8000])
def test_no_spurious_fifo_overflow_at_high_rates(tmp, rate):
    """At 4-8 kHz the ICM-42688's 2 KB FIFO filled while the driver set up the magnetometer, before the first
    sample: "IMU FIFO overflow: samples lost" although every row arrived."""
    n = rate // 2
    trace = write_trace(tmp / ("turn%d.csv" % rate), np.arange(n) / rate, rate_meta=rate)
    p = run(["--imu", "sim", "--sim-part", "icm42688", "--trace", trace, "--port", "-", "--fast",
             "--status-period", "0"])
    err = p.stderr.decode()
    assert p.returncode == 0, err
    assert "FIFO overflow" not in err, err
    assert "%d samples streamed from its %d rows" % (n, n) in err, err
    msgs = decode(p.stdout)
    assert len(of(msgs, P.Orientation)) == n
    assert of(msgs, P.Status)[-1].dropped_samples == 0


def test_fifo_overflow_says_what_it_cost(trace200):
    # The ICM-42688's overflow fault fills the FIFO with copies of the latest sample: nothing lost, and it says so.
    p = run(["--imu", "sim", "--sim-part", "icm42688", "--trace", trace200, "--port", "-", "--fast",
             "--sim-fault", "overflow@1.0"])
    err = p.stderr.decode()
    assert p.returncode == 0
    assert "IMU FIFO overflow (FIFO reset): no sample lost" in err, err
    assert of(decode(p.stdout), P.Status)[-1].dropped_samples == 0
    # The MPU-9250 loses its FIFO: the line gives the count, the same as STATUS dropped_samples.
    p = run(["--imu", "sim", "--sim-part", "mpu9250", "--trace", trace200, "--port", "-", "--fast",
             "--sim-fault", "overflow@1.0"])
    err = p.stderr.decode()
    st = of(decode(p.stdout), P.Status)[-1]
    assert st.dropped_samples > 0
    assert "IMU FIFO overflow (FIFO reset): %d samples lost" % st.dropped_samples in err, err


# ------------------------------------------------------------------------------------------------ item 8
def _as_nobody():
    if os.geteuid() != 0 or shutil.which("setpriv") is None:
        pytest.skip("needs root and setpriv to run orientd as an unprivileged user")
    return ["setpriv", "--reuid=nobody", "--regid=nogroup", "--clear-groups"]


@pytest.fixture
def world_dir():
    """A directory an unprivileged user can reach (pytest's own tmp dirs are root-only)."""
    import tempfile
    d = Path(tempfile.mkdtemp(prefix="orient-hardening-"))
    os.chmod(d, 0o755)
    yield d
    shutil.rmtree(d, ignore_errors=True)


def test_permission_errors_say_what_to_do(world_dir, trace200):
    pre = _as_nobody()
    tmp = world_dir
    node = tmp / "i2c-node"
    node.write_bytes(b"")
    os.chmod(node, 0o600)
    trace = tmp / "world.csv"
    shutil.copy(trace200, trace)
    os.chmod(trace, 0o644)
    p = subprocess.run([*pre, str(ORIENTD), "--imu", "mpu9250", "--bus", str(node)], capture_output=True, text=True,
                       timeout=30)
    assert p.returncode == 1
    assert "open: Permission denied; %s is for root only here (no i2c group gives access): install " \
           "firmware/linux/60-orientd.rules" % node in p.stderr, p.stderr
    tty = tmp / "tty-node"
    tty.write_bytes(b"")
    shutil.chown(tty, group="dialout")
    os.chmod(tty, 0o660)
    p = subprocess.run([*pre, str(ORIENTD), "--imu", "sim", "--trace", str(trace), "--port", str(tty)],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 1
    assert "belongs to group dialout (mode 0660): add the user that runs orientd to it (sudo usermod -aG dialout" \
        in p.stderr, p.stderr


def test_missing_nodes_say_what_to_do(trace200):
    p = run(["--imu", "mpu9250", "--bus", "/dev/i2c-97"])
    err = p.stderr.decode()
    assert p.returncode == 1
    assert "No such file or directory; no such I2C bus: enable I2C" in err and "modprobe i2c-dev" in err, err
    p = run(["--imu", "sim", "--trace", trace200, "--port", "/dev/ttyNOSUCH9"])
    err = p.stderr.decode()
    assert p.returncode == 1 and "no such port: is the board plugged in?" in err and "/dev/serial/by-id" in err, err


@pytest.mark.skipif(not SHIM.exists(), reason=f"{SHIM} not built")
def test_missing_gpio_chip_says_what_to_do():
    env = shim_env()
    p = subprocess.run([str(ORIENTD), "--imu", "mpu9250", "--bus", "/dev/i2c-7", "--rate", "200", "--port", "-",
                        "--gpio-chip", "gpiochip97", "--gpio-line", "3"], capture_output=True, text=True, timeout=30,
                       env=env, stdin=subprocess.DEVNULL)
    assert p.returncode == 1
    if "data-ready API" in p.stderr or "timer only" in p.stderr or "libgpiod" in p.stderr:
        pytest.skip("built without libgpiod: " + p.stderr.strip())
    assert "gpio gpiochip97: open:" in p.stderr and "no such GPIO chip (gpiodetect lists them)" in p.stderr, p.stderr


@pytest.mark.skipif(not SHIM.exists(), reason=f"{SHIM} not built")
def test_hardware_rate_beyond_part_refused():
    env = shim_env()
    p = subprocess.run([str(ORIENTD), "--imu", "mpu9250", "--bus", "/dev/i2c-7", "--rate", "100000", "--port", "-"],
                       capture_output=True, text=True, timeout=30, env=env, stdin=subprocess.DEVNULL)
    assert p.returncode == 1
    assert "--rate 100000 Hz is beyond the mpu9250's range of output data rates: the nearest it runs at is 1000 Hz" \
        in p.stderr, p.stderr


# ------------------------------------------------------------------------------------------------ item 9
def test_sensor_rate_from_median_interval(tmp):
    """(rows - 1) / span made a 100 Hz trace with one 1-hour gap a 3.9 Hz sensor."""
    t = np.concatenate([np.arange(200) / 100.0, 3600.0 + np.arange(200) / 100.0])
    trace = write_trace(tmp / "gap.csv", t)  # no # rate_hz
    p = run(["--imu", "sim", "--trace", trace, "--port", "-", "--fast", "--count", "150"])
    err = p.stderr.decode()
    assert p.returncode == 0, err
    assert "simulated mpu9250 at 0x68, 100.0 Hz, " in err, err
    msgs = decode(p.stdout)
    ori = of(msgs, P.Orientation)
    assert len(ori) == 150
    assert np.allclose(np.diff([o.t_us for o in ori]), 10000)
    q = np.array([o.q for o in ori])
    assert np.ptp(q[:, 3]) > 0.1  # it turns with the trace, not stuck at identity
    # With jittered times and no metadata the median is robust too.
    rng = np.random.default_rng(1)
    t = np.cumsum(np.full(400, 0.005) + rng.uniform(-5e-4, 5e-4, 400))
    t[200:] += 100.0
    trace = write_trace(tmp / "jitter.csv", t)
    p = run(["--imu", "sim", "--trace", trace, "--port", "-", "--fast", "--count", "5"])
    assert p.returncode == 0 and "200.0 Hz" in p.stderr.decode(), p.stderr
    # # rate_hz is taken where it agrees with the t column (the nominal 285.714 of a BROAD import, not 285.7 Hz)...
    trace = write_trace(tmp / "meta.csv", np.arange(400) * 0.0035, rate_meta=285.714)
    p = run(["--imu", "sim", "--trace", trace, "--port", "-", "--fast", "--count", "5"])
    assert p.returncode == 0 and "(the trace's # rate_hz 285.714 Hz: the part's nearest rate)" in p.stderr.decode()
    # ... and where it does not, the t column wins (it is authoritative), and that is said.
    trace = write_trace(tmp / "meta_wrong.csv", np.arange(400) / 200.0, rate_meta=100)
    p = run(["--imu", "sim", "--trace", trace, "--port", "-", "--fast", "--count", "5"])
    err = p.stderr.decode()
    assert p.returncode == 0 and "at 0x68, 200.0 Hz, " in err, err
    assert "# rate_hz 100 disagrees with its t column (median interval 0.005 s, 200 Hz)" in err, err


def _wait_link(link: Path, proc, timeout=10.0):
    end = time.monotonic() + timeout
    while not os.path.lexists(link):
        if proc.poll() is not None:
            raise AssertionError("orientd exited early: %s" % proc.stderr.read().decode())
        assert time.monotonic() < end, "no %s" % link
        time.sleep(0.01)


def test_second_orientd_does_not_take_the_pty_link(tmp):
    trace = write_trace(tmp / "long.csv", np.arange(6000) / 200.0, rate_meta=200)
    link = tmp / "orient-pty"
    a = subprocess.Popen([str(ORIENTD), "--imu", "sim", "--trace", str(trace), "--port", "pty", "--pty-link",
                          str(link)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _wait_link(link, a)
        target = os.readlink(link)
        b = run(["--imu", "sim", "--trace", trace, "--port", "pty", "--pty-link", link], timeout=30)
        err = b.stderr.decode()
        assert b.returncode == 1, err
        assert "--pty-link %s already points at %s, a pty that is open (another orientd?)" % (link, target) in err
        assert os.readlink(link) == target  # the first one's link is untouched
        fd = os.open(os.path.realpath(link), os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        try:
            data = b""
            end = time.monotonic() + 10
            while len(of(decode(data), P.Orientation)) < 3 and time.monotonic() < end:
                r, _, _ = select.select([fd], [], [], 0.1)
                if r:
                    data += os.read(fd, 65536)
            assert len(of(decode(data), P.Orientation)) >= 3  # and it still streams there
        finally:
            os.close(fd)
    finally:
        a.send_signal(signal.SIGTERM)
        assert a.wait(timeout=10) == 0
    assert not os.path.lexists(link)  # the first one removed its own link
    # A stale link (its pty is gone) is replaced.
    os.symlink("/dev/pts/99999", link)
    p = run(["--imu", "sim", "--trace", trace, "--port", "pty", "--pty-link", link, "--fast", "--count", "2"])
    assert p.returncode == 0, p.stderr.decode()
    assert not os.path.lexists(link)


# ------------------------------------------------------------------------------------------------ item 10
def test_config_bom_and_trailing_comments(tmp, trace200):
    odd = tmp / "run#3.csv"  # a '#' inside a value is not a comment
    shutil.copy(trace200, odd)
    cfg = tmp / "bom.conf"
    cfg.write_bytes(b"\xef\xbb\xbfimu = sim   # the simulated part\n"
                    + ("trace = %s\n" % odd).encode()
                    + b"fast = yes\t# no pacing\nport = -\nout-rate = 50 # Hz\n# a comment line\n"
                    + b"content = euler,bias #\ncount = 4\n")
    p = run(["--config", cfg])
    err = p.stderr.decode()
    assert p.returncode == 0, err
    ori = of(decode(p.stdout), P.Orientation)
    assert len(ori) == 4 and {o.content for o in ori} == {3}
    assert np.all(np.diff([o.t_us for o in ori]) == 20000)
    cfg.write_bytes(b"\xef\xbb\xbfrate = fast # no\n")
    p = run(["--config", cfg])
    assert p.returncode == 2 and "%s:1: rate: 'fast' is not a non-negative number" % cfg in p.stderr.decode()


def test_systemd_ci_script():
    if shutil.which("systemd-analyze") is None or shutil.which("systemd-sysusers") is None:
        pytest.skip("systemd-analyze / systemd-sysusers not installed (apt-get install systemd)")
    p = subprocess.run(["bash", str(ROOT / "scripts" / "ci" / "systemd.sh")], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "exposure" in p.stdout and "udev syntax ok" in p.stdout
