# SPDX-License-Identifier: MIT
"""``orient probe`` and ``orient record`` against the register-level simulated bus (orient.fakebus)."""
from __future__ import annotations

import errno
import math

import numpy as np
import pytest

from orient import fakebus as F
from orient.cli import main
from orient.probe import scan
from orient.record import RecordError, record
from orient.trace import Trace, read_trace, write_trace


def test_fakebus_behaves_like_smbus():
    bus = F.FakeBus()
    bus.add_mpu9250(0x68)
    with bus as b:
        assert b.read_byte_data(0x68, 0x75) == 0x71
        with pytest.raises(OSError) as e:
            b.read_byte_data(0x42, 0x00)
        assert e.value.errno == errno.ENXIO
        with pytest.raises(OSError):
            b.read_byte(0x0C)  # the AK8963 hides until the bypass is on
        b.write_byte_data(0x68, 0x37, 0x02)
        assert b.read_byte_data(0x0C, 0x00) == 0x48
        with pytest.raises(ValueError):
            b.read_i2c_block_data(0x68, 0x3B, 33)
        b.write_i2c_block_data(0x68, 0x19, [4, 1])
        assert b.read_i2c_block_data(0x68, 0x19, 2) == [4, 1]
        assert b.read_word_data(0x68, 0x19) == 0x0104
    assert bus.closed
    with pytest.raises(OSError):
        bus.read_byte(0x68)


def test_probe_identifies_parts(capsys):
    bus = F.FakeBus()
    bus.add_mpu9250(0x69)
    bus.add_lsm6dso(0x6B)
    bus.add_mpu9250(0x68, who_am_i=0x68)  # an MPU-6050 at 0x68
    found = {a: p for a, p, _, _ in scan(bus)}
    # add_mpu9250 keeps the last MPU as the bypass owner: the 6050 has no AK8963
    assert found == {0x68: "MPU-6050", 0x69: "MPU-9250", 0x6B: "LSM6DSO"}
    unknown = F.FakeBus()
    dev = unknown.add(0x68, F.Device(unknown))
    dev.regs[0x75] = 0x12
    ((addr, part, _, how),) = scan(unknown)
    assert addr == 0x68 and part is None and "0x75 = 0x12" in how
    assert main(["probe", "--bus", "fake"]) == 0
    out = capsys.readouterr().out
    assert "0x68  MPU-9250" in out and "0x6a  LSM6DSO" in out and "AK8963" in out
    assert main(["probe", "--bus", "fake", "--bypass"]) == 0
    assert "0x0c  AK8963" in capsys.readouterr().out
    assert main(["probe", "--bus", "fake:"]) == 0  # plain default set
    from orient.probe import run_probe

    assert run_probe(F.FakeBus(), "empty") == 1
    assert "no device answered" in capsys.readouterr().err


def _source_trace(n=2000, rate=1000.0):
    k = np.arange(n)
    t = k / rate
    gyr = np.stack([0.5 * np.sin(k / 50), 0.001 * k % 3.0 - 1.5, np.full(n, -0.25)], axis=1)
    acc = np.stack([np.full(n, 0.5), -2.0 * np.cos(k / 70), np.full(n, 9.7)], axis=1)
    mag = np.stack([20 + 5 * np.sin(k / 300), np.full(n, 3.0), np.full(n, -42.0)], axis=1)
    return Trace(t, gyr, acc, mag, None, None, {"source": "test"})


def _match_rows(rec_vals, src_vals, tol):
    """Index of the source row each recorded row came from (recorded rows are consecutive source rows)."""
    errs = [np.abs(src_vals[k:k + len(rec_vals)] - rec_vals).max() for k in range(len(src_vals) - len(rec_vals))]
    k0 = int(np.argmin(errs))
    assert errs[k0] <= tol, errs[k0]
    return k0


@pytest.mark.parametrize("rate", [100.0, 200.0])
def test_record_mpu9250_matches_source(rate):
    src = _source_trace()
    bus = F.FakeBus()
    bus.add_mpu9250(0x68, F.Source(src))
    tr = record(bus, "mpu9250", rate=rate, count=150, clock=bus.clock, sleep=bus.sleep)
    assert len(tr) == 150 and float(tr.meta["rate_hz"]) == rate
    dt = np.diff(tr.t)
    assert np.median(dt) == pytest.approx(1 / rate, rel=0.05) and (dt > 0).all()
    # The fake serves source row k at MPU sample k (at the configured rate, so the recorded rows are consecutive).
    lsb_g = math.radians(1 / 16.4)  # +-2000 deg/s
    lsb_a = 9.80665 / 2048          # +-16 g
    k0 = _match_rows(tr.gyr, src.gyr, lsb_g)
    assert np.abs(tr.acc - src.acc[k0:k0 + 150]).max() <= lsb_a
    # Magnetometer at 100 Hz: at most one new value per 10 ms (fewer where polling jitter straddles the
    # magnetometer's own sample instants at an equal rate), each within the AK8963's LSB of the source.
    have = np.isfinite(tr.mag).all(axis=1)
    expect = 150 * 100 / rate
    assert 0.6 * expect <= have.sum() <= expect + 2
    m = tr.mag[have]
    assert np.all(np.abs(m[:, 1] - 3.0) < 0.2) and np.all(np.abs(m[:, 2] + 42.0) < 0.2)


