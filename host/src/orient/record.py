# SPDX-License-Identifier: MIT
"""``orient record``: raw samples straight from an I2C IMU (smbus2, no firmware) into a trace file.

Supported parts and what is configured (register values from the datasheets named in orient.fakebus/probe):
- MPU-6050 / MPU-6500 / MPU-9250 (0x68): H_RESET, PLL clock (PWR_MGMT_1 0x6B), DLPF (CONFIG 0x1A; bandwidth
  below half the rate), SMPLRT_DIV (0x19; rate = 1 kHz / (1 + div)), GYRO_CONFIG 0x1B / ACCEL_CONFIG 0x1C full scale,
  RAW_RDY_EN (INT_ENABLE 0x38); data-ready is polled in INT_STATUS (0x3A bit 0) and the 14 bytes from
  ACCEL_XOUT_H (0x3B, big-endian) are read in one burst. MPU-9250: the AK8963 through the I2C bypass
  (INT_PIN_CFG 0x37 bit 1): fuse-ROM sensitivity adjustment (ASA, 0x10-0x12), 16-bit continuous mode 2 at 100 Hz
  (CNTL1 0x0A = 0x16), ST1 DRDY, HXL..HZH little-endian, ST2 read to end each sample (HOFL = overflow -> no value),
  axes turned into the accelerometer's frame (x_a = y_m, y_a = x_m, z_a = -z_m, PS-MPU-9250A-01 axis figure).
- ICM-42688-P (0x68): SOFT_RESET_CONFIG (DEVICE_CONFIG 0x11), FS_SEL and ODR in GYRO_CONFIG0 0x4F /
  ACCEL_CONFIG0 0x50, low-noise mode in PWR_MGMT0 0x4E, DATA_RDY_INT polled in INT_STATUS 0x2D bit 3, 12 bytes
  from ACCEL_DATA_X1 0x1F (big-endian accelerometer then gyro). The sensor's own timestamps (FIFO) are not used.
- LSM6DSO (0x6A): SW_RESET, BDU + IF_INC (CTRL3_C 0x12), ODR and full scale in CTRL1_XL 0x10 / CTRL2_G 0x11,
  GDA polled in STATUS_REG 0x1E, 12 bytes from OUTX_L_G 0x22 (little-endian gyro then accelerometer).

Units in the trace: rad/s, m/s^2 (g = 9.80665 m/s^2, the datasheets' g), uT; the sensor's own axes are the body
frame. ``t`` is the host clock when data-ready was seen (relative to the first sample), so it carries the polling
jitter; the nominal rate goes into ``# rate_hz``.
"""
from __future__ import annotations

import math
import sys
import time
from typing import Callable, List, Optional

import numpy as np

G = 9.80665

PARTS = {"mpu6050": 0x68, "mpu6500": 0x70, "mpu9250": 0x71, "lsm6dso": 0x6C, "icm42688": 0x47}
GYRO_RANGES_DPS = (250, 500, 1000, 2000)
ACC_RANGES_G = (2, 4, 8, 16)
LSM_ODR_HZ = (12.5, 26, 52, 104, 208, 416, 833, 1660, 3330, 6660)  # CTRL1_XL / CTRL2_G ODR codes 1..10
MPU_DLPF_BW = {1: 184, 2: 92, 3: 41, 4: 20, 5: 10, 6: 5}  # DLPF_CFG -> gyro bandwidth (Hz), RM register 26


class RecordError(Exception):
    """Recording failed; ``partial`` holds the trace of the samples read before the failure (or None)."""

    def __init__(self, msg: str, partial=None):
        super().__init__(msg)
        self.partial = partial


def _s16(hi: int, lo: int) -> int:
    v = (hi << 8) | lo
    return v - 65536 if v & 0x8000 else v


