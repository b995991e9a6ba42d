# SPDX-License-Identifier: MIT
"""A register-level simulated I2C bus with the interface of smbus2's ``SMBus``, for tests and bring-up without
hardware. It serves an MPU-9250 (with its AK8963 magnetometer behind the I2C bypass; or as an MPU-6050/6500), an
LSM6DSO and an ICM-42688-P from a trace
or from constant values, with data-ready flags, full-scale ranges, output data rates and the register byte order
of the real parts. Time is simulated: every transfer advances the bus clock by ``transfer_s`` and ``sleep()``
advances it further, so a reader using ``bus.clock``/``bus.sleep`` is deterministic.

Register maps (values cited where they are used):
- MPU-9250: InvenSense RM-MPU-9250A-00 rev 1.6 (register map) and PS-MPU-9250A-01 rev 1.1 (product spec).
- AK8963: AKM AK8963 datasheet MS1356-E-02 (register descriptions).
- LSM6DSO: ST DS12140 (register descriptions), AN5192.
- ICM-42688-P: TDK DS-000347 (register map, bank 0).
Unsupported transfers to a present device behave like the part (unused registers read 0); an absent address
raises OSError(ENXIO) like i2c-dev does when nobody acknowledges.
"""
from __future__ import annotations

import errno
import math
from typing import Dict, Optional, Sequence

import numpy as np

G = 9.80665  # standard gravity: the "g" of the datasheets' accelerometer sensitivities


class Source:
    """Samples in SI units (body frame = the accelerometer's axes): a trace (row k at sample k, last row held)
    or constants."""

    def __init__(self, trace=None, gyr=(0.0, 0.0, 0.0), acc=(0.0, 0.0, G), mag=(20.0, 0.0, -40.0)):
        self.trace = trace
        self.const = (np.asarray(gyr, float), np.asarray(acc, float), np.asarray(mag, float))

    def at(self, k: int):
        if self.trace is None:
            return self.const
        tr = self.trace
        k = min(k, len(tr) - 1)
        mag = tr.mag[k] if tr.mag is not None else self.const[2]
        return tr.gyr[k], tr.acc[k], mag


def _i16(v: float) -> int:
    return int(max(-32768, min(32767, round(v))))


def _be(v: int) -> list:
    v &= 0xFFFF
    return [v >> 8, v & 0xFF]


def _le(v: int) -> list:
    v &= 0xFFFF
    return [v & 0xFF, v >> 8]


class Device:
    """One I2C target: a 256-byte register file with hooks for reads and writes."""

    def __init__(self, bus: "FakeBus"):
        self.bus = bus
        self.regs = bytearray(256)

    def read(self, reg: int) -> int:
        return self.regs[reg & 0xFF]

    def write(self, reg: int, val: int) -> None:
        self.regs[reg & 0xFF] = val & 0xFF

    def auto_increment(self) -> bool:
        return True


