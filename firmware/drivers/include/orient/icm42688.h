/* SPDX-License-Identifier: MIT */
/*
 * icm42688.h - TDK InvenSense ICM-42688-P accelerometer + gyroscope. Source: ICM-42688-P datasheet
 * DS-000347 (rev 1.6): the "Register map" and "User bank 0 register descriptions" sections (cited by
 * register name), the "FIFO" section (packet structure) and tables 1-2 (sensitivities). Sensor data and
 * FIFO_COUNT are big-endian by default (INTF_CONFIG0 SENSOR_DATA_ENDIAN / FIFO_COUNT_ENDIAN = 1).
 *
 * The FIFO packet 3 carries the part's own ODR timestamp (16 bits, 1 us or 16 us per count); the driver
 * unwraps it into orient_imu_sample.time_us: a sensor clock independent of the host's, which is what makes
 * this part's timing good. Unwrapping needs consecutive packets less than one wrap apart (65.5 ms at 1 us,
 * 1.05 s at 16 us resolution; the driver uses 16 us below 50 Hz). Across a gap (FIFO overflow or flush)
 * time_us stays monotonic but may miss whole wraps of the counter.
 */
#ifndef ORIENT_ICM42688_H
#define ORIENT_ICM42688_H

#include "orient/imu.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ICM42688_ADDR_DEFAULT 0x68      /* AP_AD0 low; 0x69 high */
#define ICM42688_REG_DEVICE_CONFIG 0x11 /* [0] SOFT_RESET_CONFIG; wait 1 ms after it */
#define ICM42688_REG_INT_CONFIG 0x14    /* [2] INT1_MODE (1 latched), [1] INT1_DRIVE (1 push-pull), [0] INT1_POLARITY (1 high) */
#define ICM42688_REG_FIFO_CONFIG 0x16   /* [7:6] FIFO_MODE: 00 bypass, 01 stream-to-FIFO, 1x stop-on-full */
#define ICM42688_FIFO_STREAM 0x40
#define ICM42688_REG_TEMP_DATA1 0x1D    /* 0x1D-0x1E temp, 0x1F-0x24 accel, 0x25-0x2A gyro (big-endian) */
#define ICM42688_REG_INT_STATUS 0x2D    /* [4] RESET_DONE [3] DATA_RDY [1] FIFO_FULL; cleared on read */
#define ICM42688_INT_DATA_RDY 0x08
#define ICM42688_INT_FIFO_FULL 0x02
#define ICM42688_REG_FIFO_COUNTH 0x2E   /* 0x2E-0x2F: bytes (FIFO_COUNT_REC = 0) */
#define ICM42688_REG_FIFO_DATA 0x30     /* burst reads pop bytes; the address stays */
#define ICM42688_REG_SIGNAL_PATH_RESET 0x4B /* [1] FIFO_FLUSH */
#define ICM42688_FIFO_FLUSH 0x02
#define ICM42688_REG_INTF_CONFIG0 0x4C  /* [5] FIFO_COUNT_ENDIAN [4] SENSOR_DATA_ENDIAN (1 = big), [6] FIFO_COUNT_REC */
#define ICM42688_REG_PWR_MGMT0 0x4E     /* [3:2] GYRO_MODE, [1:0] ACCEL_MODE: 11 = low noise */
#define ICM42688_PWR_LN 0x0F
#define ICM42688_REG_GYRO_CONFIG0 0x4F  /* [7:5] GYRO_FS_SEL (0 = 2000 dps .. 7 = 15.6 dps), [3:0] GYRO_ODR */
#define ICM42688_REG_ACCEL_CONFIG0 0x50 /* [7:5] ACCEL_FS_SEL (0 = 16 g .. 3 = 2 g), [3:0] ACCEL_ODR */
#define ICM42688_REG_GYRO_ACCEL_CONFIG0 0x52 /* [7:4] ACCEL_UI_FILT_BW, [3:0] GYRO_UI_FILT_BW: ODR/2..ODR/40 */
#define ICM42688_REG_TMST_CONFIG 0x54   /* [3] TMST_RES (1 = 16 us), [2] TMST_DELTA_EN, [0] TMST_EN */
#define ICM42688_REG_FIFO_CONFIG1 0x5F  /* [2] TEMP [1] GYRO [0] ACCEL into the FIFO */
#define ICM42688_REG_INT_CONFIG1 0x64   /* [4] INT_ASYNC_RESET must be 0 for proper INT pin operation */
#define ICM42688_REG_INT_SOURCE0 0x65   /* [3] UI_DRDY_INT1_EN, [1] FIFO_FULL_INT1_EN */
#define ICM42688_INT1_DRDY 0x08
#define ICM42688_REG_WHO_AM_I 0x75      /* reads 0x47 */
#define ICM42688_WHOAMI 0x47
#define ICM42688_REG_BANK_SEL 0x76
#define ICM42688_PACKET_BYTES 16        /* packet 3: header, accel 6, gyro 6, temp 1, timestamp 2 */
#define ICM42688_HEADER_EMPTY 0x80      /* HEADER_MSG: FIFO empty */
#define ICM42688_HEADER_P3 0x68         /* HEADER_ACCEL | HEADER_GYRO | HEADER_TIMESTAMP_FSYNC = 10 (ODR timestamp) */
#define ICM42688_FIFO_BYTES 2048        /* 2 KB FIFO */

int orient_icm42688_open(orient_imu *imu);
int orient_icm42688_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n);

#ifdef __cplusplus
}
#endif

#endif