class _Mpu:
    def __init__(self, bus, addr, who, rate, gyro_dps, acc_g, sleep):
        self.bus, self.addr, self.sleep = bus, addr, sleep
        got = bus.read_byte_data(addr, 0x75)
        if got != who:
            raise RecordError(f"0x{addr:02x}: WHO_AM_I (0x75) reads 0x{got:02x}, expected 0x{who:02x}")
        bus.write_byte_data(addr, 0x6B, 0x80)  # H_RESET
        sleep(0.1)
        bus.write_byte_data(addr, 0x6B, 0x01)  # wake, PLL clock
        sleep(0.01)
        div = int(round(1000.0 / rate)) - 1
        if not 0 <= div <= 255:
            raise RecordError(f"rate {rate:g} Hz out of range for the MPU (3.9 .. 1000 Hz)")
        self.rate = 1000.0 / (1 + div)
        dlpf = next((k for k, bw in sorted(MPU_DLPF_BW.items()) if bw < self.rate / 2), 6)
        bus.write_byte_data(addr, 0x1A, dlpf)
        bus.write_byte_data(addr, 0x19, div)
        fs_g = GYRO_RANGES_DPS.index(gyro_dps)
        fs_a = ACC_RANGES_G.index(acc_g)
        bus.write_byte_data(addr, 0x1B, fs_g << 3)
        bus.write_byte_data(addr, 0x1C, fs_a << 3)
        if who != 0x68:
            bus.write_byte_data(addr, 0x1D, dlpf)  # ACCEL_CONFIG2 A_DLPFCFG (MPU-6500/9250)
        bus.write_byte_data(addr, 0x38, 0x01)  # RAW_RDY_EN
        self.g_scale = math.radians(1.0) / (131.0 / (1 << fs_g))  # rad/s per LSB
        self.a_scale = G / (16384.0 / (1 << fs_a))                # m/s^2 per LSB
        self.mag = None
        if who == 0x71:
            self.mag = _Ak8963(bus, addr, sleep)

    def ready(self) -> bool:
        return bool(self.bus.read_byte_data(self.addr, 0x3A) & 0x01)

    def read(self):
        b = self.bus.read_i2c_block_data(self.addr, 0x3B, 14)
        acc = [_s16(b[i], b[i + 1]) * self.a_scale for i in (0, 2, 4)]
        gyr = [_s16(b[i], b[i + 1]) * self.g_scale for i in (8, 10, 12)]
        mag = self.mag.read() if self.mag else None
        return gyr, acc, mag


class _Ak8963:
    ADDR = 0x0C

    def __init__(self, bus, mpu_addr, sleep):
        self.bus = bus
        bus.write_byte_data(mpu_addr, 0x6A, 0x00)  # I2C master off
        bus.write_byte_data(mpu_addr, 0x37, 0x02)  # BYPASS_EN
        try:
            wia = bus.read_byte_data(self.ADDR, 0x00)
        except OSError as e:
            raise RecordError(f"AK8963 at 0x0c does not answer through the MPU-9250 bypass ({e})") from None
        if wia != 0x48:
            raise RecordError(f"0x0c: AK8963 WIA reads 0x{wia:02x}, expected 0x48")
        bus.write_byte_data(self.ADDR, 0x0A, 0x00)  # power down before a mode change
        sleep(0.01)
        bus.write_byte_data(self.ADDR, 0x0A, 0x0F)  # fuse ROM access
        sleep(0.01)
        asa = bus.read_i2c_block_data(self.ADDR, 0x10, 3)
        self.adj = [((a - 128) * 0.5 / 128 + 1) * 0.15 for a in asa]  # uT per LSB, 16-bit output
        bus.write_byte_data(self.ADDR, 0x0A, 0x00)
        sleep(0.01)
        bus.write_byte_data(self.ADDR, 0x0A, 0x16)  # 16-bit, continuous measurement mode 2 (100 Hz)
        sleep(0.01)

    def read(self):
        if not self.bus.read_byte_data(self.ADDR, 0x02) & 0x01:  # ST1 DRDY
            return None
        b = self.bus.read_i2c_block_data(self.ADDR, 0x03, 7)  # HXL..HZH, ST2
        if b[6] & 0x08:  # HOFL: magnetic sensor overflow, the value is not valid
            return None
        m = [(((b[i + 1] << 8) | b[i]) - (65536 if b[i + 1] & 0x80 else 0)) * self.adj[k]
             for k, i in enumerate((0, 2, 4))]
        return [m[1], m[0], -m[2]]


