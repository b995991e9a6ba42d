/* SPDX-License-Identifier: MIT */
/*
 * ahrs_internal.h - how the parts of the Orient estimator call each other (private to firmware/core/src/ahrs*.c).
 *
 * One file per concern, each owning one nested state struct of orient_ahrs (orient/ahrs_state.h):
 *   ahrs.c            public API, the per-sample sequence, outputs
 *   ahrs_strapdown.c  gyro integration into frame I (e->sd)
 *   ahrs_rest.c       rest detection (e->rest)
 *   ahrs_incl.c       inclination from the accelerometer low-passed in frame I (e->incl)
 *   ahrs_bias.c       gyro bias at rest and in motion, scale-factor/cross-axis correction (e->bias)
 *   ahrs_heading.c    heading from the magnetometer, magnetic disturbance detection (e->head)
 *   ahrs_hardiron.c   online hard-iron estimation (e->hi)
 * Every function takes the whole estimator (parts read each other's outputs, e.g. the heading needs the
 * inclination) but writes only its own part's state, except where its comment says otherwise.
 */
#ifndef ORIENT_AHRS_INTERNAL_H
#define ORIENT_AHRS_INTERNAL_H

#include <math.h>
#include <stddef.h>

#include "orient/ahrs.h"
#include "orient/quat.h"

/* Fixed model constants (settings before issue 10; none depends on the sensor or was fitted to one dataset
 * alone; the values are the old defaults) */
#define AHRS_TAU_BIAS_VAR ORIENT_R(1.0) /* s; averaging time of the in-motion bias loop's squared disagreement */
/* rad/s; disagreement at which the in-motion bias loop's measurement noise doubles */
#define AHRS_BIAS_MOTION_NOISE ORIENT_R(0.01)
/* rad/s; rate added to the scale loop's normalization (slow motion teaches little) */
#define AHRS_SCALE_MIN_RATE ORIENT_R(2.6)
#define AHRS_TAU_BIAS_REST ORIENT_R(10.0) /* s; slowest time constant of the bias filter at rest */
#define AHRS_REST_TAU ORIENT_R(0.1) /* s; low-pass of gyro and accelerometer for rest detection */
#define AHRS_REST_MIN_T ORIENT_R(0.5) /* s; still this long = rest (also the bias snapshot interval) */
/* m/s^2; | |acc| - g | beyond this: not used for the inclination. Effectively off: the averaging in frame I needs
 * the accelerations to cancel (BROAD trial 18, 6D: 0.60 deg; 6.8 deg with 60, 58 deg with 20) */
#define AHRS_ACC_REJECT ORIENT_R(100.0)
#ifndef AHRS_INCL_PERIOD
#define AHRS_INCL_PERIOD ORIENT_R(0.006) /* s; the inclination correction runs at most this often once warm */
#endif
#define AHRS_MAG_PERIOD ORIENT_R(0.02) /* s; the magnetometer is used at 50 Hz at most */
/* rad/s (20 deg/s); a new field is only counted while turning at least this fast */
#define AHRS_MAG_NEW_MIN_GYR ORIENT_R(0.35)
#define AHRS_HI_PAIR_T ORIENT_R(0.05) /* s; spacing of the hard-iron sample pairs */
#define AHRS_HI_MIN_INFO ORIENT_R(0.3) /* minimum excitation (pivot of the hard-iron normal matrix) */
#define AHRS_HI_MAX ORIENT_R(100.0) /* uT; larger hard-iron estimates are not applied */
#define AHRS_HI_MIN ORIENT_R(3.0) /* uT; smaller ones are not applied (below what the model resolves) */
#define AHRS_HI_RESTART ORIENT_R(15.0) /* uT; a change of the applied estimate beyond this restarts the heading */
/* Settings until the second round of issue 10 (47 -> 28 -> 16), fixed with their old defaults: time constants and
 * thresholds of the model, not figures of a sensor (the figures and behaviour switches stay in orient_ahrs_settings) */
#define AHRS_MAX_GAP ORIENT_R(0.1) /* s; a step longer than this and than AHRS_GAP_STEPS nominal steps is a gap */
#define AHRS_GRAVITY ORIENT_R(9.81) /* m/s^2; only for AHRS_ACC_REJECT (effectively off) */
/* s; the inclination low-pass's time constant at rest (tau_acc where that is longer): a tilt found in motion is
 * kept longer at rest, where a body-fixed accelerometer offset would tilt the average by itself */
