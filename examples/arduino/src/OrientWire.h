// SPDX-License-Identifier: MIT
// OrientWire.h - Orient's register bus (orient/bus.h) over an Arduino TwoWire (Wire, Wire1, ...), so the
// Orient IMU drivers (orient/imu.h) run on any Arduino core.
//
//   Wire.begin(); Wire.setClock(400000);
//   orient_bus bus = orient_wire_bus(Wire);
//   orient_imu_config cfg = orient_imu_default_config;
//   cfg.max_burst = ORIENT_WIRE_MAX_READ;       // reads never exceed what the Wire buffer holds
//   orient_imu_open(&imu, ORIENT_IMU_MPU9250, &bus, 0x68, &cfg);
//
// A register write is one transmission (address, register, data, stop). A register read writes the register
// with a repeated start (endTransmission(false)) and reads the bytes with requestFrom. Transfers longer than the
// core's Wire buffer are refused with ORIENT_ERANGE, never split: splitting would restart an auto-incrementing
// block at its first register. Any NACK, short read or Wire error is ORIENT_EBUS (the drivers retry).
#ifndef ORIENT_WIRE_H
#define ORIENT_WIRE_H

#include <Wire.h>

#include "orient/bus.h"

// Bytes one Wire transfer can carry: the core's buffer where it says (BUFFER_LENGTH on AVR/SAM/SAMD,
// SERIAL_BUFFER_SIZE elsewhere), else 32, the smallest in common cores (AVR).
#if defined(BUFFER_LENGTH)
#define ORIENT_WIRE_MAX_READ (BUFFER_LENGTH)
#else
#define ORIENT_WIRE_MAX_READ 32
#endif
// A write carries the register address too.
#define ORIENT_WIRE_MAX_WRITE (ORIENT_WIRE_MAX_READ - 1)

// The bus for one TwoWire instance; the instance must outlive the bus (Wire and Wire1 are global).
orient_bus orient_wire_bus(TwoWire &wire);

#endif
