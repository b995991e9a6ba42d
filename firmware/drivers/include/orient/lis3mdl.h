/* SPDX-License-Identifier: MIT */
/*
 * lis3mdl.h - ST LIS3MDL 3-axis magnetometer (external, beside an LSM6DSO or ICM-42688).
 * Source: LIS3MDL datasheet DS10530 (rev 4), section 7 "Register description" and table 3 (sensitivity).
 * Data registers are little-endian; an I2C multi-byte read needs bit 7 of the register address set
 * (DS10530, I2C operation: the MSb of the SUB field enables address auto-increment).
 */
#ifndef ORIENT_LIS3MDL_H
#define ORIENT_LIS3MDL_H

#include "orient/imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LIS3MDL_ADDR_LOW 0x1C        /* SDO/SA1 low (DS10530, I2C operation) */
#define LIS3MDL_ADDR_HIGH 0x1E       /* SDO/SA1 high */
#define LIS3MDL_AUTO_INC 0x80
#define LIS3MDL_REG_WHO_AM_I 0x0F    /* 7.1: reads 0x3D */
#define LIS3MDL_WHOAMI 0x3D
#define LIS3MDL_REG_CTRL1 0x20       /* 7.2: [7] TEMP_EN [6:5] OM xy mode [4:2] DO rate [1] FAST_ODR [0] ST */
#define LIS3MDL_REG_CTRL2 0x21       /* 7.3: [6:5] FS (00 = +-4 gauss) [3] REBOOT [2] SOFT_RST */
#define LIS3MDL_CTRL2_SOFT_RST 0x04
#define LIS3MDL_REG_CTRL3 0x22       /* 7.4: [1:0] MD: 00 continuous, 11 power-down (default) */
#define LIS3MDL_REG_CTRL4 0x23       /* 7.5: [3:2] OMZ z mode, [1] BLE (0 = little-endian) */
#define LIS3MDL_REG_CTRL5 0x24       /* 7.6: [6] BDU */
#define LIS3MDL_REG_STATUS 0x27      /* 7.7: [7] ZYXOR overrun, [3] ZYXDA new x, y, z data */
#define LIS3MDL_STATUS_ZYXDA 0x08
#define LIS3MDL_STATUS_ZYXOR 0x80
#define LIS3MDL_REG_OUT_X_L 0x28     /* 7.8-7.10: 0x28..0x2D */
#define LIS3MDL_LSB_PER_GAUSS_4 6842 /* table 3: +-4 gauss, 6842 LSB/gauss; 1 gauss = 100 uT */
#define LIS3MDL_RATE_HZ 80           /* DO = 111 */

int orient_lis3mdl_open(orient_imu *imu); /* uses fixed.mag_addr (0: probe 0x1C then 0x1E) */
int orient_lis3mdl_read(orient_imu *imu, int16_t raw[3], bool *fresh);

#ifdef __cplusplus
}
#endif

#endif
