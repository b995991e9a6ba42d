/* SPDX-License-Identifier: MIT */
/*
 * quat.c - unit quaternions (see orient/quat.h for the conventions).
 *
 * exp/log follow the regime split of Sophus/manif (Strasdat; Sola, Deray, Atchuthan, "A micro Lie theory for
 * state estimation in robotics", 2018): a Taylor series below a threshold derived from ORIENT_EPSILON,
 * the closed form above it, and the w < 0 fold for the log. The log uses atan2, which stays accurate near pi
 * where acos(w) would lose half the digits.
 */
#include <math.h>
#include "orient/quat.h"
#include "orient/vec3.h"

/* The external definitions of the inline functions in quat.h (C99 6.7.4). */
extern inline orient_quat orient_quat_make(orient_real w, orient_real x, orient_real y, orient_real z);
extern inline orient_quat orient_quat_identity(void);
extern inline orient_quat orient_quat_mul(orient_quat a, orient_quat b);
extern inline orient_quat orient_quat_conj(orient_quat q);
extern inline orient_real orient_quat_dot(orient_quat a, orient_quat b);
extern inline orient_vec3 orient_quat_rotate(orient_quat q, orient_vec3 v);

orient_real orient_quat_norm(orient_quat q)
{
    return orient_sqrt(orient_quat_dot(q, q));
}

static orient_quat quat_scale(orient_quat q, orient_real s)
{
    return orient_quat_make(q.w * s, q.x * s, q.y * s, q.z * s);
}

/* Division, not multiplication by 1 / s: that reciprocal overflows for a subnormal s. */
static orient_quat quat_div(orient_quat q, orient_real s)
{
    return orient_quat_make(q.w / s, q.x / s, q.y / s, q.z / s);
}

static int quat_isfinite(orient_quat q)
{
    return isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z);
}

/* Largest |component|, or -1 for a non-finite quaternion. Dividing by it first keeps |q|^2 from
 * underflowing (tiny q) or overflowing (huge q). */
static orient_real quat_maxabs(orient_quat q)
{
    orient_real m = orient_fabs(q.w);
    if (!quat_isfinite(q)) return -1;
    if (orient_fabs(q.x) > m) m = orient_fabs(q.x);
    if (orient_fabs(q.y) > m) m = orient_fabs(q.y);
    if (orient_fabs(q.z) > m) m = orient_fabs(q.z);
    return m;
}

orient_quat orient_quat_inv(orient_quat q)
{
    orient_real m = quat_maxabs(q);
    orient_real n2;
    if (!(m > 0)) return orient_quat_identity();
    q = quat_div(q, m);
    n2 = orient_quat_dot(q, q); /* in [1, 4] */
    return quat_scale(orient_quat_conj(q), 1 / (n2 * m));
}

orient_quat orient_quat_normalize(orient_quat q)
{
    orient_real m, n2 = orient_quat_dot(q, q);
    /* Fast path: |q|^2 comfortably inside the normal range (NaN fails the test). */
    if (n2 > ORIENT_EPSILON && n2 < 1 / ORIENT_EPSILON) return quat_scale(q, 1 / orient_sqrt(n2));
    m = quat_maxabs(q);
    if (!(m > 0)) return orient_quat_identity();
    q = quat_div(q, m);
    return quat_scale(q, 1 / orient_sqrt(orient_quat_dot(q, q)));
}

orient_quat orient_quat_canonical(orient_quat q)
{
    int flip;
    if (q.w > 0) return q;
    if (q.w < 0) {
        flip = 1;
    } else if (q.x < 0 || q.x > 0) {
        flip = q.x < 0;
    } else if (q.y < 0 || q.y > 0) {
        flip = q.y < 0;
    } else {
        flip = q.z < 0;
    }
    return flip ? quat_scale(q, -1) : q;
}

orient_real orient_quat_angle_between(orient_quat a, orient_quat b)
{
    /* r = a* b has the angle of a^-1 b for any positive scale of a and b; atan2 of (|v|, |w|) is accurate at
     * both 0 and pi, unlike 2 acos(|a.b|). Non-finite input gives NaN: this is a measurement, and a NaN
     * orientation must not read as "no error". */
    orient_quat r;
    orient_real ma = quat_maxabs(a), mb = quat_maxabs(b);
    if (ma < 0 || mb < 0) return (orient_real)NAN;
    if (!(ma > 0) || !(mb > 0)) return 0;
    r = orient_quat_mul(orient_quat_conj(quat_div(a, ma)), quat_div(b, mb));
    return 2 * orient_atan2(orient_sqrt(r.x * r.x + r.y * r.y + r.z * r.z), orient_fabs(r.w));
}

