# SPDX-License-Identifier: MIT
"""orientd's real-hardware path end to end: `orientd --imu PART --bus /dev/i2c-7` with no GPIO line (timer-paced
data-ready), through tests/shim/liborient_i2c_shim.so, an LD_PRELOAD library that emulates the i2c-dev adapter
/dev/i2c-7 over a register-level simulated IMU sampling in real time (see tests/shim/i2c_shim.c).

Exercised: firmware/linux/i2c.c (I2C_RDWR; the SMBus fallback, forced with --smbus and on SMBus-only adapters),
gpio.c's timer fallback, run_hw in orientd.c, the MPU-9250, LSM6DSO and ICM-42688-P drivers with their
magnetometers, frames on a pty read with orient.protocol. The shim serves a tilted board turning at 30 deg/s about
the vertical, with part clocks a little fast or slow. Checked: the part's rate, a continuous seq, CLOCK_MONOTONIC
timestamps (against time.monotonic()), inclination (6d: and the turn rate; 9d: the whole orientation), STATUS
counters (no phantom sample losses); a device that stops answering (a clear, rate-limited error line, no hang,
STATUS goes on, the stream resumes when it answers again, the loss counted); SIGTERM exits 0; no device at the
address and a bad shim setting give clear errors. Build dir: $ORIENT_BUILD_DIR (default <repo>/build); under an
ASan build the sanitizer runtime is preloaded first.
"""
import os
import re
import select
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from orient import protocol as P
from orient import rotation as R

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ORIENT_BUILD_DIR", ROOT / "build"))
ORIENTD = BUILD / "orientd"
SHIM = BUILD / "tests" / "shim" / "liborient_i2c_shim.so"
DEV = "/dev/i2c-7"
RATE = 200
RPY_DEG = (20.0, -10.0, 30.0)  # the attitude the shim starts from (ORIENT_SHIM_RPY)
YAW_RATE = 30.0  # deg/s about the world vertical (ORIENT_SHIM_YAW_RATE): gyro and magnetometer see it

pytestmark = pytest.mark.skipif(not (ORIENTD.exists() and SHIM.exists()),
                                reason=f"{ORIENTD} or {SHIM} not built (native Linux build with ORIENT_BUILD_TESTS)")


def _preload() -> str:
    """The LD_PRELOAD value: under an ASan build the sanitizer runtime must come first in the library list."""
    libs = [str(SHIM)]
    r = subprocess.run(["ldd", str(ORIENTD)], capture_output=True, text=True)
    m = re.search(r"(\S*libasan\.so\S*) => (\S+)", r.stdout)
    if m:
        libs.insert(0, m.group(2))
    return ":".join(libs)


