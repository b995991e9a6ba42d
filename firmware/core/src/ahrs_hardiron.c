/* SPDX-License-Identifier: MIT */
/*
 * ahrs_hardiron.c - online hard-iron estimation: a magnetized part that turns with the sensor adds a constant
 * body-frame vector to the magnetometer. Estimated from gyro-aided pairs of samples (below); the estimate is
 * subtracted from the magnetometer before the heading part sees it.
 */
#include "ahrs_internal.h"
#include "orient/quat.h"
#include "orient/vec3.h"

void ahrs_hardiron_init(orient_ahrs *e)
{
    orient_ahrs_hardiron_state *hi = &e->hi;
    ahrs_hardiron_drop(e); /* no estimate, no normal equations, no reference sample */
    hi->ref_u = orient_vec3_make(0, 0, 0);
    hi->delay = 0;
    hi->ref_p = orient_vec3_make(0, 0, 0);
    hi->ref_g = orient_quat_identity();
    hi->since = 0;
}

/*
 * Online hard-iron estimation aided by the gyroscope. With m = R^T m_w + b (b fixed in the body) and g the
 * gyro-only rotation into the almost-inertial frame I, p = g m = c + R_g b with c constant, so two samples give
 * p2 - p1 = (R2 - R1) b: three linear equations in b that need no knowledge of heading, and in which any
 * homogeneous field (even a disturbed one that stays put) cancels. The normal equations are accumulated with
 * exponential forgetting, one pair every hi_pair_t, and solved when the rotation has excited all axes.
 * (Same principle as Troni & Whitcomb 2019, "Field sensor bias calibration with angular-rate sensors",
 * doi:10.1109/TCST.2018.2810811, in a windowed least-squares form.)
 */
