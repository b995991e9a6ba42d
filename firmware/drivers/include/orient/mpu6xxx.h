/* SPDX-License-Identifier: MIT */
/*
 * mpu6xxx.h - InvenSense MPU-6050 / MPU-6500 / MPU-9250 (accelerometer + gyroscope; the MPU-9250's AK8963
 * magnetometer is ak8963.h, reached through the I2C bypass).
 *
 * Sources: "MPU-6000 and MPU-6050 Register Map and Descriptions" rev 4.2 (RM-6050), "MPU-9250 Register Map
 * and Descriptions" rev 1.6 (RM-9250; the MPU-6500 map is the same register set without the magnetometer),
 * and the MPU-9250 Product Specification rev 1.1 (PS-9250). Registers are cited by number as the maps
 * are organised. All multi-byte sensor registers are big-endian (high byte first).
 */
#ifndef ORIENT_MPU6XXX_H
#define ORIENT_MPU6XXX_H

#include "orient/imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MPU_ADDR_DEFAULT 0x68      /* AD0 low; 0x69 with AD0 high (PS-9250, I2C interface) */

#define MPU_REG_SMPLRT_DIV 0x19    /* reg 25: sample rate = internal rate / (1 + SMPLRT_DIV) */
#define MPU_REG_CONFIG 0x1A        /* reg 26: [6] FIFO_MODE (6500/9250 only), [2:0] DLPF_CFG */
#define MPU_CONFIG_FIFO_MODE 0x40  /* RM-9250 reg 26: 1 = when full, further writes are dropped */
#define MPU_REG_GYRO_CONFIG 0x1B   /* reg 27: [4:3] FS_SEL 250/500/1000/2000 dps; 9250 [1:0] FCHOICE_B = 0 */
#define MPU_REG_ACCEL_CONFIG 0x1C  /* reg 28: [4:3] AFS_SEL 2/4/8/16 g */
#define MPU_REG_ACCEL_CONFIG2 0x1D /* RM-9250 reg 29: [3] ACCEL_FCHOICE_B = 0, [2:0] A_DLPFCFG */
#define MPU_REG_FIFO_EN 0x23       /* reg 35: [7] TEMP [6] XG [5] YG [4] ZG [3] ACCEL */
#define MPU_FIFO_EN_GYRO_ACCEL 0x78
#define MPU_REG_INT_PIN_CFG 0x37   /* reg 55: [7] INT_LEVEL(1=active low) [5] LATCH_INT_EN [4] INT_RD_CLEAR [1] I2C_BYPASS_EN */
#define MPU_INT_PIN_LATCH 0x20
#define MPU_INT_PIN_BYPASS 0x02
#define MPU_REG_INT_ENABLE 0x38    /* reg 56: [4] FIFO_OFLOW_EN [0] DATA_RDY_EN (RAW_RDY_EN on 9250) */
#define MPU_INT_FIFO_OFLOW 0x10
#define MPU_INT_DATA_RDY 0x01
#define MPU_REG_INT_STATUS 0x3A    /* reg 58: same bits as INT_ENABLE; cleared by reading it */
#define MPU_REG_ACCEL_XOUT_H 0x3B  /* regs 59-64 accel, 65-66 temp, 67-72 gyro: 14 bytes, big-endian */
#define MPU_REG_USER_CTRL 0x6A     /* reg 106: [6] FIFO_EN [5] I2C_MST_EN [2] FIFO_RESET (self-clearing) */
#define MPU_USER_FIFO_EN 0x40
#define MPU_USER_FIFO_RESET 0x04
#define MPU_REG_PWR_MGMT_1 0x6B    /* reg 107: [7] DEVICE_RESET [6] SLEEP [2:0] CLKSEL */
#define MPU_PWR1_DEVICE_RESET 0x80
#define MPU_PWR1_SLEEP 0x40
#define MPU_PWR1_CLK_PLL 0x01      /* 6050: PLL with X gyro reference; 6500/9250: auto-select PLL */
#define MPU_REG_PWR_MGMT_2 0x6C    /* reg 108: 0 = every axis on */
#define MPU_REG_FIFO_COUNTH 0x72   /* regs 114-115: bytes in the FIFO, big-endian */
#define MPU_REG_FIFO_R_W 0x74      /* reg 116: FIFO data; a burst read pops bytes, the address stays */
#define MPU_REG_WHO_AM_I 0x75      /* reg 117 */

#define MPU_WHOAMI_6050 0x68       /* RM-6050 reg 117 (also the MPU-6000) */
#define MPU_WHOAMI_6500 0x70       /* MPU-6500 register map, reg 117 */
#define MPU_WHOAMI_9250 0x71       /* RM-9250 reg 117 */
#define MPU_WHOAMI_9255 0x73       /* MPU-9255 (same register set as the 9250) */

#define MPU_FIFO_BYTES_6050 1024   /* MPU-6000/6050 Product Specification: 1024-byte FIFO */
#define MPU_FIFO_BYTES_6500 512    /* PS-9250 and MPU-6500 Product Specification: 512-byte FIFO */
#define MPU_SAMPLE_BYTES 12        /* FIFO record with FIFO_EN = 0x78: accel xyz then gyro xyz */

int orient_mpu6xxx_open(orient_imu *imu);
int orient_mpu6xxx_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n);

#ifdef __cplusplus
}
#endif

#endif