class _Lsm6dso:
    def __init__(self, bus, addr, rate, gyro_dps, acc_g, sleep):
        self.bus, self.addr = bus, addr
        got = bus.read_byte_data(addr, 0x0F)
        if got != 0x6C:
            raise RecordError(f"0x{addr:02x}: WHO_AM_I (0x0f) reads 0x{got:02x}, expected 0x6c (LSM6DSO)")
        bus.write_byte_data(addr, 0x12, 0x01)  # SW_RESET
        for _ in range(100):
            sleep(0.001)
            if not bus.read_byte_data(addr, 0x12) & 0x01:
                break
        else:
            raise RecordError(f"0x{addr:02x}: LSM6DSO software reset did not finish")
        bus.write_byte_data(addr, 0x12, 0x44)  # BDU | IF_INC
        code = next((i + 1 for i, f in enumerate(LSM_ODR_HZ) if f >= rate * 0.999), None)
        if code is None:
            raise RecordError(f"rate {rate:g} Hz above the LSM6DSO's 6660 Hz")
        self.rate = float(LSM_ODR_HZ[code - 1])
        fs_xl = {2: 0, 16: 1, 4: 2, 8: 3}[acc_g]
        fs_g = {250: 0, 500: 1, 1000: 2, 2000: 3}[gyro_dps]
        bus.write_byte_data(addr, 0x10, (code << 4) | (fs_xl << 2))
        bus.write_byte_data(addr, 0x11, (code << 4) | (fs_g << 2))
        self.g_scale = math.radians({250: 8.75, 500: 17.5, 1000: 35.0, 2000: 70.0}[gyro_dps] / 1000.0)
        self.a_scale = {2: 0.061, 4: 0.122, 8: 0.244, 16: 0.488}[acc_g] / 1000.0 * G
        self.mag = None

    def ready(self) -> bool:
        return bool(self.bus.read_byte_data(self.addr, 0x1E) & 0x02)  # GDA

    def read(self):
        b = self.bus.read_i2c_block_data(self.addr, 0x22, 12)
        v = [_s16(b[i + 1], b[i]) for i in range(0, 12, 2)]
        return [x * self.g_scale for x in v[:3]], [x * self.a_scale for x in v[3:]], None


class _Icm42688:
    ODR = {32000: 1, 16000: 2, 8000: 3, 4000: 4, 2000: 5, 1000: 6, 500: 15, 200: 7, 100: 8, 50: 9, 25: 10, 12.5: 11}

    def __init__(self, bus, addr, rate, gyro_dps, acc_g, sleep):
        self.bus, self.addr = bus, addr
        got = bus.read_byte_data(addr, 0x75)
        if got != 0x47:
            raise RecordError(f"0x{addr:02x}: WHO_AM_I (0x75) reads 0x{got:02x}, expected 0x47 (ICM-42688-P)")
        bus.write_byte_data(addr, 0x11, 0x01)  # DEVICE_CONFIG SOFT_RESET_CONFIG; 1 ms before the next access
        sleep(0.002)
        hz = min(self.ODR, key=lambda f: (f < rate * 0.999, abs(f - rate)))  # the nearest rate not below
        self.rate = float(hz)
        code = self.ODR[hz]
        fs_g = {2000: 0, 1000: 1, 500: 2, 250: 3}[gyro_dps]
        fs_a = {16: 0, 8: 1, 4: 2, 2: 3}[acc_g]
        bus.write_byte_data(addr, 0x4F, (fs_g << 5) | code)  # GYRO_CONFIG0
        bus.write_byte_data(addr, 0x50, (fs_a << 5) | code)  # ACCEL_CONFIG0
        bus.write_byte_data(addr, 0x4E, 0x0F)  # PWR_MGMT0: gyro and accelerometer low-noise mode
        sleep(0.045)  # gyro start-up: no data for 45 ms (datasheet, PWR_MGMT0 note)
        self.g_scale = math.radians(1.0) / (16.4 * (1 << fs_g))
        self.a_scale = G / (2048.0 * (1 << fs_a))
        self.mag = None

    def ready(self) -> bool:
        return bool(self.bus.read_byte_data(self.addr, 0x2D) & 0x08)  # INT_STATUS DATA_RDY_INT

    def read(self):
        b = self.bus.read_i2c_block_data(self.addr, 0x1F, 12)  # ACCEL_DATA_X1 .. GYRO_DATA_Z0, big-endian
        v = [_s16(b[i], b[i + 1]) for i in range(0, 12, 2)]
        return [x * self.g_scale for x in v[3:]], [x * self.a_scale for x in v[:3]], None


