/* SPDX-License-Identifier: MIT */
/*
 * ahrs_incl.c - inclination: the accelerometer is low-pass filtered in frame I (two first-order stages), where
 * gravity is constant and non-gravity accelerations average out (velocity stays bounded); the rotation a is then
 * set so that the filtered vector points up. Each correction also feeds the in-motion bias loop (ahrs_bias.c).
 */
#include "ahrs_internal.h"
#include "orient/quat.h"
#include "orient/vec3.h"

void ahrs_incl_reset(orient_ahrs *e)
{
    orient_ahrs_incl_state *in = &e->incl;
    in->a = orient_quat_identity();
    in->lp = orient_vec3_make(0, 0, 0);
    in->lp1 = orient_vec3_make(0, 0, 0);
    in->n = 0;
    in->ct = 0;
    in->var = ORIENT_R(1.0);
}

/* rotate a so that the filtered gravity points up: shortest rotation v -> (0, 0, 1); dt: the time since the last
 * correction (for the in-motion bias loop, which runs once warm) */
static void correct(orient_ahrs *e, orient_real dt, bool warm)
{
    orient_ahrs_incl_state *in = &e->incl;
    orient_vec3 u = orient_quat_rotate(in->a, in->lp);
    orient_real u2 = orient_vec3_dot(u, u);
    orient_vec3 v = u2 > ORIENT_EPSILON && u2 < ORIENT_R(1.0) / ORIENT_EPSILON
                        ? orient_vec3_scale(u, ORIENT_R(1.0) / orient_sqrt(u2))
                        : orient_vec3_normalize(u); /* the general way for tiny or huge vectors */
    orient_quat c;
    orient_real cw2 = (v.z + ORIENT_R(1.0)) / 2;
    if (cw2 > ORIENT_EPSILON) {
        orient_real cw = orient_sqrt(cw2);
        orient_real f = ORIENT_R(0.5) / cw;
        c = orient_quat_make(cw, v.y * f, -v.x * f, 0);
    } else {
        c = orient_quat_make(0, 1, 0, 0); /* upside down: any horizontal axis */
    }
    /* c (x) a with c.z = 0; c is a unit quaternion: |a| stays 1 to rounding */
    const orient_quat a = in->a;
    in->a = ahrs_quat_renorm(orient_quat_make(c.w * a.w - c.x * a.x - c.y * a.y, c.w * a.x + c.x * a.w + c.y * a.z,
                                              c.w * a.y - c.x * a.z + c.y * a.w, c.w * a.z + c.x * a.y - c.y * a.x));

    if (warm) {
        ahrs_bias_motion_add(e, c, dt);
    }
}

void ahrs_incl_update(orient_ahrs *e, orient_vec3 acc, orient_real dt)
{
    const orient_ahrs_settings *s = &e->s;
    orient_ahrs_incl_state *in = &e->incl;
    /* acc passed the plausibility limit (|components| <= 1000 m/s^2), so its square cannot overflow */
    orient_real n = orient_sqrt(orient_vec3_dot(acc, acc));
    if (!(n > ORIENT_R(0.0)) || (in->n > 0 && orient_fabs(n - AHRS_GRAVITY) > AHRS_ACC_REJECT)) {
        e->flags |= ORIENT_AHRS_ACC_REJECTED;
        return;
    }
    /* low-pass in frame I; 1/n gain until tau_acc worth of samples have been averaged (fast start) */
    orient_vec3 ai = orient_quat_rotate(e->sd.g, acc);
    /* At rest a body-fixed accelerometer offset tilts the average by itself, while in motion frame I turns it
     * around and the average cancels it; the gyro at rest (bias from the rest estimator) hardly drifts. So at rest
     * the tilt found in motion is kept longer (velocity is zero at rest, so switching the time constant there does
     * not spoil the cancellation of translation; AHRS_TAU_ACC_REST). BROAD 6D mean, with the in-motion bias
     * forgetting time 4 s: 0.522 -> 0.520 deg (also with the output shifted over the dataset's lag: 0.389 -> 0.384);
     * a shorter time constant at rest is worse. */
    orient_real tau = e->rest.rest && AHRS_TAU_ACC_REST > s->tau_acc ? AHRS_TAU_ACC_REST : s->tau_acc;
    orient_real k = ahrs_gain(dt, tau);
    in->n += ORIENT_R(1.0);
    bool warm = k >= ORIENT_R(1.0) / in->n;
    if (!warm) {
        k = ORIENT_R(1.0) / in->n;
    } else {
        in->n = ORIENT_R(1.0) / k; /* cap: the warm-up is over */
    }
    /* two cascaded first-order stages (critically damped second order): a single stage passes v/tau of the
     * velocity change straight through, the cascade's impulse response starts at zero so translation cancels */
    in->lp1 = orient_vec3_add(in->lp1, orient_vec3_scale(orient_vec3_sub(ai, in->lp1), k));
    in->lp = orient_vec3_add(in->lp, orient_vec3_scale(orient_vec3_sub(in->lp1, in->lp), k));

    /* the correction of a, once warm at most every AHRS_INCL_PERIOD: the filtered vector moves by a fraction
     * dt / tau_acc of its error per sample, so a correction every 2 samples at 200-300 Hz lags by one sample of that
     * (the benchmark's family means did not move in the third decimal) */
    in->ct += dt;
    if (!warm || in->ct >= AHRS_INCL_PERIOD) {
        correct(e, in->ct, warm);
        /* the variance below moves with the filter's gain over the interval since the last correction
         * (once per correction: the same relaxation, a fraction of the cost) */
        orient_real kv = warm ? ahrs_gain(in->ct, tau) : k;
        in->ct = 0;
        /* inclination variance (both axes): relaxes (with the filter's gain) to
         *   the filtered direction's noise,
         * + what the non-gravity accelerations leave in the average. The error is e = H2 a with H2 = 1/(1 + s tau)^2
         *   (the cascade), and the two stages differ by lp1 - lp = (H1 - H2) a = tau de/dt; for white accelerations
         *   var(H1 a - H2 a) = var(H1 a) - var(H2 a) = var(H2 a) (Re H1 H2* = |H2|^2), so the stages' squared angle
         *   |lp1 x lp|^2 / |lp|^4 is the error's variance itself; for the bounded velocity of real motion (spectrum
         *   rising with frequency) it is an upper bound,
         * + the error of the horizontal gyro bias: a bias error b turns frame I at b, which the cascade follows with
         *   its ramp lag 2 tau, (2 tau)^2 var(b) per axis */
        orient_vec3 cr = orient_vec3_cross(in->lp1, in->lp);
        orient_real l2 = orient_vec3_dot(in->lp, in->lp);
        orient_real dev2 = l2 > ORIENT_R(0.0) ? orient_vec3_dot(cr, cr) / (l2 * l2) : ORIENT_R(0.0);
        orient_real lag2 = 8 * tau * tau * ahrs_bias_var_mean(e);
        in->var += kv * (s->acc_dir_noise * s->acc_dir_noise + dev2 + lag2 - in->var);
    }
    if (!e->initialized && e->mode == ORIENT_MODE_6D) {
        e->initialized = true;
    }
}
