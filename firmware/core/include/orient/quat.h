/* SPDX-License-Identifier: MIT */
/*
 * orient/quat.h - unit quaternions for rotations.
 *
 * Conventions: Hamilton product, scalar first (w, x, y, z); q rotates body vectors into the world (ENU):
 * v_world = q (x) (0, v) (x) q*. q and -q are the same rotation. See orient/types.h.
 * Every function is total: degenerate input (zero quaternion, zero axis) gives the documented result, never NaN.
 * Non-finite input: functions that return a rotation (normalize, inv, exp, log, axis-angle, integrate, and the
 * conversions in mat3.h / euler.h / interp.h) return the identity (zero rotation vector); plain arithmetic
 * (mul, conj, dot, norm, rotate) propagates NaN as IEEE does, and angle_between returns NaN (a measurement
 * must not read "no error" for a NaN orientation). Inputs need not be unit where a function normalizes first.
 */
#ifndef ORIENT_QUAT_H
#define ORIENT_QUAT_H

#include "orient/types.h"
#include "orient/vec3.h"

#ifdef __cplusplus
extern "C" {
#endif

/* make, identity, mul, conj, dot and rotate are C99 inline definitions (end of this header; quat.c emits the
 * external definitions), so the estimator's hot path inlines them. */
inline orient_quat orient_quat_make(orient_real w, orient_real x, orient_real y, orient_real z);
inline orient_quat orient_quat_identity(void);
/* Hamilton product a (x) b: apply b first, then a (for body->world maps). */
inline orient_quat orient_quat_mul(orient_quat a, orient_quat b);
inline orient_quat orient_quat_conj(orient_quat q);
/* q^-1 = q* / |q|^2 (valid for non-unit q); the zero quaternion gives the identity. */
orient_quat orient_quat_inv(orient_quat q);
orient_real orient_quat_norm(orient_quat q);
inline orient_real orient_quat_dot(orient_quat a, orient_quat b);
/* q / |q|; the zero or non-finite quaternion gives the identity. */
orient_quat orient_quat_normalize(orient_quat q);
/* Sign representative with w >= 0 (for w == 0, the first non-zero of x, y, z is positive). */
orient_quat orient_quat_canonical(orient_quat q);
/* q (x) (0, v) (x) q*, for unit q. */
inline orient_vec3 orient_quat_rotate(orient_quat q, orient_vec3 v);
/* Angle in [0, pi] of the rotation a^-1 (x) b (the geodesic distance on SO(3)); any non-zero scale of a, b;
 * accurate at 0 and pi (atan2, not acos); a zero quaternion gives 0, a non-finite one NaN. */
orient_real orient_quat_angle_between(orient_quat a, orient_quat b);
/* Exponential map: rotation vector (axis * angle, rad) -> unit quaternion; exact at zero and tiny angles
 * (Taylor series below |v|^2 = sqrt(ORIENT_EPSILON)). Not sign-folded: w < 0 for |v| > pi. A vector whose
 * norm overflows orient_real, or a non-finite one, gives the identity. */
orient_quat orient_quat_exp(orient_vec3 rotvec);
/* Log map: quaternion (normalized first) -> rotation vector with angle in [0, pi]; folds w < 0 (q ~ -q).
 * At exactly pi (w = 0) the axis sign follows (x, y, z). Zero or non-finite q gives (0, 0, 0). */
orient_vec3 orient_quat_log(orient_quat q);
/* Rot(k, theta) as a quaternion; k need not be unit; a zero axis gives the identity. */
orient_quat orient_quat_from_axis_angle(orient_vec3 axis, orient_real angle);
/* Axis (unit) and angle in [0, pi]; the identity gives axis (1, 0, 0) and angle 0. */
void orient_quat_to_axis_angle(orient_quat q, orient_vec3 *axis, orient_real *angle);
/* One strapdown step with a body-frame rate: normalize(q (x) exp(omega * dt)). Cheap: one sqrt, sin and cos
 * (none for steps below sqrt(sqrt(eps)) rad), and a Newton-step renormalization when |q| is near 1. */
orient_quat orient_quat_integrate(orient_quat q, orient_vec3 omega, orient_real dt);

/* ---- inline definitions ---- */
inline orient_quat orient_quat_make(orient_real w, orient_real x, orient_real y, orient_real z)
{
    orient_quat q;
    q.w = w;
    q.x = x;
    q.y = y;
    q.z = z;
    return q;
}

inline orient_quat orient_quat_identity(void)
{
    return orient_quat_make(1, 0, 0, 0);
}

inline orient_quat orient_quat_mul(orient_quat a, orient_quat b)
{
    return orient_quat_make(a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
                            a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                            a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w);
}

inline orient_quat orient_quat_conj(orient_quat q)
{
    return orient_quat_make(q.w, -q.x, -q.y, -q.z);
}

inline orient_real orient_quat_dot(orient_quat a, orient_quat b)
{
    return a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z;
}

inline orient_vec3 orient_quat_rotate(orient_quat q, orient_vec3 v)
{
    /* v' = v + w t + u x t with t = 2 u x v: 15 multiplications instead of two full products. */
    orient_vec3 u = orient_vec3_make(q.x, q.y, q.z);
    orient_vec3 t = orient_vec3_scale(orient_vec3_cross(u, v), 2);
    return orient_vec3_add(orient_vec3_add(v, orient_vec3_scale(t, q.w)), orient_vec3_cross(u, t));
}

#ifdef __cplusplus
}
#endif

#endif