def test_record_lsm6dso_and_cli(tmp_path, capsys):
    src = _source_trace()
    bus = F.FakeBus()
    bus.add_lsm6dso(0x6A, F.Source(src))
    tr = record(bus, "lsm6dso", rate=200.0, count=100, gyro_dps=500, acc_g=4, clock=bus.clock, sleep=bus.sleep)
    assert float(tr.meta["rate_hz"]) == 208.0 and tr.mag is None
    k0 = _match_rows(tr.gyr, src.gyr, math.radians(17.5e-3))
    assert np.abs(tr.acc - src.acc[k0:k0 + 100]).max() <= 0.122e-3 * 9.80665
    # Through the CLI: a fake bus serving a trace file, written as a valid trace.
    trace_in = tmp_path / "src.csv"
    write_trace(str(trace_in), src)
    out = tmp_path / "rec.csv"
    assert main(["record", "--bus", f"fake:mpu9250={trace_in}", "--imu", "mpu9250", "-o", str(out),
                 "--rate", "100", "--count", "50"]) == 0
    rec = read_trace(str(out))
    assert len(rec) == 50 and rec.meta["rate_hz"] == "100" and rec.mag is not None
    _match_rows(rec.gyr, src.gyr, math.radians(1 / 16.4))


def test_record_errors_are_clear(capsys, tmp_path):
    bus = F.FakeBus()
    bus.add_lsm6dso(0x6A)
    with pytest.raises(RecordError, match="WHO_AM_I"):
        record(bus, "mpu9250", addr=0x6A, count=1, clock=bus.clock, sleep=bus.sleep)
    with pytest.raises(RecordError, match="does not answer|bus transfer failed"):
        record(F.FakeBus(), "mpu6500", count=1, clock=bus.clock, sleep=bus.sleep)
    with pytest.raises(RecordError, match="unknown part"):
        record(bus, "bmi088", count=1)
    with pytest.raises(RecordError, match="ranges"):
        record(bus, "lsm6dso", gyro_dps=300, count=1)
    # A sensor that never signals data-ready: a timeout, not a hang.
    stuck = F.FakeBus()
    mpu = stuck.add_mpu9250(0x68, who_am_i=0x70)
    mpu.read = lambda reg, _r=mpu.read: 0 if reg == 0x3A else _r(reg)
    with pytest.raises(RecordError, match="no data-ready"):
        record(stuck, "mpu6500", count=5, clock=stuck.clock, sleep=stuck.sleep)
    assert main(["record", "--bus", "fake:lsm6dso", "--imu", "mpu6050", "-o", str(tmp_path / "x.csv"),
                 "--count", "2"]) == 1
    assert "no device acknowledges at 0x68" in capsys.readouterr().err
    # the output is checked before the bus is touched: no directory, no overwrite without --force
    assert main(["record", "--bus", "fake:mpu9250", "--imu", "mpu9250", "-o", "/nonexistent/x.csv",
                 "--count", "2"]) == 1
    assert "does not exist" in capsys.readouterr().err
    assert main(["record", "--bus", "fake:mpu9250", "--imu", "mpu9250", "-o", str(tmp_path), "--count", "2"]) == 1
    assert "is a directory" in capsys.readouterr().err
    old = tmp_path / "old.csv"
    old.write_text("keep me\n")
    assert main(["record", "--bus", "fake:mpu9250", "--imu", "mpu9250", "-o", str(old), "--count", "2"]) == 1
    assert "--force" in capsys.readouterr().err and old.read_text() == "keep me\n"
    assert main(["record", "--bus", "fake:mpu9250", "--imu", "mpu9250", "-o", str(old), "--count", "2",
                 "--force"]) == 0
    assert len(read_trace(str(old))) == 2


def test_record_icm42688_and_probe():
    src = _source_trace()
    bus = F.FakeBus()
    bus.add_icm42688(0x68, F.Source(src))
    assert {a: p for a, p, _, _ in scan(bus)} == {0x68: "ICM-42688-P"}
    tr = record(bus, "icm42688", rate=200.0, count=100, gyro_dps=1000, acc_g=8, clock=bus.clock, sleep=bus.sleep)
    assert float(tr.meta["rate_hz"]) == 200.0 and tr.mag is None
    assert np.median(np.diff(tr.t)) == pytest.approx(0.005, rel=0.05)
    k0 = _match_rows(tr.gyr, src.gyr, math.radians(1 / 32.8))
    assert np.abs(tr.acc - src.acc[k0:k0 + 100]).max() <= 9.80665 / 4096
    mpu_bus = F.FakeBus()
    mpu_bus.add_mpu9250(0x68)
    with pytest.raises(RecordError, match="expected 0x47"):
        record(mpu_bus, "icm42688", count=1, clock=mpu_bus.clock, sleep=mpu_bus.sleep)
