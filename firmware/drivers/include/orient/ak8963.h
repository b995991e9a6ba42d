/* SPDX-License-Identifier: MIT */
/*
 * ak8963.h - AKM AK8963 3-axis magnetometer (inside the MPU-9250, reached through the MPU's I2C bypass).
 * Source: AK8963 datasheet (AKM, MS1356-E), section 8.3 "Register description" (cited by register name);
 * axes: MPU-9250 Product Specification rev 1.1, 9.1 "Orientation of Axes". Data registers are little-endian (low byte first).
 */
#ifndef ORIENT_AK8963_H
#define ORIENT_AK8963_H

#include "orient/imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define AK8963_ADDR 0x0C          /* inside the MPU-9250: CAD1 = CAD0 = 0 */
#define AK8963_REG_WIA 0x00       /* WIA: device ID, reads 0x48 */
#define AK8963_WIA 0x48
#define AK8963_REG_ST1 0x02       /* ST1: [0] DRDY, [1] DOR (a reading was skipped) */
#define AK8963_ST1_DRDY 0x01
#define AK8963_ST1_DOR 0x02
#define AK8963_REG_HXL 0x03       /* HXL..HZH, 0x03..0x08, little-endian, two's complement */
#define AK8963_REG_ST2 0x09       /* ST2: [3] HOFL sensor overflow, [4] BITM; reading it ends the read */
#define AK8963_ST2_HOFL 0x08
#define AK8963_REG_CNTL1 0x0A     /* CNTL1: [4] BIT (1 = 16-bit), [3:0] MODE */
#define AK8963_MODE_POWER_DOWN 0x00
#define AK8963_MODE_CONT2 0x06    /* continuous measurement mode 2: 100 Hz */
#define AK8963_MODE_FUSE_ROM 0x0F
#define AK8963_CNTL1_16BIT 0x10
#define AK8963_REG_CNTL2 0x0B     /* CNTL2: [0] SRST soft reset */
#define AK8963_REG_ASAX 0x10      /* ASAX..ASAZ: sensitivity adjustment, readable in fuse-ROM mode only */
#define AK8963_UT_PER_LSB_16 0.15 /* magnetic sensor specification: 0.15 uT/LSB in 16-bit output */
#define AK8963_RATE_CONT2 100

/* Identify, reset, read the fuse-ROM adjustment and start continuous mode 2 (16-bit, 100 Hz). */
int orient_ak8963_open(orient_imu *imu);
/* Poll once: *fresh = true and raw[] (in the MPU accel/gyro frame) when a new reading was there. */
int orient_ak8963_read(orient_imu *imu, int16_t raw[3], bool *fresh);

#ifdef __cplusplus
}
#endif

#endif