void ahrs_hardiron_update(orient_ahrs *e, orient_vec3 mag)
{
    const orient_ahrs_settings *s = &e->s;
    orient_ahrs_hardiron_state *hi = &e->hi;
    orient_real span = hi->since;
    if (hi->have_ref && span < AHRS_HI_PAIR_T) {
        return; /* between pairs: nothing to do */
    }
    orient_vec3 p = orient_quat_rotate(e->sd.g, mag);
    /* u: what a delay of the magnetometer against the gyro adds to p per second of delay; m(t - tau) ~
     * m + tau w x m, so the delay joins b as a fourth unknown and cannot masquerade as a hard iron */
    orient_vec3 u = orient_quat_rotate(e->sd.g, orient_vec3_cross(e->sd.last_w, mag));
    if (!hi->have_ref) {
        hi->ref_p = p;
        hi->ref_u = u;
        hi->ref_g = e->sd.g;
        hi->since = 0;
        hi->have_ref = true;
        return;
    }
    orient_real r1[9], d[9];
    ahrs_quat_to_mat(hi->ref_g, r1);
    ahrs_quat_to_mat(e->sd.g, d);
    for (int i = 0; i < 9; i++) {
        d[i] -= r1[i];
    }
    orient_vec3 dp = orient_vec3_sub(p, hi->ref_p), du = orient_vec3_sub(u, hi->ref_u);
    hi->ref_p = p;
    hi->ref_u = u;
    hi->ref_g = e->sd.g;
    hi->since = 0;
    if (span > ORIENT_R(4.0) * AHRS_HI_PAIR_T) {
        return; /* too long apart (gap, missing magnetometer): frame I may have drifted */
    }
    orient_real lam = ORIENT_R(1.0) - ahrs_gain(span, s->tau_hi);
    /* unknowns x = (delay, bx, by, bz); row j of the model: dp_j = du_j delay + D_j b */
    const orient_real dpv[3] = {dp.x, dp.y, dp.z}, duv[3] = {du.x, du.y, du.z};
    /* packed symmetric 4x4, row-major upper triangle: 00 01 02 03 11 12 13 22 23 33; summed in locals (the state's
     * two arrays could alias for the compiler) */
    orient_real A[10], y[4];
    for (int i = 0; i < 10; i++) {
        A[i] = hi->A[i] * lam;
    }
    for (int i = 0; i < 4; i++) {
        y[i] = hi->y[i] * lam;
    }
    for (int j = 0; j < 3; j++) {
        const orient_real r0 = duv[j], r1j = d[3 * j], r2 = d[3 * j + 1], r3 = d[3 * j + 2], pj = dpv[j];
        A[0] += r0 * r0;
        A[1] += r0 * r1j;
        A[2] += r0 * r2;
        A[3] += r0 * r3;
        A[4] += r1j * r1j;
        A[5] += r1j * r2;
        A[6] += r1j * r3;
        A[7] += r2 * r2;
        A[8] += r2 * r3;
        A[9] += r3 * r3;
        y[0] += r0 * pj;
        y[1] += r1j * pj;
        y[2] += r2 * pj;
        y[3] += r3 * pj;
    }
    for (int i = 0; i < 10; i++) {
        hi->A[i] = A[i];
    }
    for (int i = 0; i < 4; i++) {
        hi->y[i] = y[i];
    }
    /* Cholesky solve, written out (L row-major lower triangle: lnm; pivots d0..d3); each b pivot must show enough
     * rotation about every axis (excitation) */
    orient_real d0 = A[0];
    if (!(d0 > ORIENT_EPSILON)) {
        return;
    }
    d0 = orient_sqrt(d0);
    const orient_real l10 = A[1] / d0, l20 = A[2] / d0, l30 = A[3] / d0;
    orient_real d1 = A[4] - l10 * l10;
    if (!(d1 > AHRS_HI_MIN_INFO)) {
        return;
    }
    d1 = orient_sqrt(d1);
    const orient_real l21 = (A[5] - l20 * l10) / d1, l31 = (A[6] - l30 * l10) / d1;
    orient_real d2 = A[7] - l20 * l20 - l21 * l21;
    if (!(d2 > AHRS_HI_MIN_INFO)) {
        return;
    }
    d2 = orient_sqrt(d2);
    const orient_real l32 = (A[8] - l30 * l20 - l31 * l21) / d2;
    orient_real d3 = A[9] - l30 * l30 - l31 * l31 - l32 * l32;
    if (!(d3 > AHRS_HI_MIN_INFO)) {
        return;
    }
    d3 = orient_sqrt(d3);
    orient_real z[4];
    z[0] = y[0] / d0; /* L z = y */
    z[1] = (y[1] - l10 * z[0]) / d1;
    z[2] = (y[2] - l20 * z[0] - l21 * z[1]) / d2;
    z[3] = (y[3] - l30 * z[0] - l31 * z[1] - l32 * z[2]) / d3;
    z[3] = z[3] / d3; /* L^T x = z */
    z[2] = (z[2] - l32 * z[3]) / d2;
    z[1] = (z[1] - l21 * z[2] - l31 * z[3]) / d1;
    z[0] = (z[0] - l10 * z[1] - l20 * z[2] - l30 * z[3]) / d0;
    orient_vec3 bb = orient_vec3_make(z[1], z[2], z[3]);
    orient_real nb = orient_vec3_norm(bb);
    if (nb <= AHRS_HI_MAX) {
        orient_vec3 applied = nb >= AHRS_HI_MIN ? bb : orient_vec3_make(0, 0, 0);
        if (orient_vec3_norm(orient_vec3_sub(applied, hi->b)) > AHRS_HI_MIN) {
            /* the corrected field's norm and dip change: learn the reference again (from the next stable field) */
            ahrs_heading_forget_ref(e, orient_vec3_norm(orient_vec3_sub(applied, hi->b)));
            /* and the heading, where it was referenced to the uncorrected field (the field not rejected: see
             * ahrs_heading_forget_ref): average it afresh (fast start) when the change is large enough to have
             * turned it by degrees */
            if (orient_vec3_norm(orient_vec3_sub(applied, hi->b)) > AHRS_HI_RESTART && !e->head.dist) {
                ahrs_heading_restart(e);
            }
        }
        hi->b = applied;
        hi->delay = z[0];
    }
}

/* the hard iron went away (ahrs_heading.c's test): no estimate applied, and the normal equations, which describe
 * it, forgotten (the next pairs learn what is there now) */
void ahrs_hardiron_drop(orient_ahrs *e)
{
    orient_ahrs_hardiron_state *hi = &e->hi;
    hi->b = orient_vec3_make(0, 0, 0);
    for (int i = 0; i < 10; i++) {
        hi->A[i] = 0;
    }
    for (int i = 0; i < 4; i++) {
        hi->y[i] = 0;
    }
    hi->have_ref = false;
}