/* exp for a rotation vector whose squared angle th2 is known (finite). Below th2 = sqrt(eps) the series
 * cos(th/2) = 1 - th^2/8 + th^4/384 and sin(th/2)/th = 1/2 - th^2/48 + th^4/3840 are cut after the th^2 term:
 * the first dropped term is at most eps/384 relative, and no sqrt is needed, so subnormal rotation vectors
 * still give (1, v/2) exactly. */
static orient_quat quat_exp_th2(orient_vec3 v, orient_real th2)
{
    orient_real c, k, th;
    if (th2 < ORIENT_SQRT_EPSILON) {
        c = 1 - th2 * ORIENT_R(0.125);
        k = ORIENT_R(0.5) - th2 * (ORIENT_R(1.0) / ORIENT_R(48.0));
    } else {
        th = orient_sqrt(th2);
        c = orient_cos(ORIENT_R(0.5) * th);
        k = orient_sin(ORIENT_R(0.5) * th) / th;
    }
    return orient_quat_make(c, k * v.x, k * v.y, k * v.z);
}

orient_quat orient_quat_exp(orient_vec3 v)
{
    orient_real th2 = orient_vec3_dot(v, v);
    if (!isfinite(th2)) {
        /* Huge but finite vectors: compute the angle by scaling. An angle that does not fit orient_real, or
         * a non-finite vector, gives the identity (documented in quat.h). */
        orient_vec3 u = orient_vec3_normalize(v);
        orient_real th;
        if (!isfinite(v.x) || !isfinite(v.y) || !isfinite(v.z)) return orient_quat_identity();
        th = orient_vec3_dot(u, v);
        if (!isfinite(th)) return orient_quat_identity();
        return orient_quat_from_axis_angle(u, th);
    }
    return quat_exp_th2(v, th2);
}

orient_vec3 orient_quat_log(orient_quat q)
{
    orient_real s2, k;
    q = orient_quat_normalize(q);
    if (q.w < 0) q = quat_scale(q, -1); /* q ~ -q: the representative with angle in [0, pi] */
    s2 = q.x * q.x + q.y * q.y + q.z * q.z;
    if (s2 < ORIENT_SQRT_EPSILON) {
        /* 2 atan(s/w)/s = (2/w)(1 - s^2/(3 w^2) + ...); here w >= sqrt(1 - sqrt(eps)), the dropped term is
         * below eps/5 relative, and no sqrt of s2 is taken (exact for subnormal vector parts). */
        k = (2 / q.w) * (1 - s2 / (3 * q.w * q.w));
    } else {
        orient_real s = orient_sqrt(s2);
        k = 2 * orient_atan2(s, q.w) / s;
    }
    return orient_vec3_make(k * q.x, k * q.y, k * q.z);
}

orient_quat orient_quat_from_axis_angle(orient_vec3 axis, orient_real angle)
{
    orient_vec3 u = orient_vec3_normalize(axis);
    orient_real s;
    if (!isfinite(angle) || !(orient_vec3_dot(u, u) > 0)) return orient_quat_identity();
    s = orient_sin(ORIENT_R(0.5) * angle);
    return orient_quat_make(orient_cos(ORIENT_R(0.5) * angle), s * u.x, s * u.y, s * u.z);
}

void orient_quat_to_axis_angle(orient_quat q, orient_vec3 *axis, orient_real *angle)
{
    orient_vec3 u;
    orient_real s;
    q = orient_quat_canonical(orient_quat_normalize(q));
    u = orient_vec3_normalize(orient_vec3_make(q.x, q.y, q.z));
    /* |v| from the normalized direction (exact even when |v|^2 would underflow). */
    s = orient_vec3_dot(u, orient_vec3_make(q.x, q.y, q.z));
    if (!(s > 0)) {
        if (axis) *axis = orient_vec3_make(1, 0, 0);
        if (angle) *angle = 0;
        return;
    }
    if (axis) *axis = u;
    if (angle) *angle = 2 * orient_atan2(s, q.w);
}

orient_quat orient_quat_integrate(orient_quat q, orient_vec3 omega, orient_real dt)
{
    /* Hot path of the estimator: one sqrt, sin and cos (in the exp), no division by |p|. */
    orient_vec3 v = orient_vec3_scale(omega, dt);
    orient_real th2 = orient_vec3_dot(v, v);
    orient_quat p;
    orient_real n2, d;
    if (!isfinite(th2)) return orient_quat_normalize(orient_quat_mul(q, orient_quat_exp(v)));
    p = orient_quat_mul(q, quat_exp_th2(v, th2));
    n2 = orient_quat_dot(p, p);
    d = n2 - 1;
    if (orient_fabs(d) < ORIENT_SQRT_EPSILON) {
        /* One Newton step for 1/sqrt(n2) about 1: 1 - d/2, error 3 d^2/8 < eps (d < sqrt(eps)). */
        return quat_scale(p, ORIENT_R(1.0) - ORIENT_R(0.5) * d);
    }
    return orient_quat_normalize(p); /* far from unit, zero or non-finite input */
}