class FakeMPU9250(Device):
    """MPU-9250 (WHO_AM_I 0x75 = 0x71; ``who_am_i=0x68`` makes it an MPU-6050, 0x70 an MPU-6500)."""

    # Register addresses, RM-MPU-9250A-00 section 3 (register map table).
    SMPLRT_DIV, CONFIG, GYRO_CONFIG, ACCEL_CONFIG, ACCEL_CONFIG2 = 0x19, 0x1A, 0x1B, 0x1C, 0x1D
    INT_PIN_CFG, INT_ENABLE, INT_STATUS, ACCEL_XOUT_H = 0x37, 0x38, 0x3A, 0x3B
    USER_CTRL, PWR_MGMT_1, PWR_MGMT_2, WHO_AM_I = 0x6A, 0x6B, 0x6C, 0x75

    def __init__(self, bus, source: Source, who_am_i: int = 0x71):
        super().__init__(bus)
        self.source = source
        self.who = who_am_i
        self._reset()

    def _reset(self) -> None:
        self.regs[:] = bytes(256)
        # Reset values (RM register 107 PWR_MGMT_1; the MPU-6050 starts asleep).
        self.regs[self.PWR_MGMT_1] = 0x01 if self.who != 0x68 else 0x40
        self.regs[self.WHO_AM_I] = self.who
        self.sleeping = self.who == 0x68
        self.t_on = self.bus.t
        self.last_k = -1        # sample index whose data the host read
        self.data_k = -1        # sample index latched in the output registers

    def rate_hz(self) -> float:
        # RM register 25 (SMPLRT_DIV): SAMPLE_RATE = Internal_Sample_Rate / (1 + SMPLRT_DIV), the internal rate
        # being 1 kHz when DLPF_CFG is 1..6 (else 8 kHz).
        dlpf = self.regs[self.CONFIG] & 0x07
        internal = 1000.0 if 1 <= dlpf <= 6 else 8000.0
        return internal / (1 + self.regs[self.SMPLRT_DIV])

    def _k(self) -> int:
        if self.sleeping:
            return -1
        return int(math.floor((self.bus.t - self.t_on) * self.rate_hz()))

    def _latch(self) -> None:
        k = self._k()
        if k < 0 or k == self.data_k:
            return
        self.data_k = k
        gyr, acc, _ = self.source.at(k)
        fs_g = (self.regs[self.GYRO_CONFIG] >> 3) & 3
        fs_a = (self.regs[self.ACCEL_CONFIG] >> 3) & 3
        lsb_g = 131.0 / (1 << fs_g)    # LSB per deg/s for +-250/500/1000/2000 (PS 3.1)
        lsb_a = 16384.0 / (1 << fs_a)  # LSB per g for +-2/4/8/16 g (PS 3.2)
        vals = [_i16(a / G * lsb_a) for a in acc] + [0] + [_i16(math.degrees(w) * lsb_g) for w in gyr]
        out = []
        for v in vals:
            out += _be(v)  # high byte first (RM registers 59-72)
        self.regs[self.ACCEL_XOUT_H:self.ACCEL_XOUT_H + 14] = bytes(out)

    def read(self, reg: int) -> int:
        if reg == self.INT_STATUS:
            # DATA_RDY_INT (bit 0, RM register 58); simplified here: set while a sample newer than the one last
            # read is available.
            k = self._k()
            return 0x01 if k >= 0 and k != self.last_k and k > self.last_k else 0x00
        if self.ACCEL_XOUT_H <= reg < self.ACCEL_XOUT_H + 14:
            if reg == self.ACCEL_XOUT_H:
                self._latch()
                self.last_k = self.data_k
        return self.regs[reg]

    def write(self, reg: int, val: int) -> None:
        if reg == self.WHO_AM_I:
            return  # read-only
        if reg == self.PWR_MGMT_1:
            if val & 0x80:  # H_RESET (RM register 107): all registers to defaults
                self._reset()
                return
            self.sleeping = bool(val & 0x40)
            if not self.sleeping:
                self.t_on = self.bus.t
                self.last_k = self.data_k = -1
        super().write(reg, val)
        if reg in (self.SMPLRT_DIV, self.CONFIG):
            self.t_on = self.bus.t  # a new rate starts a new sample grid
            self.last_k = self.data_k = -1

    def bypass(self) -> bool:
        # INT_PIN_CFG BYPASS_EN (bit 1) with the I2C master off (USER_CTRL I2C_MST_EN bit 5) exposes the AK8963.
        return bool(self.regs[self.INT_PIN_CFG] & 0x02) and not self.regs[self.USER_CTRL] & 0x20


class FakeAK8963(Device):
    """AK8963 inside the MPU-9250 at 0x0C, reachable only while the MPU's bypass is on."""

    WIA, ST1, HXL, ST2, CNTL1, CNTL2, ASAX = 0x00, 0x02, 0x03, 0x09, 0x0A, 0x0B, 0x10
    ASA = (176, 177, 165)  # fuse ROM sensitivity adjustment values of this simulated part

    def __init__(self, bus, mpu: FakeMPU9250, source: Source):
        super().__init__(bus)
        self.mpu = mpu
        self.source = source
        self.regs[self.WIA] = 0x48
        self.t_on = 0.0
        self.last_k = -1
        self.data_k = -1

    def _rate(self) -> float:
        mode = self.regs[self.CNTL1] & 0x0F
        return {0x02: 8.0, 0x06: 100.0}.get(mode, 0.0)  # continuous mode 1 / 2 (datasheet, CNTL1 MODE[3:0])

    def _k(self) -> int:
        r = self._rate()
        return int(math.floor((self.bus.t - self.t_on) * r)) if r else -1

    def read(self, reg: int) -> int:
        if self.regs[self.CNTL1] & 0x0F == 0x0F and self.ASAX <= reg <= self.ASAX + 2:
            return self.ASA[reg - self.ASAX]  # fuse ROM access mode
        if reg == self.ST1:
            k = self._k()
            return 0x01 if k >= 0 and k > self.last_k else 0x00  # DRDY
        if reg == self.HXL:
            k = self._k()
            if k >= 0:
                self.data_k = k
                # The magnetometer sample time in MPU samples: the source row at the same instant.
                mpu_k = max(0, int(math.floor((self.bus.t - self.mpu.t_on) * self.mpu.rate_hz())))
                _, _, mag = self.source.at(mpu_k)
                # AK8963 axes relative to the accelerometer's (PS-MPU-9250A-01, orientation of axes figure):
                # x_m = y_a, y_m = x_a, z_m = -z_a. Counts: 0.15 uT/LSB in 16-bit mode (datasheet, CNTL1 BIT),
                # divided by the ASA factor.
                m_ak = (mag[1], mag[0], -mag[2])
                bit16 = bool(self.regs[self.CNTL1] & 0x10)
                lsb = 0.15 if bit16 else 0.6
                out = []
                for v, asa in zip(m_ak, self.ASA):
                    adj = (asa - 128) * 0.5 / 128 + 1
                    out += _le(_i16(v / lsb / adj))
                self.regs[self.HXL:self.HXL + 6] = bytes(out)
        if reg == self.ST2:
            self.last_k = self.data_k  # reading ST2 ends the read (datasheet, ST2)
            return 0x10 if self.regs[self.CNTL1] & 0x10 else 0x00  # BITM mirrors the output bit setting
        return self.regs[reg]

    def write(self, reg: int, val: int) -> None:
        if reg == self.CNTL2 and val & 1:  # SRST
            self.regs[self.CNTL1] = 0
            return
        if reg == self.CNTL1:
            self.t_on = self.bus.t
            self.last_k = self.data_k = -1
        super().write(reg, val)


