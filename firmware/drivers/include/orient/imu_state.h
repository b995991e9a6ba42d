/* SPDX-License-Identifier: MIT */
/*
 * imu_state.h - struct orient_imu: what orient_imu_open decided (immutable afterwards) kept apart from what
 * changes while reading (mutable state). Fixed size, no heap; a caller owns the storage.
 * Included by imu.h (it needs the types declared there); do not include it on its own.
 */
#ifndef ORIENT_IMU_STATE_H
#define ORIENT_IMU_STATE_H

#ifdef __cplusplus
extern "C" {
#endif

#ifndef ORIENT_IMU_H
#error "include imu.h, not imu_state.h"
#endif

/* Set once by orient_imu_open; read-only afterwards. */
typedef struct {
    orient_bus bus;              /* copy of the caller's bus */
    uint8_t addr;                /* 7-bit address of the IMU */
    orient_imu_part part;        /* requested part */
    uint8_t whoami;              /* identification byte the part answered */
    orient_imu_config cfg;       /* requested configuration */
    orient_real odr_hz;          /* actual output data rate */
    orient_real gyro_range_dps;  /* actual ranges */
    orient_real accel_range_g;
    orient_real lpf_hz;          /* actual low-pass bandwidth (accelerometer/gyro, part-specific) */
    orient_real gyro_scale;      /* rad/s per LSB */
    orient_real accel_scale;     /* m/s^2 per LSB */
    orient_real temp_scale;      /* degC per LSB */
    orient_real temp_offset;     /* degC at raw 0 */
    uint16_t record_bytes;       /* bytes per FIFO record (sample / word / packet) */
    uint16_t fifo_bytes;         /* FIFO capacity in bytes */
    uint16_t burst;              /* bytes per FIFO burst (whole records) */
    uint8_t check_reg;           /* register read back to detect a part that reset itself ... */
    uint8_t check_val;           /* ... and the value written there */
    uint8_t variant;             /* MPU family: which of 6050/6500/9250 the WHO_AM_I says */
    orient_mag_part mag_part;    /* NONE when no magnetometer is used */
    uint8_t mag_addr;
    orient_real mag_scale[3];    /* uT per LSB, per axis (AK8963: with fuse-ROM sensitivity adjustment) */
    orient_real mag_rate_hz;
} orient_imu_fixed;

/* Changes while reading. */
typedef struct {
    bool open;
    const char *detail;          /* static text on the last failure (orient_imu_error_detail) */
    orient_imu_stats stats;
    bool mag_pending;            /* a fresh magnetometer reading not yet attached to a sample */
    int16_t mag_raw[3];
    /* LSM6DSO: tagged FIFO words are paired into samples by their TAG_CNT time slot. */
    bool lsm_have_g, lsm_have_a;
    uint8_t lsm_cnt_g, lsm_cnt_a;
    int16_t lsm_g[3], lsm_a[3];
    /* ICM-42688: the 16-bit FIFO timestamp unwrapped into a 64-bit count of us. */
    bool ts_valid;
    uint16_t ts_last;
    uint64_t ts_us;
} orient_imu_state;

struct orient_imu {
    orient_imu_fixed fixed;
    orient_imu_state state;
};
typedef struct orient_imu orient_imu;

#ifdef __cplusplus
}
#endif

#endif
