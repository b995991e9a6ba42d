/* SPDX-License-Identifier: MIT */
/* batch.c - the estimator run over recorded samples (see orient/batch.h). */
#include "orient/batch.h"

#include <math.h>

void orient_batch_init(orient_batch *b, const orient_ahrs_settings *settings, orient_mode mode)
{
    orient_ahrs_init(&b->ahrs, settings ? settings : &orient_ahrs_default_settings, mode);
    b->mode = mode;
    b->n = 0;
}

int orient_batch_set_quat(orient_batch *b, const double q[4])
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(n > 1e-6) || !isfinite(n)) return -1;
    orient_quat u; /* as a trace's truth row reaches the estimator (orient_ahrs_set_quat normalizes it) */
    u.w = (orient_real)q[0];
    u.x = (orient_real)q[1];
    u.y = (orient_real)q[2];
    u.z = (orient_real)q[3];
    orient_ahrs_set_quat(&b->ahrs, u);
    return 0;
}

orient_batch_row orient_batch_step(orient_batch *b, double t, const orient_vec3 *gyr, const orient_vec3 *acc,
                                   const orient_vec3 *mag, const orient_quat *truth)
{
    orient_batch_row r;
    if (b->n == 0 && b->mode == ORIENT_MODE_GYRO && truth) {
        orient_ahrs_set_quat(&b->ahrs, *truth); /* the contract: start from the truth's first row */
    }
    if (gyr) {
        r.flags = orient_ahrs_update(&b->ahrs, t, *gyr, acc, mag);
    } else {
        /* no rate at this sample: nothing to integrate; the row repeats the estimate, marked */
        r.flags = orient_ahrs_flags(&b->ahrs) | ORIENT_AHRS_BAD_INPUT;
    }
    r.q = orient_ahrs_quat(&b->ahrs);
    r.bias = orient_ahrs_bias(&b->ahrs);
    orient_ahrs_uncertainty(&b->ahrs, &r.incl_std, &r.heading_std);
    b->n++;
    return r;
}

/* Row i of a (n, 3) array as a vector; NULL when the array is absent or the row holds a NaN (not measured). */
static const orient_vec3 *row3(const double *a, size_t i, orient_vec3 *out)
{
    if (!a) return NULL;
    const double *p = a + 3 * i;
    if (isnan(p[0]) || isnan(p[1]) || isnan(p[2])) return NULL;
    out->x = (orient_real)p[0];
    out->y = (orient_real)p[1];
    out->z = (orient_real)p[2];
    return out;
}

void orient_batch_run(orient_batch *b, size_t n, const double *t, const double *gyr, const double *acc,
                      const double *mag, const double *truth, double *quat, double *bias, double *std,
                      uint32_t *flags)
{
    for (size_t i = 0; i < n; i++) {
        orient_vec3 g, a, m;
        orient_quat q0, *tq = NULL;
        if (truth && b->n == 0) {
            const double *p = truth + 4 * i;
            if (!isnan(p[0]) && !isnan(p[1]) && !isnan(p[2]) && !isnan(p[3])) {
                q0.w = (orient_real)p[0];
                q0.x = (orient_real)p[1];
                q0.y = (orient_real)p[2];
                q0.z = (orient_real)p[3];
                tq = &q0;
            }
        }
        orient_batch_row r = orient_batch_step(b, t[i], row3(gyr, i, &g), row3(acc, i, &a), row3(mag, i, &m), tq);
        if (quat) {
            double *o = quat + 4 * i;
            o[0] = (double)r.q.w;
            o[1] = (double)r.q.x;
            o[2] = (double)r.q.y;
            o[3] = (double)r.q.z;
        }
        if (bias) {
            double *o = bias + 3 * i;
            o[0] = (double)r.bias.x;
            o[1] = (double)r.bias.y;
            o[2] = (double)r.bias.z;
        }
        if (std) {
            std[2 * i] = (double)r.incl_std;
            std[2 * i + 1] = (double)r.heading_std;
        }
        if (flags) flags[i] = r.flags;
    }
}

size_t orient_batch_state_size(void)
{
    return sizeof(orient_batch);
}

size_t orient_batch_settings_size(void)
{
    return sizeof(orient_ahrs_settings);
}

void orient_batch_default_settings(orient_ahrs_settings *s)
{
    *s = orient_ahrs_default_settings;
}
