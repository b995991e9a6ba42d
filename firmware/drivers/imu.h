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
#include "bus.h"

typedef struct {
    orient_vec3 gyr; /* rad/s, sensor frame */
    orient_vec3 acc; /* m/s^2, sensor frame */
    orient_vec3 mag; /* uT, sensor frame; valid only where has_mag */
    bool has_mag;
} orient_imu_sample;

typedef struct {
    orient_real odr_hz;         /* requested output data rate; the driver picks the nearest supported */
    orient_real gyro_range_dps; /* full-scale range, deg/s (flag unit; converted at once) */
    orient_real accel_range_g;  /* full-scale range, g */
    orient_real lpf_hz;         /* requested low-pass bandwidth (0: the part's default for the rate) */
    bool use_fifo;              /* drain the FIFO in bursts instead of reading the data registers */
    bool use_mag;               /* enable the magnetometer (built-in or external) */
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

#include "imu_state.h" /* struct orient_imu: immutable config + mutable driver state, no heap */

orient_imu_part orient_imu_part_from_name(const char *name);
const char *orient_imu_part_name(orient_imu_part part);
extern const orient_imu_config orient_imu_default_config;

int orient_imu_open(orient_imu *imu, orient_imu_part part, const orient_bus *bus, uint8_t addr,
                    const orient_imu_config *cfg);
/* Read up to max samples (oldest first) into out; *n is the count read. ORIENT_EOVERFLOW reports a FIFO
 * overflow (the FIFO is reset and the samples read before it are still returned). */
int orient_imu_read(orient_imu *imu, orient_imu_sample *out, size_t max, size_t *n);
/* Actual output data rate (Hz) the part was configured to. */
orient_real orient_imu_rate(const orient_imu *imu);
void orient_imu_close(orient_imu *imu);

#endif
