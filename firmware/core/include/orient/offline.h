/* SPDX-License-Identifier: MIT */
/*
 * orient/offline.h - the offline (non-causal) estimate of a whole recording: every row may use the samples after
 * it as well as before (issue 13). For logs and traces, never for a live stream.
 *
 * Method, with the public estimator API only (orient/ahrs.h, run through orient/batch.h's per-sample rule), the
 * estimator itself running in 6D:
 *  1. bias in hindsight: a forward pass learns the gyro bias over the whole recording; the estimator then forgets
 *     its orientation (orient_ahrs_reset, which keeps the bias) and runs the recording again from the start (its
 *     clock continued, so it sees one increasing stream), so the second forward pass starts with the bias the
 *     whole file gave;
 *  2. the same backward, on its own estimator: time reversed, gyro negated (the rate of sample k+1 carries
 *     sample k+1's orientation back to sample k's), again twice;
 *  3. the two 6D headings have no common reference: the backward one is turned about the vertical by the circular
 *     mean of their difference (weighted by the heading variances);
 *  4. the join: per row, the difference q_b (x) q_f^-1 (world frame) is split into its twist about the vertical
 *     (heading) and the remaining swing (inclination), and each is applied to the forward estimate in the
 *     proportion the two estimates' variances give (w = var_f / (var_f + var_b): the more certain one dominates),
 *     with orient_quat_pow (interp.h). The reported standard deviations are joined with the same
 *     weights (the passes share the samples, so their errors are taken as fully correlated), clamped to pi; the
 *     bias is joined with the inclination weight. A row where only one pass is initialized takes that pass.
 *  5. the inclination in hindsight (VQF offline's pipeline, with a fitted bias): the gyro less the joined bias
 *     is integrated into a frame I (from the joined orientation at the first row), the accelerometer rotated
 *     into it and low-passed zero-phase (second-order Butterworth forward and backward, tau 3 s); each row's
 *     inclination is the rotation that makes the filtered vector vertical. Before that, a constant bias
 *     correction is fitted (Gauss-Newton, until a round moves it by < 1e-4 rad/s, at most 40 rounds): a bias
 *     error e turns frame I by B(t) e (B the integral of the body->I rotation), so the filtered unit vector
 *     drifts by -[c]x F[B](t) e (F: the same low-pass); least squares over the rows, each weighted dt / tau
 *     against the filtered direction's noise (acc_dir_noise) with the prior e ~ N(0, bias_sigma_init^2) for what
 *     the motion does not observe; a round that leaves the filtered direction's spread larger is undone and ends
 *     the fit. The correction is added to the reported bias; the joined heading is kept. One stretch per gap.
 *     This is the 6D result (the reported std is the join's).
 *  6. 9D: the heading from every clean magnetometer sample. The forward pass's heading on the joined inclination
 *     drifts by u . (b - b_hat) (u: the body's up, b_hat: that pass's bias estimate, b: the true bias), so its
 *     correction is d(t) = d0 - U(t) . b + V(t) with U the integral of u and V that of u . b_hat. Field samples
 *     within 6 % of the recording's reference norm and 4 deg of its reference dip (each the centre of the densest
 *     quarter of the recording's values, so a field disturbed most of the time does not move it) each imply d at
 *     their time; (d0, b) are fitted by iteratively reweighted least squares (Tukey weights: a heading pull
 *     inconsistent with the gyro is left out), and the fit's residuals are smoothed zero-phase (5 s) for what a
 *     constant bias does not explain. Through a disturbance the heading follows the gyro with the fitted bias. The
 *     heading std is the spread of the clean samples' headings about the smoothed curve near the row (the global
 *     robust scale where the field is sparse), plus the fit's own uncertainty.
 *     Before that, a field offset fixed to the body (hard iron) is taken out where a sphere fit to all the
 *     recording's field samples clearly explains them (offset >= 5 % of the field, the norm's spread halved);
 *     else the online estimator's gyro-aided hard iron after a forward 9D pass over the whole recording (it needs
 *     no wide range of orientations), where it does not widen the norm's spread and leaves the field's headings
 *     about as consistent with the gyro (the heading fit's robust scale at most 1.25 times).
 * Flags: the forward pass's ORIENT_AHRS_GAP and ORIENT_AHRS_BAD_INPUT (they describe the input row), OR-ed with
 * the state flags (initialized, rest, rejections) of both passes; in 9D MAG_USED on every row once the heading
 * comes from the field, MAG_REJECTED on the field samples the heading fit left out.
 *
 * Memory: no heap; the caller gives the outputs (9 doubles and one uint32_t per sample) and a work area of 16
 * doubles per sample in 6D, 24 in 9D (orient_offline_work_size); about 3 * sizeof(orient_batch) of stack. A whole
 * file at once: 204 B per sample in 6D, 268 B in 9D (a 200 Hz hour: 147 / 193 MB).
 * Cost: 5 estimator passes (6D) and up to 41 rounds of the zero-phase stage (integration, filter, fit: each a fraction
 * of an estimator pass); in 9D, where no sphere fits the field, one more estimator pass (a forward 9D pass, for its
 * hard iron), and the heading fit's passes over the field samples (up to three fits: two to choose the hard iron,
 * one to apply).
 * Deterministic: the same input gives the same output, bit for bit.
 */
#ifndef ORIENT_OFFLINE_H
#define ORIENT_OFFLINE_H

#include <stddef.h>
#include <stdint.h>

#include "orient/ahrs.h"

#ifdef __cplusplus
extern "C" {
#endif

/*
 * n samples, in the arrays of orient_batch_run (orient/batch.h): t[n] (s, increasing), gyr[3n], acc[3n], mag[3n]
 * (row-major; acc and mag may be NULL; a row holding a NaN is "not measured at this sample"; a gyro row with a NaN
 * is a sample that is not integrated, reported as BAD_INPUT). settings NULL: orient_ahrs_default_settings. mode:
 * ORIENT_MODE_6D or ORIENT_MODE_9D.
 * Outputs, all required: quat[4n] (w, x, y, z, body->world ENU), bias[3n] (rad/s), std[2n] (inclination, heading,
 * rad), flags[n]. work: orient_offline_work_size(n, mode) bytes, aligned for double (6D: 16 doubles per sample,
 * 9D: 24).
 * Returns ORIENT_OK, or ORIENT_EINVAL (outputs untouched) for a NULL required array, n == 0, a work area too small,
 * or the gyro mode (which has no reference to smooth towards).
 */
size_t orient_offline_work_size(size_t n, orient_mode mode);
int orient_offline_run(const orient_ahrs_settings *settings, orient_mode mode, size_t n, const double *t,
                       const double *gyr, const double *acc, const double *mag, double *quat, double *bias,
                       double *std, uint32_t *flags, void *work, size_t work_size);

#ifdef __cplusplus
}
#endif

#endif /* ORIENT_OFFLINE_H */