#define AHRS_TAU_ACC_REST ORIENT_R(10.0)
/* rad/s (11.5 deg/s); bias estimates and their per-update disagreements are clipped to this (a vertical bias of
 * +-10 deg/s can be learned) */
#define AHRS_BIAS_CLIP ORIENT_R(0.2)
/* s; forgetting time of the in-motion bias filter: its settled time constant in a well-excited direction (faster
 * while the bias is uncertain: about tau * (bias_sigma_motion / bias_sigma_init)^2); with bias_sigma_motion it sets
 * the bias random walk (variance bias_sigma_motion^2 per AHRS_TAU_BIAS_MOTION) */
#define AHRS_TAU_BIAS_MOTION ORIENT_R(4.0)
/* the in-motion bias update runs every this many inclination corrections (at most one per AHRS_INCL_PERIOD): every
 * 21 ms at 285 Hz (5: BROAD 6D 0.522 instead of 0.521 deg, sim 2.508 instead of 2.489) */
#define AHRS_BIAS_DECIM 3
/* weight of the pseudo-measurement that holds the world-vertical bias component (relative to the horizontal ones) */
#define AHRS_BIAS_VERTICAL_FACTOR ORIENT_R(0.1)
#define AHRS_REST_TH_GYR ORIENT_R(0.08) /* rad/s; gyro deviation from its low-pass below this counts as still */
#define AHRS_REST_TH_ACC ORIENT_R(0.8) /* m/s^2; the same for the accelerometer */
/* rad (0.6 deg); the filtered accelerometer turning more than this since the stillness began ends it (a slowly
 * starting rotation; the long run, test_longrun, needs 0.005 .. 0.01) */
#define AHRS_REST_TH_TILT ORIENT_R(0.01)
/* s; a new homogeneous field (stable while turning, failing the tests against the reference) seen this long becomes
 * the reference; a heading innovation inconsistent this long while the field passes widens the heading variance; a
 * field held out this long with a hard iron applied is a new field or a hard iron */
#define AHRS_MAG_NEW_T ORIENT_R(20.0)
#define AHRS_TAU_MAG_REF ORIENT_R(20.0) /* s; adaptation time constant of the reference norm/dip */

/* first-order low-pass gain for a step dt and time constant tau (1 for tau 0): valid for any dt */
static inline orient_real ahrs_gain(orient_real dt, orient_real tau)
{
    return tau > ORIENT_R(0.0) ? dt / (tau + dt) : ORIENT_R(1.0);
}

static inline orient_real ahrs_clamp(orient_real x, orient_real lim)
{
    return x > lim ? lim : (x < -lim ? -lim : x);
}

/* a (x) b from memory, component by component (the hot path's products: the same as orient_quat_mul, without
 * passing the quaternions in packed registers, which costs more shuffles than the product itself) */
static inline orient_quat ahrs_qmul(const orient_quat *pa, const orient_quat *pb)
{
    const orient_real aw = pa->w, ax = pa->x, ay = pa->y, az = pa->z;
    const orient_real bw = pb->w, bx = pb->x, by = pb->y, bz = pb->z;
    orient_quat r;
    r.w = aw * bw - ax * bx - ay * by - az * bz;
    r.x = aw * bx + ax * bw + ay * bz - az * by;
    r.y = aw * by - ax * bz + ay * bw + az * bx;
    r.z = aw * bz + ax * by - ay * bx + az * bw;
    return r;
}

/* h (x) q for a rotation h about z (h.x = h.y = 0: the heading correction, which every update keeps so exactly) */
static inline orient_quat ahrs_qmul_z(const orient_quat *ph, const orient_quat *pq)
{
    const orient_real hw = ph->w, hz = ph->z;
    orient_quat r;
    r.w = hw * pq->w - hz * pq->z;
    r.x = hw * pq->x - hz * pq->y;
    r.y = hw * pq->y + hz * pq->x;
    r.z = hw * pq->z + hz * pq->w;
    return r;
}

