/* SPDX-License-Identifier: MIT */
/*
 * lsm6dso.h - ST LSM6DSO accelerometer + gyroscope. Source: LSM6DSO datasheet DS12140 (rev 2), section 9
 * "Register description" (cited by register name and address) and tables 2-4 (sensitivities). Output and
 * FIFO registers are little-endian (low byte first).
 */
#ifndef ORIENT_LSM6DSO_H
#define ORIENT_LSM6DSO_H

#include "orient/imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSM6DSO_ADDR_DEFAULT 0x6A     /* SDO/SA0 low; 0x6B high (DS12140 I2C serial interface section) */
#define LSM6DSO_REG_FIFO_CTRL3 0x09   /* [7:4] BDR_GY, [3:0] BDR_XL: batch data rates (ODR codes) */
#define LSM6DSO_REG_FIFO_CTRL4 0x0A   /* [2:0] FIFO_MODE: 000 bypass (FIFO cleared), 110 continuous */
#define LSM6DSO_FIFO_BYPASS 0x00
#define LSM6DSO_FIFO_CONTINUOUS 0x06
#define LSM6DSO_REG_COUNTER_BDR1 0x0B /* [7] dataready_pulsed: 75 us data-ready pulses instead of a level */
#define LSM6DSO_DRDY_PULSED 0x80
#define LSM6DSO_REG_INT1_CTRL 0x0D    /* [1] INT1_DRDY_G, [0] INT1_DRDY_XL */
#define LSM6DSO_INT1_DRDY_G 0x02
#define LSM6DSO_REG_WHO_AM_I 0x0F     /* reads 0x6C */
#define LSM6DSO_WHOAMI 0x6C
#define LSM6DSO_REG_CTRL1_XL 0x10     /* [7:4] ODR_XL, [3:2] FS_XL (00 2g, 01 16g, 10 4g, 11 8g), [1] LPF2_XL_EN */
#define LSM6DSO_REG_CTRL2_G 0x11      /* [7:4] ODR_G, [3:2] FS_G (250/500/1000/2000 dps), [1] FS_125 */
#define LSM6DSO_REG_CTRL3_C 0x12      /* [6] BDU, [5] H_LACTIVE, [4] PP_OD, [2] IF_INC, [0] SW_RESET */
#define LSM6DSO_CTRL3_BDU 0x40
#define LSM6DSO_CTRL3_IF_INC 0x04
#define LSM6DSO_CTRL3_SW_RESET 0x01
#define LSM6DSO_REG_CTRL8_XL 0x17     /* [7:5] HPCF_XL: LPF2 bandwidth ODR/4 .. ODR/800 */
#define LSM6DSO_REG_CTRL9_XL 0x18     /* [1] I3C_disable; reset value 0xE0 (DEN bits) */
#define LSM6DSO_CTRL9_I3C_DISABLE 0x02
#define LSM6DSO_REG_STATUS 0x1E       /* [2] TDA, [1] GDA, [0] XLDA */
#define LSM6DSO_STATUS_GDA 0x02
#define LSM6DSO_REG_OUT_TEMP_L 0x20   /* 0x20-0x21 temp, 0x22-0x27 gyro xyz, 0x28-0x2D accel xyz */
#define LSM6DSO_REG_FIFO_STATUS1 0x3A /* DIFF_FIFO[7:0]: unread words */
#define LSM6DSO_REG_FIFO_STATUS2 0x3B /* [6] FIFO_OVR_IA, [5] FIFO_FULL_IA, [3] FIFO_OVR_LATCHED, [1:0] DIFF_FIFO[9:8] */
#define LSM6DSO_FIFO_OVR_IA 0x40
#define LSM6DSO_FIFO_OVR_LATCHED 0x08
#define LSM6DSO_REG_FIFO_DATA_OUT_TAG 0x78 /* tag byte, then 0x79-0x7E data; the address wraps to 0x78 */
#define LSM6DSO_TAG_GYRO_NC 0x01      /* TAG_SENSOR values (FIFO_DATA_OUT_TAG [7:3]) */
#define LSM6DSO_TAG_ACCEL_NC 0x02
#define LSM6DSO_WORD_BYTES 7
#define LSM6DSO_FIFO_WORDS 512        /* capacity taken as 512 words (3 KB of 6-byte data); DS12140 "FIFO" section */

int orient_lsm6dso_open(orient_imu *imu);
int orient_lsm6dso_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n);

#ifdef __cplusplus
}
#endif

#endif