def open_imu(bus, part: str, rate: float, gyro_dps: int = 2000, acc_g: int = 16, addr: Optional[int] = None,
             sleep: Callable[[float], None] = time.sleep):
    part = part.lower().replace("-", "")
    if part not in PARTS:
        raise RecordError(f"unknown part {part!r}; supported: {', '.join(PARTS)}")
    if gyro_dps not in GYRO_RANGES_DPS or acc_g not in ACC_RANGES_G:
        raise RecordError(f"ranges: gyro one of {GYRO_RANGES_DPS} deg/s, accelerometer one of {ACC_RANGES_G} g")
    try:
        if part == "lsm6dso":
            return _Lsm6dso(bus, 0x6A if addr is None else addr, rate, gyro_dps, acc_g, sleep)
        if part == "icm42688":
            return _Icm42688(bus, 0x68 if addr is None else addr, rate, gyro_dps, acc_g, sleep)
        return _Mpu(bus, 0x68 if addr is None else addr, PARTS[part], rate, gyro_dps, acc_g, sleep)
    except OSError as e:
        raise RecordError(f"{part}: bus transfer failed during setup ({e.strerror or e})") from None


def record(bus, part: str, rate: float = 200.0, count: Optional[int] = None, duration: Optional[float] = None,
           gyro_dps: int = 2000, acc_g: int = 16, addr: Optional[int] = None,
           clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep,
           source: str = ""):
    """Record samples into an orient.trace.Trace (stops at count samples, duration seconds, or Ctrl-C)."""
    from orient.trace import Trace

    imu = open_imu(bus, part, rate, gyro_dps, acc_g, addr, sleep)
    ts: List[float] = []
    gyr: List[list] = []
    acc: List[list] = []
    mag: List[list] = []
    t0 = clock()
    poll = 0.1 / imu.rate
    timeout = max(0.5, 20.0 / imu.rate)
    last = t0
    errors = 0  # consecutive failed transfers (a retry covers a glitch, not a device that went away)
    failure: Optional[str] = None
    try:
        while (count is None or len(ts) < count) and (duration is None or clock() - t0 < duration):
            try:
                if not imu.ready():
                    if clock() - last > timeout:
                        failure = f"{part}: no data-ready for {timeout:g} s"
                        break
                    sleep(poll)
                    continue
                t = clock()
                g, a, m = imu.read()
            except OSError as e:
                errors += 1
                if errors > 10:
                    failure = f"{part}: bus transfers keep failing ({e.strerror or e})"
                    break
                continue
            errors = 0
            last = t
            ts.append(t)
            gyr.append(g)
            acc.append(a)
            mag.append(m if m is not None else [math.nan] * 3)
    except KeyboardInterrupt:
        if count is not None or duration is not None:
            failure = "interrupted before the requested " + ("count" if count is not None else "duration")
    t = np.asarray(ts) - (ts[0] if ts else 0.0)
    has_mag = imu.mag is not None
    tr = Trace(t, np.asarray(gyr).reshape(-1, 3), np.asarray(acc).reshape(-1, 3),
               np.asarray(mag).reshape(-1, 3) if has_mag else None,
               meta={"source": source or f"orient record --imu {part}", "rate_hz": f"{imu.rate:.9g}"})
    if failure:
        raise RecordError(failure, tr if len(tr) else None)
    return tr


def run_record(bus, part: str, out_path: str, rate: float, count: Optional[int], duration: Optional[float],
               gyro_dps: int, acc_g: int, addr: Optional[int], bus_name: str, clock=time.monotonic,
               sleep=time.sleep) -> int:
    from orient.trace import write_trace

    failure = None
    try:
        tr = record(bus, part, rate, count, duration, gyro_dps, acc_g, addr, clock, sleep,
                    source=f"orient record --imu {part} on {bus_name}")
    except RecordError as e:
        if e.partial is None:
            print(f"orient record: {e}", file=sys.stderr)
            return 1
        failure, tr = str(e), e.partial  # keep what was read before the failure, like Ctrl-C does
    if len(tr) == 0:
        print("orient record: no sample recorded", file=sys.stderr)
        return 1
    try:
        write_trace(out_path, tr)
    except OSError as e:
        print(f"orient record: cannot write {out_path}: {e.strerror or e}", file=sys.stderr)
        return 1
    if failure:
        # Cut short (exit 4, orient.link.EXIT_CUT_SHORT): the samples read before the failure are kept.
        print(f"orient record: {failure}; cut short: the {len(tr)} samples read before are kept in {out_path}",
              file=sys.stderr)
        return 4
    print(f"orient record: {len(tr)} samples at {tr.meta['rate_hz']} Hz nominal into {out_path}", file=sys.stderr)
    return 0
