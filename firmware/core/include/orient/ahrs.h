/* SPDX-License-Identifier: MIT */
/*
 * orient/ahrs.h - the Orient attitude estimator (strapdown integration + 6D/9D fusion).
 *
 * Output: q maps body vectors to the world frame, ENU, heading referenced to magnetic north (+y).
 * Input units: t in s (timestamps; dt is taken from their differences), gyro rad/s, accelerometer m/s^2,
 * magnetometer uT (any consistent unit works for the magnetometer; only its direction and norm changes matter).
 * The state is one struct of fixed size; no heap.
 *
 * (This header is the contract used by orientd and the replay tool; the estimator owns its internals.)
 */
#ifndef ORIENT_AHRS_H
#define ORIENT_AHRS_H

#include <stdbool.h>
#include <stdint.h>
#include "orient/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    ORIENT_MODE_GYRO = 0, /* integrate the gyroscope only */
    ORIENT_MODE_6D = 1,   /* gyroscope + accelerometer */
    ORIENT_MODE_9D = 2    /* gyroscope + accelerometer + magnetometer */
} orient_mode;

/* Status flags returned by orient_ahrs_update and orient_ahrs_flags. */
enum {
    ORIENT_AHRS_INITIALIZED = 1u << 0,  /* the orientation has been initialized */
    ORIENT_AHRS_REST = 1u << 1,         /* the sensor is at rest */
    ORIENT_AHRS_ACC_REJECTED = 1u << 2, /* accelerometer rejected (non-gravity acceleration) */
    ORIENT_AHRS_MAG_REJECTED = 1u << 3, /* magnetometer rejected (magnetic disturbance) */
    ORIENT_AHRS_MAG_USED = 1u << 4,     /* heading is magnetometer-referenced */
    ORIENT_AHRS_GAP = 1u << 5,          /* this sample followed a gap (several nominal steps, at least 0.1 s);
                                         * not integrated, the uncertainty widened */
    ORIENT_AHRS_BAD_INPUT = 1u << 6     /* a value was non-finite or implausible, or the time not increasing.
                                         * Time or gyro bad: the sample is ignored (state untouched); accelerometer
                                         * (beyond 1000 m/s^2) or magnetometer (beyond 10000 uT) bad: that reading is
                                         * left out, the rest of the sample is used */
};

#include "orient/ahrs_state.h" /* orient_ahrs_settings and orient_ahrs (the state struct) */

/* Defaults that work across sensors and rates without tuning. */
extern const orient_ahrs_settings orient_ahrs_default_settings;

void orient_ahrs_init(orient_ahrs *ahrs, const orient_ahrs_settings *settings, orient_mode mode);
/* Forget the orientation (re-initialize from the next accelerometer/magnetometer samples); keeps the bias. */
void orient_ahrs_reset(orient_ahrs *ahrs);
/* Set the orientation explicitly (used by --mode gyro to start from the truth). */
void orient_ahrs_set_quat(orient_ahrs *ahrs, orient_quat q);
/* Rotate the world frame about +z so that the current heading becomes zero. */
void orient_ahrs_zero_heading(orient_ahrs *ahrs);
void orient_ahrs_set_mode(orient_ahrs *ahrs, orient_mode mode);

/*
 * One sample. acc and/or mag may be NULL when not measured at this sample (a slower magnetometer, a gap).
 * Returns the status flags (ORIENT_AHRS_*) for this sample.
 */
uint32_t orient_ahrs_update(orient_ahrs *ahrs, double t, orient_vec3 gyr, const orient_vec3 *acc,
                            const orient_vec3 *mag);
/*
 * The same with the step dt (s) since the previous sample instead of a time stamp (no double arithmetic, for an
 * MCU that knows its sample period); dt is ignored on the first sample after init. Both share one code path.
 */
uint32_t orient_ahrs_update_dt(orient_ahrs *ahrs, orient_real dt, orient_vec3 gyr, const orient_vec3 *acc,
                               const orient_vec3 *mag);

orient_quat orient_ahrs_quat(const orient_ahrs *ahrs);
/* Estimated gyro bias, rad/s (already subtracted from the rates the estimator integrates). */
orient_vec3 orient_ahrs_bias(const orient_ahrs *ahrs);
/* Estimated gyro correction matrix M (row-major 3x3): the estimator integrates u + M u with u = gyr - bias, so
 * M is minus the sensor's relative scale-factor (diagonal) and cross-axis (off-diagonal) errors, to first order. */
void orient_ahrs_gyro_correction(const orient_ahrs *ahrs, orient_real m[9]);
/* Standard deviations (rad) of the inclination and heading errors of the current estimate: incl_std is the RMS of
 * the tilt error's magnitude (both horizontal axes together, each with incl_std^2 / 2), heading_std that of the
 * rotation error about the vertical. Finite and at most pi. */
void orient_ahrs_uncertainty(const orient_ahrs *ahrs, orient_real *incl_std, orient_real *heading_std);
uint32_t orient_ahrs_flags(const orient_ahrs *ahrs);

#ifdef __cplusplus
}
#endif

#endif
