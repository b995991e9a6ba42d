/* SPDX-License-Identifier: MIT */
/*
 * orient/batch.h - the estimator run over recorded samples: the one per-sample rule shared by `orientd --replay`
 * (firmware/app/replay.c, one trace row at a time) and the in-process Python API (host/src/orient/estimator.py,
 * whole arrays through orient_batch_run), so both give the same numbers for the same samples.
 *
 * The rule (../shared/CONVENTIONS.md, "Replay contract"):
 *  - a sample without a gyroscope reading is not integrated: its row repeats the current estimate, flagged
 *    ORIENT_AHRS_BAD_INPUT; an accelerometer or magnetometer not measured at a sample is simply left out;
 *  - in gyro mode the first sample's orientation is the truth's where the first sample has one (else identity,
 *    or the orientation given with orient_batch_set_quat before the first sample);
 *  - every row reports the estimate after its sample: quaternion (body->world ENU, scalar first), gyro bias (rad/s),
 *    inclination and heading standard deviations (rad) and the sample's ORIENT_AHRS_* flags.
 * An offline (forward-backward) variant belongs next to orient_batch_run, taking the same arrays.
 *
 * Portable C99 like the rest of the core: no heap, no OS; the state is caller-allocated plain data.
 */
#ifndef ORIENT_BATCH_H
#define ORIENT_BATCH_H

#include <stddef.h>
#include <stdint.h>

#include "orient/ahrs.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    orient_ahrs ahrs;
    orient_mode mode;
    long n; /* samples run so far */
} orient_batch;

/* The estimate after one sample. */
typedef struct {
    orient_quat q;
    orient_vec3 bias;
    orient_real incl_std, heading_std;
    uint32_t flags;
} orient_batch_row;

/* Start a run with these settings (NULL: orient_ahrs_default_settings) in this mode. */
void orient_batch_init(orient_batch *b, const orient_ahrs_settings *settings, orient_mode mode);

/* Set the orientation explicitly, q = (w, x, y, z) (gyro mode: the starting orientation where the trace has no
 * truth), normalized; a q of (nearly) zero or non-finite norm is refused: returns -1, nothing changed; else 0. */
int orient_batch_set_quat(orient_batch *b, const double q[4]);

/* One sample at time t; gyr, acc, mag and truth are NULL where not measured. Returns the row to report. */
orient_batch_row orient_batch_step(orient_batch *b, double t, const orient_vec3 *gyr, const orient_vec3 *acc,
                                   const orient_vec3 *mag, const orient_quat *truth);

/*
 * n samples from arrays of double: t[n], gyr[3n], acc[3n], mag[3n], truth[4n] (row-major, one row per sample).
 * acc, mag and truth may be NULL (never measured); a row holding a NaN is "not measured at this sample".
 * Outputs, each may be NULL: quat[4n] (w, x, y, z), bias[3n], std[2n] (inclination, heading), flags[n].
 * Continues from the previous call on the same state (samples may come in several batches).
 */
void orient_batch_run(orient_batch *b, size_t n, const double *t, const double *gyr, const double *acc,
                      const double *mag, const double *truth, double *quat, double *bias, double *std,
                      uint32_t *flags);

/* sizeof(orient_batch) and sizeof(orient_ahrs_settings) of this build, for callers that allocate them through a
 * foreign-function interface (both change with the precision, ORIENT_DOUBLE). */
size_t orient_batch_state_size(void);
size_t orient_batch_settings_size(void);
/* Copy the default settings into s (a buffer of orient_batch_settings_size() bytes). */
void orient_batch_default_settings(orient_ahrs_settings *s);

#ifdef __cplusplus
}
#endif

#endif /* ORIENT_BATCH_H */