/* q / |q| for a product of unit quaternions (|q|^2 - 1 within a few rounding errors): one Newton step for
 * 1/sqrt(|q|^2) about 1, error 3 d^2 / 8 below the rounding; anything else goes the general way */
static inline orient_quat ahrs_quat_renorm(orient_quat q)
{
    orient_real d = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z - ORIENT_R(1.0);
    if (orient_fabs(d) < ORIENT_SQRT_EPSILON) {
        orient_real f = ORIENT_R(1.0) - ORIENT_R(0.5) * d;
        return orient_quat_make(q.w * f, q.x * f, q.y * f, q.z * f);
    }
    return orient_quat_normalize(q);
}

/* atan2(y, x) without the library call (a fifth of its instructions): the octant reduced to [0, 1] and
 * Abramowitz & Stegun 4.4.49 (|error| <= 2e-8 rad there; in float 3.2e-7 rad against atan2f's 2.4e-7, measured on
 * 2e6 angles); zero, NaN and infinite arguments go to the library, and so does everything in double precision
 * (2e-8 rad would be worse than atan2 there) */
static inline orient_real ahrs_atan2(orient_real y, orient_real x)
{
#if ORIENT_DOUBLE
    return orient_atan2(y, x);
#else
    orient_real ax = orient_fabs(x), ay = orient_fabs(y);
    orient_real mx = ax > ay ? ax : ay, mn = ax > ay ? ay : ax;
    if (!(mx > ORIENT_R(0.0)) || !(mx < ORIENT_R(1e30))) {
        return orient_atan2(y, x);
    }
    orient_real a = mn / mx, s = a * a;
    orient_real r =
        a * (ORIENT_R(0.9999993329) +
             s * (ORIENT_R(-0.3332985605) +
                  s * (ORIENT_R(0.1994653599) +
                       s * (ORIENT_R(-0.1390853351) +
                            s * (ORIENT_R(0.0964200441) +
                                 s * (ORIENT_R(-0.0559098861) +
                                      s * (ORIENT_R(0.0218612288) - s * ORIENT_R(0.0040540580))))))));
    if (ay > ax) {
        r = ORIENT_PI / 2 - r;
    }
    if (x < ORIENT_R(0.0)) {
        r = ORIENT_PI - r;
    }
    return y < ORIENT_R(0.0) ? -r : r;
#endif
}

/* rotation matrix (row-major) of a unit quaternion */
void ahrs_quat_to_mat(orient_quat q, orient_real m[9]);

/* strapdown */
void ahrs_strapdown_reset(orient_ahrs *e);
orient_vec3 ahrs_strapdown_rate(const orient_ahrs *e, orient_vec3 gyr); /* bias and M corrected */
void ahrs_strapdown_integrate(orient_ahrs *e, orient_vec3 w, orient_real dt);

/* rest detection; also drives the bias part's rest estimator (ahrs_bias_rest_*) */
void ahrs_rest_init(orient_ahrs *e);
void ahrs_rest_update(orient_ahrs *e, orient_vec3 gyr, const orient_vec3 *acc, orient_real dt);

/* inclination */
void ahrs_incl_reset(orient_ahrs *e);
void ahrs_incl_update(orient_ahrs *e, orient_vec3 acc, orient_real dt);

