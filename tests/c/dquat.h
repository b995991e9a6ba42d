/* SPDX-License-Identifier: MIT */
/*
 * dquat.h - a plain double-precision quaternion reference for the C tests: the tests' own math, independent of the
 * core under test (Hamilton, scalar first, as orient/types.h).
 */
#ifndef ORIENT_TEST_DQUAT_H
#define ORIENT_TEST_DQUAT_H

#include <math.h>
#include "orient/types.h"

typedef struct { double w, x, y, z; } dquat;

static inline dquat dq(orient_quat q)
{
    dquat r = {(double)q.w, (double)q.x, (double)q.y, (double)q.z};
    return r;
}

static inline dquat dq_mul(dquat a, dquat b)
{
    dquat r;
    r.w = a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z;
    r.x = a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y;
    r.y = a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x;
    r.z = a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w;
    return r;
}

static inline double dq_norm(dquat q) { return sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z); }

static inline dquat dq_normalize(dquat q)
{
    double n = dq_norm(q);
    dquat r = {q.w / n, q.x / n, q.y / n, q.z / n};
    return r;
}

/* exp of the rotation vector (x, y, z) in rad: (cos(|th|/2), sin(|th|/2) th/|th|), series near 0. */
static inline dquat dq_exp(double x, double y, double z)
{
    double th = sqrt(x * x + y * y + z * z);
    double k = th > 1e-12 ? sin(th / 2) / th : 0.5 - th * th / 48;
    dquat r = {cos(th / 2), k * x, k * y, k * z};
    return r;
}

/* Angle of a^-1 (x) b for (not necessarily unit) quaternions, from atan2: accurate at 0 and at pi. */
static inline double dq_angle(dquat a, dquat b)
{
    dquat c = {a.w, -a.x, -a.y, -a.z};
    dquat r = dq_mul(c, b);
    return 2 * atan2(sqrt(r.x * r.x + r.y * r.y + r.z * r.z), fabs(r.w));
}

#endif
