/* SPDX-License-Identifier: MIT */
/*
 * ahrs_strapdown.c - strapdown integration of the corrected gyro rate into frame I (the rotation g of
 * q = h (x) a (x) g, orient/ahrs_state.h). Nothing here looks at the accelerometer or magnetometer.
 */
#include "ahrs_internal.h"
#include "orient/quat.h"
#include "orient/vec3.h"

void ahrs_strapdown_reset(orient_ahrs *e)
{
    e->sd.g = orient_quat_identity();
    e->sd.prev_dtheta = orient_vec3_make(0, 0, 0);
}

/* The rate the estimator integrates: bias removed, scale-factor and cross-axis errors corrected (u + M u). */
orient_vec3 ahrs_strapdown_rate(const orient_ahrs *e, orient_vec3 gyr)
{
    orient_vec3 u = orient_vec3_sub(gyr, e->bias.b);
    const orient_real *m = e->bias.gm;
    return orient_vec3_make(u.x + m[0] * u.x + m[1] * u.y + m[2] * u.z, u.y + m[3] * u.x + m[4] * u.y + m[5] * u.z,
                            u.z + m[6] * u.x + m[7] * u.y + m[8] * u.z);
}

void ahrs_strapdown_integrate(orient_ahrs *e, orient_vec3 w, orient_real dt)
{
    orient_ahrs_strapdown_state *sd = &e->sd;
    orient_vec3 th = orient_vec3_scale(w, dt);
    switch (e->s.integrator) {
    case ORIENT_INTEGRATOR_EULER: {
        orient_quat d = orient_quat_mul(sd->g, orient_quat_make(0, th.x, th.y, th.z));
        sd->g = orient_quat_normalize(orient_quat_make(sd->g.w + d.w / 2, sd->g.x + d.x / 2, sd->g.y + d.y / 2,
                                                       sd->g.z + d.z / 2));
        break;
    }
    case ORIENT_INTEGRATOR_EXP_CONING: {
        /* Two-sample coning correction for interval-average rates (Savage 1998, "Strapdown inertial navigation
         * integration algorithm design part 1", J. Guid. Control Dyn. 21(1), eq. 49 with the previous interval):
         * phi = dtheta + (1/12) dtheta_prev x dtheta. */
        orient_vec3 phi =
            orient_vec3_add(th, orient_vec3_scale(orient_vec3_cross(sd->prev_dtheta, th), ORIENT_R(1.0) / 12));
        sd->g = orient_quat_normalize(orient_quat_mul(sd->g, orient_quat_exp(phi)));
        break;
    }
    case ORIENT_INTEGRATOR_EXP:
    default: {
        /* orient_quat_integrate's exp map inline: below 0.2 rad per step (float; 0.01 rad in double) cos(th/2) and
         * sin(th/2)/th by their series to th^4 (the first dropped terms th^6/46080 and th^6/645120: below 1.5e-9,
         * in double 2e-17), a Newton-step renormalization; larger steps (or non-finite ones) go the general way */
        orient_real th2 = th.x * th.x + th.y * th.y + th.z * th.z;
#if ORIENT_DOUBLE
        const orient_real series_max = 1e-4;
#else
        const orient_real series_max = ORIENT_R(0.04);
#endif
        if (th2 < series_max) {
            orient_quat p;
            p.w = ORIENT_R(1.0) - th2 * (ORIENT_R(0.125) - th2 * (ORIENT_R(1.0) / ORIENT_R(384.0)));
            orient_real k = ORIENT_R(0.5) - th2 * (ORIENT_R(1.0) / ORIENT_R(48.0) - th2 * (ORIENT_R(1.0) / ORIENT_R(3840.0)));
            p.x = k * th.x;
            p.y = k * th.y;
            p.z = k * th.z;
            sd->g = ahrs_quat_renorm(ahrs_qmul(&sd->g, &p));
        } else {
            sd->g = orient_quat_integrate(sd->g, w, dt);
        }
        break;
    }
    }
    sd->prev_dtheta = th;
}

void ahrs_quat_to_mat(orient_quat q, orient_real m[9])
{
    orient_real xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z, xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    orient_real wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    m[0] = 1 - 2 * (yy + zz); m[1] = 2 * (xy - wz); m[2] = 2 * (xz + wy);
    m[3] = 2 * (xy + wz); m[4] = 1 - 2 * (xx + zz); m[5] = 2 * (yz - wx);
    m[6] = 2 * (xz - wy); m[7] = 2 * (yz + wx); m[8] = 1 - 2 * (xx + yy);
}
