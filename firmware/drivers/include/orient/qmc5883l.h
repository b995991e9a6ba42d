/* SPDX-License-Identifier: MIT */
/*
 * qmc5883l.h - QST QMC5883L 3-axis magnetometer (external). Source: QMC5883L datasheet rev 1.0 (QST,
 * 2016): its register map and the control / status register descriptions.
 * Data registers 0x00-0x05 are little-endian (LSB first).
 */
#ifndef ORIENT_QMC5883L_H
#define ORIENT_QMC5883L_H

#include "orient/imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define QMC5883L_ADDR 0x0D
#define QMC5883L_REG_DATA 0x00        /* X LSB, X MSB, Y LSB, Y MSB, Z LSB, Z MSB */
#define QMC5883L_REG_STATUS 0x06      /* [2] DOR skipped, [1] OVL out of range, [0] DRDY */
#define QMC5883L_STATUS_DRDY 0x01
#define QMC5883L_STATUS_OVL 0x02
#define QMC5883L_STATUS_DOR 0x04
#define QMC5883L_REG_CONTROL1 0x09    /* [7:6] OSR [5:4] RNG [3:2] ODR [1:0] MODE */
#define QMC5883L_REG_CONTROL2 0x0A    /* [7] SOFT_RST [6] ROL_PNT [0] INT_ENB (1 = interrupt pin off) */
#define QMC5883L_REG_SET_RESET 0x0B   /* SET/RESET period; the datasheet recommends 0x01 */
#define QMC5883L_REG_CHIP_ID 0x0D     /* reads 0xFF */
#define QMC5883L_CHIP_ID 0xFF
#define QMC5883L_CONTROL1_VALUE 0x09  /* OSR 512 (00), RNG 2 G (00), ODR 100 Hz (10), continuous (01) */
#define QMC5883L_LSB_PER_GAUSS_2 12000 /* sensitivity at +-2 G: 12000 LSB/G (datasheet specifications); 1 G = 100 uT */
#define QMC5883L_RATE_HZ 100

int orient_qmc5883l_open(orient_imu *imu);
int orient_qmc5883l_read(orient_imu *imu, int16_t raw[3], bool *fresh);

#ifdef __cplusplus
}
#endif

#endif
