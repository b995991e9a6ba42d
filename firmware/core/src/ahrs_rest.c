/* SPDX-License-Identifier: MIT */
/*
 * ahrs_rest.c - rest detection: the gyro and accelerometer stay close to their low-passes (and gravity stays
 * where it was when the stillness began) for rest_min_t. While at rest the bias part averages the gyro
 * (ahrs_bias_rest_update); its snapshots undo what a slowly starting motion taught it (ahrs_bias_rest_end).
 */
#include "ahrs_internal.h"
#include "orient/vec3.h"

#define REST_MAX_RATE ORIENT_R(0.09) /* rad/s, 5.2 deg/s: the largest MEMS turn-on bias (MPU-9250: +-5 deg/s) */

void ahrs_rest_init(orient_ahrs *e)
{
    orient_ahrs_rest_state *r = &e->rest;
    r->gyr_lp = orient_vec3_make(0, 0, 0);
    r->acc_lp = orient_vec3_make(0, 0, 0);
    r->acc_ref = orient_vec3_make(0, 0, 0);
    r->t = 0;
    r->init = false;
    r->rest = false;
}

void ahrs_rest_update(orient_ahrs *e, orient_vec3 gyr, const orient_vec3 *acc, orient_real dt)
{
    orient_ahrs_rest_state *r = &e->rest;
    orient_real k = ahrs_gain(dt, AHRS_REST_TAU);
    bool still;
    if (!r->init) {
        r->gyr_lp = gyr;
        r->acc_lp = acc ? *acc : orient_vec3_make(0, 0, 0);
        r->init = acc != NULL;
        return;
    }
    r->gyr_lp = orient_vec3_add(r->gyr_lp, orient_vec3_scale(orient_vec3_sub(gyr, r->gyr_lp), k));
    orient_vec3 dg = orient_vec3_sub(gyr, r->gyr_lp);
    /* and the low-passed rate must be below REST_MAX_RATE (a slow steady turn is not rest; not AHRS_BIAS_CLIP, which
     * may be larger so that a large bias can be learned in motion) */
    still = orient_vec3_dot(dg, dg) < AHRS_REST_TH_GYR * AHRS_REST_TH_GYR &&
            orient_fabs(r->gyr_lp.x) <= REST_MAX_RATE && orient_fabs(r->gyr_lp.y) <= REST_MAX_RATE &&
            orient_fabs(r->gyr_lp.z) <= REST_MAX_RATE;
    if (acc) {
        r->acc_lp = orient_vec3_add(r->acc_lp, orient_vec3_scale(orient_vec3_sub(*acc, r->acc_lp), k));
        orient_vec3 da = orient_vec3_sub(*acc, r->acc_lp);
        still = still && orient_vec3_dot(da, da) < AHRS_REST_TH_ACC * AHRS_REST_TH_ACC;
        /* and gravity must stay where it was when the stillness began: a rotation that starts slowly keeps the
         * gyro and accelerometer deviations small, but it tilts the accelerometer */
        if (still) {
            if (r->t <= ORIENT_R(0.0)) {
                r->acc_ref = r->acc_lp;
            } else {
                orient_real c = orient_vec3_dot(r->acc_lp, r->acc_ref);
                orient_real n2 = orient_vec3_dot(r->acc_lp, r->acc_lp) * orient_vec3_dot(r->acc_ref, r->acc_ref);
                /* cos^2 of the angle >= 1 - th^2 (about cos^2 th: 1 - th^2 + th^4 / 3, so a hair stricter) */
                still = c > ORIENT_R(0.0) && c * c >= (ORIENT_R(1.0) - AHRS_REST_TH_TILT * AHRS_REST_TH_TILT) * n2;
            }
        }
    }
    bool was_rest = r->rest;
    if (still) {
        r->t += dt;
        r->rest = r->t >= AHRS_REST_MIN_T;
    } else {
        r->t = 0;
        r->rest = false;
    }
    if (r->rest && !was_rest) {
        ahrs_bias_rest_begin(e);
    } else if (r->rest) {
        ahrs_bias_rest_tick(e, dt);
    } else if (was_rest) {
        ahrs_bias_rest_end(e);
    }
    if (r->rest && dt > ORIENT_R(0.0)) {
        ahrs_bias_rest_update(e, r->gyr_lp, dt);
    }
}
