# SPDX-License-Identifier: MIT
"""``orient probe``: scan an I2C bus and name the IMUs and magnetometers found, by their identification registers.

Identification registers (datasheet, register, value):
- InvenSense MPU-6050 (RM-MPU-6000A-00 register 117 WHO_AM_I = 0x68), MPU-6500 (RM-MPU-6500A-00 register 117 =
  0x70), MPU-9250 (RM-MPU-9250A-00 register 117 = 0x71; MPU-9255: 0x73), TDK ICM-42688-P (DS-000347, WHO_AM_I
  0x75 = 0x47) at 0x68/0x69; ICM-20948 (DS-000189, bank 0 WHO_AM_I 0x00 = 0xEA) at 0x68/0x69.
- ST LSM6DSO (DS12140, WHO_AM_I 0x0F = 0x6C; LSM6DSL 0x6A, LSM6DS3 0x69) at 0x6A/0x6B;
  LIS3MDL (DS10530, WHO_AM_I 0x0F = 0x3D) at 0x1C/0x1E.
- QST QMC5883L (datasheet, chip ID register 0x0D = 0xFF) at 0x0D; Honeywell HMC5883L (identification registers
  0x0A-0x0C = "H43") at 0x1E; AKM AK8963 (MS1356, WIA 0x00 = 0x48) at 0x0C, visible only while an MPU-9250's
  I2C bypass is on; Bosch BNO055 (chip ID 0x00 = 0xA0) at 0x28/0x29.
"""
from __future__ import annotations

import sys
from typing import List, Optional, Tuple

# (addresses, register, value, part, kind)
ID_TABLE = [
    ((0x68, 0x69), 0x75, 0x68, "MPU-6050", "IMU"),
    ((0x68, 0x69), 0x75, 0x70, "MPU-6500", "IMU"),
    ((0x68, 0x69), 0x75, 0x71, "MPU-9250", "IMU + magnetometer (AK8963 behind bypass)"),
    ((0x68, 0x69), 0x75, 0x73, "MPU-9255", "IMU + magnetometer (AK8963 behind bypass)"),
    ((0x68, 0x69), 0x75, 0x47, "ICM-42688-P", "IMU"),
    ((0x68, 0x69), 0x00, 0xEA, "ICM-20948", "IMU + magnetometer"),
    ((0x6A, 0x6B), 0x0F, 0x6C, "LSM6DSO", "IMU"),
    ((0x6A, 0x6B), 0x0F, 0x6A, "LSM6DSL", "IMU"),
    ((0x6A, 0x6B), 0x0F, 0x69, "LSM6DS3", "IMU"),
    ((0x1C, 0x1E), 0x0F, 0x3D, "LIS3MDL", "magnetometer"),
    ((0x0D,), 0x0D, 0xFF, "QMC5883L", "magnetometer"),
    ((0x0C,), 0x00, 0x48, "AK8963", "magnetometer"),
    ((0x28, 0x29), 0x00, 0xA0, "BNO055", "IMU with fusion"),
]
SCAN_RANGE = range(0x03, 0x78)  # the 7-bit addresses i2cdetect scans; 0x00-0x02 and 0x78-0x7F are reserved


def _present(bus, addr: int) -> bool:
    try:
        bus.read_byte(addr)
        return True
    except OSError:
        return False


def identify(bus, addr: int) -> Tuple[Optional[str], str, str]:
    """(part or None, kind, how) for a device that answers at addr."""
    tried = []
    for addrs, reg, val, part, kind in ID_TABLE:
        if addr not in addrs:
            continue
        try:
            got = bus.read_byte_data(addr, reg)
        except OSError as e:
            tried.append(f"reg 0x{reg:02x}: {e.strerror or e}")
            continue
        if got == val:
            return part, kind, f"reg 0x{reg:02x} = 0x{val:02x}"
        tried.append(f"reg 0x{reg:02x} = 0x{got:02x}")
    if addr == 0x1E:
        try:
            ident = bytes(bus.read_i2c_block_data(addr, 0x0A, 3))
            if ident == b"H43":
                return "HMC5883L", "magnetometer", "regs 0x0a-0x0c = 'H43'"
        except OSError:
            pass
    how = "; ".join(dict.fromkeys(tried)) if tried else "no known part uses this address"
    return None, "", how


def scan(bus, bypass: bool = False) -> List[Tuple[int, Optional[str], str, str]]:
    found = []
    for addr in SCAN_RANGE:
        if _present(bus, addr):
            found.append((addr,) + identify(bus, addr))
    mpus = [a for a, part, _, _ in found if part in ("MPU-9250", "MPU-9255")]
    if bypass and mpus and not any(a == 0x0C for a, *_ in found):
        # INT_PIN_CFG (0x37) BYPASS_EN, bit 1 (RM-MPU-9250A-00 register 55), with the I2C master off.
        for a in mpus:
            bus.write_byte_data(a, 0x6B, 0x01)  # wake (PWR_MGMT_1 clock select PLL)
            bus.write_byte_data(a, 0x6A, bus.read_byte_data(a, 0x6A) & ~0x20 & 0xFF)
            bus.write_byte_data(a, 0x37, bus.read_byte_data(a, 0x37) | 0x02)
        if _present(bus, 0x0C):
            found.append((0x0C,) + identify(bus, 0x0C))
            found.sort()
    return found


def run_probe(bus, bus_name: str, bypass: bool = False, out=None) -> int:
    out = out or sys.stdout
    found = scan(bus, bypass)
    if not found:
        print(f"orient probe: no device answered on {bus_name} (addresses 0x03-0x77)", file=sys.stderr)
        return 1
    for addr, part, kind, how in found:
        if part:
            print(f"0x{addr:02x}  {part:<12} {kind}  ({how})", file=out)
        else:
            print(f"0x{addr:02x}  {'unknown':<12} answers, not identified ({how})", file=out)
    parts = {p for _, p, _, _ in found}
    if parts & {"MPU-9250", "MPU-9255"} and "AK8963" not in parts:
        print("orient probe: the MPU-9250's AK8963 magnetometer hides behind its I2C bypass; --bypass turns the "
              "bypass on and looks at 0x0c", file=sys.stderr)
    return 0
