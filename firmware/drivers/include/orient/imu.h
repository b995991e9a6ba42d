/* SPDX-License-Identifier: MIT */
/*
 * imu.h - one interface over every supported IMU part (drivers in this folder).
 *
 * orient_imu_open identifies the part by WHO_AM_I, resets it, configures range, rate, low-pass filter,
 * data-ready interrupt and FIFO; orient_imu_read drains the FIFO (or the data registers) in bursts and
 * returns samples in SI units in the sensor frame (rad/s, m/s^2, uT). Mounting and calibration are applied
 * by orient/calib (firmware/drivers/calib.h) on top of these samples.
 */
#ifndef ORIENT_IMU_H
#define ORIENT_IMU_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include "orient/types.h"
#include "orient/bus.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    orient_vec3 gyr; /* rad/s, sensor frame */
    orient_vec3 acc; /* m/s^2, sensor frame */
    orient_vec3 mag; /* uT, sensor frame; valid only where has_mag */
    bool has_mag;
    /* Added by the driver engineer (extensions; the fields above keep their meaning): */
    bool has_temp;       /* temp_c valid */
    orient_real temp_c;  /* die temperature, degC */
    bool has_time;       /* time_us valid: the part's own sample timestamp (ICM-42688 FIFO) */
    uint64_t time_us;    /* sensor clock, us, unwrapped from the part's 16-bit counter */
} orient_imu_sample;

/* Raw counts as the part delivered them, before conversion to SI (orient_imu_convert). gyr/acc/mag are
 * in the sensor (accelerometer/gyroscope) frame: a magnetometer with other axes is remapped, not scaled. */
typedef struct {
    int16_t gyr[3], acc[3], mag[3];
    int16_t temp;
    bool has_mag, has_temp, has_time;
    uint64_t time_us;
} orient_imu_raw;

/* Magnetometer behind or beside the IMU. AUTO: the part's own (AK8963 in an MPU-9250), else the first
 * external one that answers: LIS3MDL at 0x1C/0x1E, then QMC5883L at 0x0D. */
typedef enum {
    ORIENT_MAG_AUTO = 0,
    ORIENT_MAG_NONE,
    ORIENT_MAG_AK8963,
    ORIENT_MAG_LIS3MDL,
    ORIENT_MAG_QMC5883L
} orient_mag_part;

/* Health counters, cumulative since orient_imu_open. */
typedef struct {
    uint32_t samples;        /* samples returned */
    uint32_t overflows;      /* FIFO overflows seen (data lost) */
    uint32_t bus_errors;     /* failed transfers, retried ones included */
    uint32_t resets;         /* times the part was found reset (power-on defaults) and configured again */
    uint32_t dropped;        /* words/packets discarded: unpaired, invalid, cut by a failed transfer */
    uint32_t mag_samples;    /* magnetometer samples returned */
    uint32_t mag_overflows;  /* magnetometer readings discarded for sensor overflow (AK8963 HOFL, QMC OVL) */
    uint32_t mag_overruns;   /* magnetometer readings missed (DOR / ZYXOR) */
} orient_imu_stats;

typedef struct {
    orient_real odr_hz;         /* requested output data rate; the driver picks the nearest supported */
    orient_real gyro_range_dps; /* full-scale range, deg/s (flag unit; converted at once) */
    orient_real accel_range_g;  /* full-scale range, g */
    orient_real lpf_hz;         /* requested low-pass bandwidth (0: the part's default for the rate) */
    bool use_fifo;              /* drain the FIFO in bursts instead of reading the data registers */
    bool use_mag;               /* enable the magnetometer (built-in or external) */
    /* Extensions (zero = default): */
    orient_mag_part mag_part;   /* which magnetometer (AUTO: see orient_mag_part) */
    uint8_t mag_addr;           /* its 7-bit address (0: the part's default / probe list) */
    uint16_t max_burst;         /* largest single read, bytes (0: 252); at least one FIFO record */
} orient_imu_config;