/* bias */
void ahrs_bias_init(orient_ahrs *e);
void ahrs_bias_reset_motion(orient_ahrs *e); /* forget the in-motion loop's filter state (new orientation) */
/* mean variance of the bias components (uncertainty output; inline: every sample's prediction uses it) */
static inline orient_real ahrs_bias_var_mean(const orient_ahrs *e)
{
    return (e->bias.p[0] + e->bias.p[3] + e->bias.p[5]) / 3;
}
/* The inclination variance both axes together, as output and as the heading filter weighs the field's tilt share:
 * the filter's (incl.var) with the horizontal bias's share taken from what the in-motion loop's innovations show
 * where that is more than its covariance. The loop's innovation is the bias error d seen through the low-passed
 * horizontal rows of R (per axis: bias.var ~ |H2 d_h|^2 / 2); the cascade's tilt error from it is (1 - H2) / s of the
 * drift, 2 tau at a steady drift (the ramp lag, 8 tau^2 bias.var, as ahrs_incl.c has with the covariance). Where the
 * body turns (at W) the rows' low-pass shrinks the innovation by |H2(W)| = 1 / (1 + W^2 tau^2) ~ sqrt(hh) (hh: the
 * rows' mean squared norm) and the error by less: |(1 - H2) / s|^2 / |H2|^2 = tau^2 (4 + W^2 tau^2), so
 * 2 tau^2 (3 + 1 / sqrt(hh)) bias.var (hh floored at 0.01: W tau up to 3). The covariance settles at
 * bias_sigma_motion^2 within seconds whatever the error (VQF's construction), so a phone's turn-on bias of several
 * deg/s is invisible in it; the innovations show it. Translation moves the filtered vector too, and the loop cannot
 * tell that from a drift (its innovation power is then about the stages' squared difference over 2 tau^2, as for a
 * steady drift), so this is the pessimistic reading where the body translates without a bias error (BROAD's
 * translation trials: over-covered). Telling them apart takes the motion's spectrum (a steady drift moves both
 * stages alike, a translation the first far more): per-sample work the cost target leaves no room for (the
 * innovations' mean instead of their power: coverage 86 / 46 / 66 % on BROAD / phones / simulated). */
static inline orient_real ahrs_incl_var_out(const orient_ahrs *e)
{
    orient_real x = e->bias.var - ahrs_bias_var_mean(e);
    if (!(x > ORIENT_R(0.0))) {
        return e->incl.var;
    }
    const orient_real *L = e->bias.lp;
    orient_real hh = (L[0] * L[0] + L[1] * L[1] + L[2] * L[2] + L[3] * L[3] + L[4] * L[4] + L[5] * L[5]) / 2;
    hh = hh > ORIENT_R(0.01) ? hh : ORIENT_R(0.01);
    orient_real tau = e->s.tau_acc;
    return e->incl.var + 2 * tau * tau * (3 + 1 / orient_sqrt(hh)) * x;
}
void ahrs_bias_rest_begin(orient_ahrs *e);
void ahrs_bias_rest_tick(orient_ahrs *e, orient_real dt);
void ahrs_bias_rest_end(orient_ahrs *e);
void ahrs_bias_rest_update(orient_ahrs *e, orient_vec3 gyr_lp, orient_real dt);
/* the in-motion loop's update on the corrections summed since the last one (called by ahrs_bias_motion_add) */
void ahrs_bias_motion_update(orient_ahrs *e);
/* c: the inclination correction just applied (rotation from the old to the new frame, quaternion), over dt; the
 * loop runs every AHRS_BIAS_DECIM corrections (inline: the sum is all most calls do) */
static inline void ahrs_bias_motion_add(orient_ahrs *e, orient_quat c, orient_real dt)
{
    orient_ahrs_bias_state *bs = &e->bias;
    bs->c[0] += 2 * c.x;
    bs->c[1] += 2 * c.y;
    bs->dt += dt;
    if (++bs->count >= AHRS_BIAS_DECIM) {
        ahrs_bias_motion_update(e);
    }
}
/* feed a world-frame correction c_world of the orientation q (applied over dt) back into the bias, time constant tau */
void ahrs_bias_feedback(orient_ahrs *e, orient_quat q, orient_vec3 c_world, orient_real dt, orient_real tau);

/* heading */
void ahrs_heading_init(orient_ahrs *e);
void ahrs_heading_reset(orient_ahrs *e);
void ahrs_heading_update(orient_ahrs *e, orient_vec3 mag, orient_real dt_gyr);
/* the corrected field changed by change (uT, a new hard-iron estimate): learn the reference again, and widen the
 * heading variance by what that change may turn it */
void ahrs_heading_forget_ref(orient_ahrs *e, orient_real change);
void ahrs_heading_restart(orient_ahrs *e);    /* heading unknown again: take it from the next samples */

/* hard iron: updates the estimate from this sample (raw field) */
void ahrs_hardiron_init(orient_ahrs *e);
void ahrs_hardiron_update(orient_ahrs *e, orient_vec3 mag);
void ahrs_hardiron_drop(orient_ahrs *e); /* the hard iron went away: estimate and normal equations forgotten */

#endif