class FakeLSM6DSO(Device):
    """LSM6DSO (WHO_AM_I 0x0F = 0x6C), accelerometer and gyroscope, no FIFO."""

    WHO_AM_I, CTRL1_XL, CTRL2_G, CTRL3_C, STATUS_REG, OUTX_L_G = 0x0F, 0x10, 0x11, 0x12, 0x1E, 0x22
    # ODR field (bits 7:4) of CTRL1_XL / CTRL2_G in Hz (DS12140 section 9, CTRL1_XL (10h), CTRL2_G (11h)).
    ODR = {0: 0.0, 1: 12.5, 2: 26.0, 3: 52.0, 4: 104.0, 5: 208.0, 6: 416.0, 7: 833.0, 8: 1660.0, 9: 3330.0,
           10: 6660.0}

    def __init__(self, bus, source: Source):
        super().__init__(bus)
        self.source = source
        self._reset()

    def _reset(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[self.WHO_AM_I] = 0x6C
        self.regs[self.CTRL3_C] = 0x04  # IF_INC set by default (DS12140, CTRL3_C (12h))
        self.t_on = self.bus.t
        self.last_k = -1

    def _k(self) -> int:
        r = self.ODR.get(self.regs[self.CTRL2_G] >> 4, 0.0)
        return int(math.floor((self.bus.t - self.t_on) * r)) if r else -1

    def auto_increment(self) -> bool:
        return bool(self.regs[self.CTRL3_C] & 0x04)

    def read(self, reg: int) -> int:
        if reg == self.STATUS_REG:
            k = self._k()
            return 0x03 if k >= 0 and k > self.last_k else 0x00  # XLDA | GDA (DS12140, STATUS_REG (1Eh))
        if reg == self.OUTX_L_G:
            k = self._k()
            if k >= 0:
                self.last_k = k
                gyr, acc, _ = self.source.at(k)
                # FS_G (CTRL2_G bits 3:2): 250/500/1000/2000 dps, 8.75/17.5/35/70 mdps/LSB (DS12140 table 2).
                fs_g = (self.regs[self.CTRL2_G] >> 2) & 3
                mdps = (8.75, 17.5, 35.0, 70.0)[fs_g]
                # FS_XL (CTRL1_XL bits 3:2): 00 +-2 g, 01 +-16 g, 10 +-4 g, 11 +-8 g; 0.061/0.488/0.122/0.244 mg/LSB.
                fs_a = (self.regs[self.CTRL1_XL] >> 2) & 3
                mg = (0.061, 0.488, 0.122, 0.244)[fs_a]
                vals = [_i16(math.degrees(w) * 1000.0 / mdps) for w in gyr]
                vals += [_i16(a / G * 1000.0 / mg) for a in acc]
                out = []
                for v in vals:
                    out += _le(v)  # low byte first (DS12140, OUTX_L_G (22h) .. OUTZ_H_A (2Dh))
                self.regs[self.OUTX_L_G:self.OUTX_L_G + 12] = bytes(out)
        return self.regs[reg]

    def write(self, reg: int, val: int) -> None:
        if reg == self.WHO_AM_I:
            return
        if reg == self.CTRL3_C and val & 0x01:  # SW_RESET, self-clearing
            self._reset()
            return
        super().write(reg, val)
        if reg == self.CTRL2_G:
            self.t_on = self.bus.t
            self.last_k = -1


class FakeICM42688(Device):
    """ICM-42688-P (WHO_AM_I 0x75 = 0x47), accelerometer and gyroscope in low-noise mode, no FIFO."""

    # Bank 0 registers, TDK DS-000347 (ICM-42688-P datasheet) section 14.
    DEVICE_CONFIG, ACCEL_DATA_X1, INT_STATUS, PWR_MGMT0 = 0x11, 0x1F, 0x2D, 0x4E
    GYRO_CONFIG0, ACCEL_CONFIG0, WHO_AM_I = 0x4F, 0x50, 0x75
    # GYRO_ODR / ACCEL_ODR codes (bits 3:0) in Hz.
    ODR = {1: 32000.0, 2: 16000.0, 3: 8000.0, 4: 4000.0, 5: 2000.0, 6: 1000.0, 7: 200.0, 8: 100.0, 9: 50.0,
           10: 25.0, 11: 12.5, 15: 500.0}

    def __init__(self, bus, source: Source):
        super().__init__(bus)
        self.source = source
        self._reset()

    def _reset(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[self.WHO_AM_I] = 0x47
        self.regs[self.GYRO_CONFIG0] = 0x06  # +-2000 dps, 1 kHz (reset value)
        self.regs[self.ACCEL_CONFIG0] = 0x06  # +-16 g, 1 kHz
        self.t_on = self.bus.t
        self.status_k = -1

    def _k(self) -> int:
        if self.regs[self.PWR_MGMT0] & 0x0F != 0x0F:  # gyro and accelerometer both in low-noise mode
            return -1
        r = self.ODR.get(self.regs[self.GYRO_CONFIG0] & 0x0F, 0.0)
        return int(math.floor((self.bus.t - self.t_on) * r)) if r else -1

    def read(self, reg: int) -> int:
        if reg == self.INT_STATUS:
            # DATA_RDY_INT (bit 3), cleared when INT_STATUS is read (INT_CONFIG0 reset value).
            k = self._k()
            ready = k >= 0 and k > self.status_k
            self.status_k = max(self.status_k, k)
            return 0x08 if ready else 0x00
        if reg == self.ACCEL_DATA_X1:
            k = self._k()
            if k >= 0:
                gyr, acc, _ = self.source.at(k)
                # FS_SEL (bits 7:5): gyro 2000/1000/500/250 dps = 16.4/32.8/65.5/131 LSB/(deg/s); accelerometer
                # 16/8/4/2 g = 2048/4096/8192/16384 LSB/g (datasheet section 3).
                lsb_g = 16.4 * (1 << (self.regs[self.GYRO_CONFIG0] >> 5))
                lsb_a = 2048.0 * (1 << (self.regs[self.ACCEL_CONFIG0] >> 5))
                vals = [_i16(a / G * lsb_a) for a in acc] + [_i16(math.degrees(w) * lsb_g) for w in gyr]
                out = []
                for v in vals:
                    out += _be(v)  # big-endian (INTF_CONFIG0 SENSOR_DATA_ENDIAN reset value)
                self.regs[self.ACCEL_DATA_X1:self.ACCEL_DATA_X1 + 12] = bytes(out)
        return self.regs[reg]

    def write(self, reg: int, val: int) -> None:
        if reg == self.WHO_AM_I:
            return
        if reg == self.DEVICE_CONFIG and val & 0x01:  # SOFT_RESET_CONFIG
            self._reset()
            return
        super().write(reg, val)
        if reg in (self.PWR_MGMT0, self.GYRO_CONFIG0):
            self.t_on = self.bus.t
            self.status_k = -1


class FakeBus:
    """Same methods as smbus2.SMBus (the subset Orient uses): read/write byte, byte data, word data, i2c block
    data, write_quick, close, context manager. ``devices`` maps 7-bit addresses to Device objects."""

    def __init__(self, bus: int = 1, transfer_s: float = 100e-6):
        self.bus = bus
        self.t = 0.0
        self.transfer_s = transfer_s
        self.devices: Dict[int, Device] = {}
        self.closed = False
        self.mpu: Optional[FakeMPU9250] = None
        self.ak: Optional[FakeAK8963] = None

    # Building a bus
    def add_mpu9250(self, addr: int = 0x68, source: Optional[Source] = None, who_am_i: int = 0x71) -> FakeMPU9250:
        source = source or Source()
        self.mpu = FakeMPU9250(self, source, who_am_i)
        self.devices[addr] = self.mpu
        if who_am_i in (0x71, 0x73):
            self.ak = FakeAK8963(self, self.mpu, source)
        return self.mpu

    def add_lsm6dso(self, addr: int = 0x6A, source: Optional[Source] = None) -> FakeLSM6DSO:
        d = FakeLSM6DSO(self, source or Source())
        self.devices[addr] = d
        return d

    def add_icm42688(self, addr: int = 0x68, source: Optional[Source] = None) -> FakeICM42688:
        d = FakeICM42688(self, source or Source())
        self.devices[addr] = d
        return d

    def add(self, addr: int, device: Device) -> Device:
        self.devices[addr] = device
        return device

    # Simulated time
    def clock(self) -> float:
        return self.t

    def sleep(self, s: float) -> None:
        self.t += max(0.0, s)

    def _dev(self, addr: int) -> Device:
        if self.closed:
            raise OSError(errno.EBADF, "bus closed")
        if not 0 <= addr <= 0x7F:
            raise ValueError(f"I2C address {addr} out of range")
        self.t += self.transfer_s
        if addr == 0x0C and self.ak is not None and self.mpu is not None and self.mpu.bypass():
            return self.ak
        d = self.devices.get(addr)
        if d is None:
            raise OSError(errno.ENXIO, f"no device acknowledges at 0x{addr:02x}")
        return d

    # smbus2.SMBus interface
    def write_quick(self, i2c_addr: int, force=None) -> None:
        self._dev(i2c_addr)

    def read_byte(self, i2c_addr: int, force=None) -> int:
        return self._dev(i2c_addr).read(0)

    def write_byte(self, i2c_addr: int, value: int, force=None) -> None:
        self._dev(i2c_addr)

    def read_byte_data(self, i2c_addr: int, register: int, force=None) -> int:
        return self._dev(i2c_addr).read(register)

    def write_byte_data(self, i2c_addr: int, register: int, value: int, force=None) -> None:
        self._dev(i2c_addr).write(register, value)

    def read_word_data(self, i2c_addr: int, register: int, force=None) -> int:
        d = self._dev(i2c_addr)
        lo = d.read(register)
        return lo | (d.read(register + 1) << 8)

    def write_word_data(self, i2c_addr: int, register: int, value: int, force=None) -> None:
        d = self._dev(i2c_addr)
        d.write(register, value & 0xFF)
        d.write(register + 1, (value >> 8) & 0xFF)

    def read_i2c_block_data(self, i2c_addr: int, register: int, length: int, force=None) -> list:
        if not 0 <= length <= 32:
            raise ValueError("Desired block length over 32 bytes")  # smbus2's own limit (I2C_SMBUS_BLOCK_MAX)
        d = self._dev(i2c_addr)
        if d.auto_increment():
            return [d.read(register + i) for i in range(length)]
        return [d.read(register) for _ in range(length)]

    def write_i2c_block_data(self, i2c_addr: int, register: int, data: Sequence[int], force=None) -> None:
        if len(data) > 32:
            raise ValueError("Data length cannot exceed 32 bytes")
        d = self._dev(i2c_addr)
        for i, v in enumerate(data):
            d.write(register + i, v)

    def close(self) -> None:
        self.closed = True

    def __enter__(self) -> "FakeBus":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def fake_bus_from_spec(spec: str) -> FakeBus:
    """A bus from ``fake[:PART[=TRACE.csv]][,PART...]``: PART is mpu9250, mpu6500, mpu6050 (at 0x68), lsm6dso
    (at 0x6A) or icm42688 (at 0x69); plain ``fake`` gives an MPU-9250 and an LSM6DSO at rest."""
    from orient.trace import read_trace

    body = spec[len("fake"):].lstrip(":")
    parts = [p for p in body.split(",") if p] or ["mpu9250", "lsm6dso"]
    bus = FakeBus()
    for p in parts:
        name, _, path = p.partition("=")
        src = Source(read_trace(path)) if path else Source()
        name = name.lower().replace("-", "")
        if name in ("mpu9250", "mpu6500", "mpu6050"):
            bus.add_mpu9250(0x68, src, {"mpu9250": 0x71, "mpu6500": 0x70, "mpu6050": 0x68}[name])
        elif name == "lsm6dso":
            bus.add_lsm6dso(0x6A, src)
        elif name == "icm42688":
            bus.add_icm42688(0x69, src)
        else:
            raise ValueError(f"fake bus: unknown part {name!r} (mpu9250, mpu6500, mpu6050, lsm6dso, icm42688)")
    return bus