/* Parts; orient_imu_part_from_name accepts "mpu6050", "mpu6500", "mpu9250", "lsm6dso", "icm42688". */
typedef enum {
    ORIENT_IMU_NONE = 0,
    ORIENT_IMU_MPU6050,
    ORIENT_IMU_MPU6500,
    ORIENT_IMU_MPU9250,
    ORIENT_IMU_LSM6DSO,
    ORIENT_IMU_ICM42688
} orient_imu_part;

#include "orient/imu_state.h" /* struct orient_imu: immutable config + mutable driver state, no heap */

orient_imu_part orient_imu_part_from_name(const char *name);
const char *orient_imu_part_name(orient_imu_part part);
extern const orient_imu_config orient_imu_default_config;

int orient_imu_open(orient_imu *imu, orient_imu_part part, const orient_bus *bus, uint8_t addr,
                    const orient_imu_config *cfg);
/* Read up to max samples (oldest first) into out; *n is the count read. ORIENT_EOVERFLOW reports a FIFO
 * overflow (the FIFO is reset and the samples read before it are still returned).
 * (Driver notes: with any error the *n samples returned are valid, read before it. On ORIENT_EOVERFLOW they
 * are the newest ones, contiguous up to the read (LSM6DSO continuous mode, ICM-42688 stream mode); the
 * MPU family keeps its oldest records when full, so it returns none. ORIENT_EBUS: a transfer
 * failed ORIENT_DRV_TRIES times, or a FIFO burst failed (the FIFO is then reset). ORIENT_ESTATE: the part
 * had reset itself to power-on defaults; it has been configured again (stats.resets counts it) and the
 * next reads go on normally. A magnetometer reading, when fresh, rides on the newest sample (has_mag).) */
int orient_imu_read(orient_imu *imu, orient_imu_sample *out, size_t max, size_t *n);
/* Actual output data rate (Hz) the part was configured to. */
orient_real orient_imu_rate(const orient_imu *imu);
void orient_imu_close(orient_imu *imu);

/* ---- Extensions (driver engineer) ---- */
/* Raw counts (oldest first), as orient_imu_read but unconverted. Same errors. */
int orient_imu_read_raw(orient_imu *imu, orient_imu_raw *out, size_t max, size_t *n);
/* Raw counts -> SI (rad/s, m/s^2, uT, degC) with the scales the part was configured to. */
orient_imu_sample orient_imu_convert(const orient_imu *imu, const orient_imu_raw *raw);
/* Actual configuration after open: ranges, low-pass bandwidth (Hz), magnetometer and its rate. */
orient_real orient_imu_gyro_range_dps(const orient_imu *imu);
orient_real orient_imu_accel_range_g(const orient_imu *imu);
orient_real orient_imu_lpf_hz(const orient_imu *imu);
orient_mag_part orient_imu_mag_part(const orient_imu *imu);
orient_real orient_imu_mag_rate(const orient_imu *imu);
const char *orient_mag_part_name(orient_mag_part part);
const orient_imu_stats *orient_imu_get_stats(const orient_imu *imu);
/* One static line on where the last failed open or read went wrong ("IMU: WHO_AM_I is not the requested
 * part", "magnetometer: none answered", ...), "" when none; for messages next to orient_strerror(rc). */
const char *orient_imu_error_detail(const orient_imu *imu);
/* Wait (bounded) for a rising edge of the data-ready line, polling read_line (1 high, 0 low, <0 error)
 * every poll_us through the bus delay. ORIENT_ETIMEOUT when no edge comes within timeout_us, e.g. a
 * line stuck high or low (*level_out, if not NULL, tells which level it was stuck at). For boards
 * without edge events (microcontrollers, the simulator); the Linux port uses kernel edge events. */
int orient_imu_wait_drdy(orient_imu *imu, int (*read_line)(void *ctx), void *ctx, uint32_t poll_us,
                         uint32_t timeout_us, int *level_out);

#ifdef __cplusplus
}
#endif

#endif