def run_orientd(tmp: Path, name: str, args, env_extra, seconds: float, mode: str = "6d"):
    """Start orientd on the emulated adapter, read its pty for `seconds`, SIGTERM it. Returns
    (rc, stderr, [(receive time.monotonic(), bytes)], t_start, wall seconds the SIGTERM took)."""
    link = tmp / name
    env = dict(os.environ, LD_PRELOAD=_preload(), ORIENT_SHIM_DEV=DEV, ORIENT_SHIM_LOG="1",
               ORIENT_SHIM_RPY=",".join(map(str, RPY_DEG)), ORIENT_SHIM_YAW_RATE=str(YAW_RATE), **env_extra)
    t_start = time.monotonic()
    p = subprocess.Popen([str(ORIENTD), "--bus", DEV, "--rate", str(RATE), "--port", "pty", "--pty-link", str(link),
                          "--mode", mode, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    chunks = []
    try:
        end = time.monotonic() + 10
        while not os.path.lexists(link):
            if p.poll() is not None:
                raise AssertionError("orientd exited early (rc %s): %s" % (p.returncode, p.stderr.read().decode()))
            assert time.monotonic() < end, "no pty link after 10 s"
            time.sleep(0.01)
        fd = os.open(os.path.realpath(link), os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        try:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                r, _, _ = select.select([fd], [], [], 0.05)
                if r:
                    try:
                        chunk = os.read(fd, 65536)
                    except (BlockingIOError, InterruptedError):
                        continue
                    chunks.append((time.monotonic(), chunk))
                assert p.poll() is None, "orientd exited during the run: %s" % p.stderr.read().decode()
            t_term = time.monotonic()
            p.send_signal(signal.SIGTERM)
            rc = p.wait(10)
            t_exit = time.monotonic() - t_term
        finally:
            os.close(fd)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    err = p.stderr.read().decode()
    assert not os.path.lexists(link), "the pty link must be removed at exit"
    return rc, err, chunks, t_start, t_exit


def decode(chunks):
    """Messages with their receive times (the time the chunk that completed the frame arrived)."""
    dec = P.Decoder()
    out = []
    for t_rx, chunk in chunks:
        out += [(t_rx, m) for m in dec.feed(chunk)]
    return dec, out


def shim_counts(err: str) -> dict:
    m = re.search(r"i2c_shim: \S+ closed: rdwr=(\d+) smbus=(\d+) failed=(\d+) samples=(\d+)", err)
    assert m, "the shim's close line is missing (orientd did not close the adapter?):\n" + err
    return dict(zip(("rdwr", "smbus", "failed", "samples"), map(int, m.groups())))


def shim_t0(err: str) -> float:
    m = re.search(r"i2c_shim: .* t0=([0-9.]+) s CLOCK_MONOTONIC", err)
    assert m, "the shim's open line is missing:\n" + err
    return float(m.group(1))


def truth(t):
    """The shim's attitude at CLOCK_MONOTONIC-since-open t: Rz(YAW_RATE t) * RPY_DEG."""
    q0 = R.quat_from_rpy(np.radians(np.array(RPY_DEG)))
    ang = np.radians(YAW_RATE) * np.asarray(t)
    qz = np.stack([np.cos(ang / 2), 0 * ang, 0 * ang, np.sin(ang / 2)], axis=-1)
    return R.quat_mul(qz, q0)


def inclination_err_deg(q, qt):
    up = np.array([0.0, 0.0, 1.0])
    a = R.quat_rotate(R.quat_conj(np.asarray(q)), up)
    b = R.quat_rotate(R.quat_conj(np.asarray(qt)), up)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


# SIGTERM: orientd waits at most CLOSE_FLUSH_MS (1 s) for queued frames, then exits. The bound only tells a bounded
# shutdown from a hang (waiting for a reader that never comes): how fast a loaded machine exits is not checked.
EXIT_BOUND_S = 5.0


def check_healthy(rc, err, chunks, t_start, t_exit, seconds, expect_part, mode="6d", ppm=0.0):
    assert rc == 0, err
    assert t_exit < EXIT_BOUND_S, "SIGTERM took %.2f s" % t_exit
    assert "signal received, shutting down" in err
    assert "IMU read failed" not in err and "error" not in err.lower(), err
    assert f"{expect_part} at 0x" in err and "data-ready timer" in err, err
    dec, msgs = decode(chunks)
    c = dec.counters
    assert c.rejected == 0 and c.garbage_bytes == 0 and c.dropped_frames == 0 and c.duplicates == 0, c.as_dict()
    seqs = np.array([m.seq for _, m in msgs])
    assert seqs[0] == 0 and np.all(np.diff(seqs) % 65536 == 1), "seq not continuous"
    texts = [m.text for _, m in msgs if isinstance(m, P.Text)]
    assert any("CLOCK_MONOTONIC_us = timestamp_us + 0" in t for t in texts), texts
    # The part runs at the ODR of its grid nearest --rate (LSM6DSO: 208 Hz); orientd says which in its first line.
    m = re.search(r"at 0x[0-9a-f]{2}, ([0-9.]+) Hz", texts[0])
    assert m, texts[0]
    rate = float(m.group(1))
    assert abs(rate - RATE) < 0.05 * RATE, rate
    true_rate = rate * (1 + ppm * 1e-6)  # what the part really delivers: every sample must come out
    ori = [(t_rx, m) for t_rx, m in msgs if isinstance(m, P.Orientation)]
    t_rx = np.array([t for t, _ in ori])
    t_us = np.array([m.t_us for _, m in ori], dtype=np.int64)
    # Rate: frames per second of stream (the slope of timestamp against frame number, one frame a sample: a lost
    # sample leaves a step in it), and the timer-tick spacing of their timestamps. A fit, not (n - 1) / span: the
    # first and the last timestamp alone move by a tick whenever a busy machine serves that tick late.
    dt = np.diff(t_us)
    assert np.all(dt > 0), "timestamps not increasing"
    span = (t_us[-1] - t_us[0]) * 1e-6
    assert span > seconds - 1.5
    fit_rate = 1e6 / np.polyfit(np.arange(len(t_us)), t_us - t_us[0], 1)[0]
    assert abs(fit_rate - true_rate) < 0.003 * true_rate, (fit_rate, (len(ori) - 1) / span, true_rate)
    assert abs(np.median(dt) - 1e6 / rate) <= 50, np.median(dt)
    # CLOCK_MONOTONIC: each frame is stamped after orientd started and before it was received, and not long before
    # (another clock or an offset would be off by far more than 0.1 s for every frame; how late most frames arrive is
    # the machine's load, not checked: the promptest one is).
    ts = t_us * 1e-6
    assert ts[0] > t_start and np.all(ts <= t_rx + 1e-3), "timestamps not on CLOCK_MONOTONIC"
    assert np.min(t_rx - ts) < 0.1, "every frame arrives at least %.3f s after its timestamp" % np.min(t_rx - ts)
    # Orientation: the attitude the shim serves, after a second to converge. A frame is stamped at the timer tick
    # that read its sample, at most a period or so after the part took it (0.3 deg at 30 deg/s).
    q = np.array([m.q for _, m in ori])
    late = ts > ts[0] + 1.0
    qt = truth(ts[late] - shim_t0(err))
    e = inclination_err_deg(q[late], qt)
    assert np.max(e) < 1.0, "inclination error up to %.2f deg" % np.max(e)
    if mode == "9d":
        # The magnetometer (behind the MPU-9250's bypass / the LIS3MDL) references the heading too.
        full = np.degrees(R.quat_angle_between(q[late], qt))
        assert np.max(full) < 1.5, "orientation error up to %.2f deg" % np.max(full)
    else:
        # 6d: heading is not referenced, but it must turn with the gyro at the rate served.
        yaw = np.unwrap(R.quat_to_rpy(q[late])[:, 2])
        rate_deg = np.degrees(np.polyfit(ts[late], yaw, 1)[0])
        assert abs(rate_deg - YAW_RATE) < 0.5, "heading turns at %.2f deg/s, served %.1f" % (rate_deg, YAW_RATE)
    st = [m for _, m in msgs if isinstance(m, P.Status)]
    assert st, "no STATUS frame"
    last = st[-1]
    assert last.bus_errors == 0 and last.mode == {"6d": 1, "9d": 2}[mode] and last.streaming == 1
    assert abs(last.sample_rate_hz - true_rate) < 0.01 * true_rate, last
    # STATUS goes out periodically (not at a SIGTERM): its sample count is the frames up to its time (1 frame a sample).
    upto = int(np.sum(t_us <= last.t_us))
    assert abs(last.samples - upto) <= 2, (last.samples, upto)
    # Nothing is lost here. The timer is not locked to the part's clock (ORIENT_SHIM_PPM, or a late tick on a busy
    # machine), so some ticks find no new sample: those holes in the tick-stamped timeline are not losses. Ticks
    # served late on a busy machine (counted as missed interrupts) can still leave such a hole each; on an idle
    # machine (no missed interrupt) at most one.
    assert last.dropped_samples <= 1 + last.missed_interrupts, last
    # Timer overruns (a tick that came while the last was still being handled) only on a busy machine: how many is
    # the load (a few % of the ticks with a loaded CI machine); every tick counted as one would be a bug.
    assert last.missed_interrupts < 0.5 * last.samples, last
    assert last.tx_dropped_frames == 0, last
    return shim_counts(err)


@pytest.fixture(scope="module")
def tmp(tmp_path_factory):
    return tmp_path_factory.mktemp("orientd_hw")


def test_mpu9250_i2c_rdwr_9d(tmp):
    res = run_orientd(tmp, "pty_mpu", ["--imu", "mpu9250", "--addr", "0x68"], {}, 3.0, mode="9d")
    n = check_healthy(*res, 3.0, "mpu9250", mode="9d")
    assert n["rdwr"] > 100 and n["smbus"] == 0 and n["failed"] == 0, n


def test_lsm6dso_i2c_rdwr_9d(tmp):
    res = run_orientd(tmp, "pty_lsm", ["--imu", "lsm6dso", "--addr", "0x6a"], {"ORIENT_SHIM_BOARD": "lsm6dso"}, 2.5,
                      mode="9d")
    n = check_healthy(*res, 2.5, "lsm6dso", mode="9d")
    assert n["rdwr"] > 100 and n["smbus"] == 0 and n["failed"] == 0, n


def test_icm42688_i2c_rdwr_fast_part(tmp):
    """The ICM-42688-P's FIFO records carry its own timestamps (orientd's other timestamping branch); 1 % fast, so
    some ticks read two samples, and the older one must not be taken for a repeated record."""
    res = run_orientd(tmp, "pty_icm", ["--imu", "icm42688", "--addr", "0x68"],
                      {"ORIENT_SHIM_BOARD": "icm42688", "ORIENT_SHIM_PPM": "10000"}, 2.5)
    n = check_healthy(*res, 2.5, "icm42688", ppm=10000)
    assert n["rdwr"] > 100 and n["smbus"] == 0 and n["failed"] == 0, n


def test_smbus_forced_slow_part(tmp):
    """--smbus on a full adapter: byte-data and I2C-block transfers only, FIFO bursts of at most 32 bytes. The part's
    clock runs 0.5 % slow (in the MPU-9250's +-1 %), so one timer tick in 200 finds no sample: not a loss."""
    res = run_orientd(tmp, "pty_smb", ["--imu", "mpu9250", "--addr", "0x68", "--smbus"], {"ORIENT_SHIM_PPM": "-5000"},
                      2.5)
    n = check_healthy(*res, 2.5, "mpu9250", ppm=-5000)
    assert n["rdwr"] == 0 and n["smbus"] > 100 and n["failed"] == 0, n


def test_lsm6dso_smbus_only_adapter_fast_part(tmp):
    """An adapter without I2C_FUNC_I2C: i2c.c falls back to SMBus by itself. The part runs 0.5 % fast."""
    res = run_orientd(tmp, "pty_lsm_smb", ["--imu", "lsm6dso", "--addr", "0x6a"],
                      {"ORIENT_SHIM_BOARD": "lsm6dso", "ORIENT_SHIM_FUNCS": "smbus", "ORIENT_SHIM_PPM": "5000"}, 2.5)
    n = check_healthy(*res, 2.5, "lsm6dso", ppm=5000)
    assert n["rdwr"] == 0 and n["smbus"] > 100 and n["failed"] == 0, n


def test_device_stops_answering(tmp):
    """NACKs from 1.0 s to 2.5 s: a clear error line (at most one a second), STATUS keeps coming with the bus
    errors counted, no frames from the dead device, the stream resumes when it answers, SIGTERM exits 0."""
    res = run_orientd(tmp, "pty_nack", ["--imu", "mpu9250", "--addr", "0x68", "--status-period", "250"],
                      {"ORIENT_SHIM_FAULT": "nack@1.0,clear@2.5"}, 4.0)
    rc, err, chunks, t_start, t_exit = res
    assert rc == 0, err
    assert t_exit < EXIT_BOUND_S, "SIGTERM took %.2f s" % t_exit
    fails = [ln for ln in err.splitlines() if "IMU read failed" in ln]
    assert fails, "no error line for a device that stopped answering:\n" + err
    assert re.search(r"i2c /dev/i2c-7 addr 0x68 reg 0x[0-9a-f]{2}: read: Remote I/O error", fails[0]), fails[0]
    assert len(fails) <= 3, "error lines not rate-limited: %d" % len(fails)
    dec, msgs = decode(chunks)
    c = dec.counters
    assert c.rejected == 0 and c.garbage_bytes == 0 and c.dropped_frames == 0, c.as_dict()
    ori = [m for _, m in msgs if isinstance(m, P.Orientation)]
    ts = np.array([m.t_us for m in ori]) * 1e-6
    assert np.all(np.diff(ts) > 0)
    # Find the outage in the orientation stream: one gap of about the fault's 1.5 s (retries make reads slower
    # but every tick still ends: no hang), frames before and after it.
    gaps = np.diff(ts)
    k = int(np.argmax(gaps))
    assert 1.2 < gaps[k] < 2.0, "outage %.2f s" % gaps[k]
    assert k > RATE * 0.5 and len(ts) - k > RATE * 0.8, (k, len(ts))
    st = [m for _, m in msgs if isinstance(m, P.Status)]
    during = [s for s in st if ts[k] + 0.2 < s.t < ts[k + 1] - 0.2]
    assert len(during) >= 3, "STATUS stopped during the outage (the loop hung?)"
    assert during[-1].bus_errors > during[0].bus_errors > 0, [s.bus_errors for s in during]
    assert st[-1].bus_errors >= during[-1].bus_errors and st[-1].streaming == 1
    # The samples the outage cost are counted from the hole in the sample timeline (the FIFO overflowed meanwhile).
    lost = int(round(gaps[k] * RATE)) - 1
    assert abs(st[-1].dropped_samples - lost) <= 3, (st[-1].dropped_samples, lost)
    n = shim_counts(err)
    assert n["failed"] > 0


def test_device_never_answers_again(tmp):
    """A device dead from 0.8 s on: orientd keeps running (bounded retries, one error line a second, STATUS with the
    bus errors counted) and a SIGTERM while every read fails still exits 0 promptly."""
    rc, err, chunks, t_start, t_exit = run_orientd(
        tmp, "pty_dead", ["--imu", "lsm6dso", "--addr", "0x6a", "--smbus", "--status-period", "200"],
        {"ORIENT_SHIM_BOARD": "lsm6dso", "ORIENT_SHIM_FAULT": "nack@0.8"}, 2.5)
    assert rc == 0, err
    assert t_exit < EXIT_BOUND_S, "SIGTERM took %.2f s" % t_exit
    fails = [ln for ln in err.splitlines() if "IMU read failed" in ln]
    assert 1 <= len(fails) <= 3, fails
    assert re.search(r"i2c /dev/i2c-7 addr 0x6a reg 0x[0-9a-f]{2}: read: Remote I/O error", fails[0]), fails[0]
    dec, msgs = decode(chunks)
    ori = [m for _, m in msgs if isinstance(m, P.Orientation)]
    st = [m for _, m in msgs if isinstance(m, P.Status)]
    assert ori and st
    after = [s for s in st if s.t > ori[-1].t + 0.3]
    assert len(after) >= 3, "STATUS stopped once the device died (the loop hung?)"
    assert after[-1].bus_errors > after[0].bus_errors > 0
    assert after[-1].samples == after[0].samples, "samples counted from a dead device"
    n = shim_counts(err)
    assert n["rdwr"] == 0 and n["failed"] > 0, n


def test_no_device_at_address(tmp):
    """Nothing at the address asked for: a clear error naming the bus, address and register, exit status 1."""
    env = dict(os.environ, LD_PRELOAD=_preload(), ORIENT_SHIM_DEV=DEV, ORIENT_SHIM_BOARD="mpu9250")
    r = subprocess.run([str(ORIENTD), "--imu", "lsm6dso", "--bus", DEV, "--addr", "0x6a", "--port", "pty",
                        "--pty-link", str(tmp / "pty_none")], capture_output=True, text=True, env=env, timeout=10)
    assert r.returncode == 1, r.stderr
    assert re.search(r"lsm6dso at 0x6a: .*i2c /dev/i2c-7 addr 0x6a reg 0x0f: read: Remote I/O error", r.stderr), r.stderr
    assert not os.path.lexists(tmp / "pty_none")


def test_bad_shim_setting_is_reported(tmp):
    """The shim's own bad input: a clear line naming the variable, and the open fails (orientd exits 1)."""
    env = dict(os.environ, LD_PRELOAD=_preload(), ORIENT_SHIM_DEV=DEV, ORIENT_SHIM_FAULT="nack@soon")
    r = subprocess.run([str(ORIENTD), "--imu", "mpu9250", "--bus", DEV, "--port", "pty", "--pty-link",
                        str(tmp / "pty_bad")], capture_output=True, text=True, env=env, timeout=10)
    assert r.returncode == 1, r.stderr
    assert "ORIENT_SHIM_FAULT='nack@soon'" in r.stderr and "i2c /dev/i2c-7: open: Invalid argument" in r.stderr, r.stderr
