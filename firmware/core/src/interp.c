/* SPDX-License-Identifier: MIT */
/*
 * interp.c - interpolation of orientations (see orient/interp.h).
 */
#include <math.h>
#include "orient/interp.h"
#include "orient/error.h"
#include "orient/quat.h"
#include "orient/vec3.h"

static orient_quat quat_neg(orient_quat q)
{
    return orient_quat_make(-q.w, -q.x, -q.y, -q.z);
}

orient_quat orient_quat_nlerp(orient_quat a, orient_quat b, orient_real t)
{
    orient_real u = 1 - t;
    a = orient_quat_normalize(a);
    b = orient_quat_normalize(b);
    if (orient_quat_dot(a, b) < 0) b = quat_neg(b);
    return orient_quat_normalize(
        orient_quat_make(u * a.w + t * b.w, u * a.x + t * b.x, u * a.y + t * b.y, u * a.z + t * b.z));
}

orient_quat orient_quat_slerp(orient_quat a, orient_quat b, orient_real t)
{
    orient_quat d, s;
    orient_real phi, sphi, ka, kb, nd, ns;
    if (!isfinite(t)) return orient_quat_identity();
    a = orient_quat_normalize(a);
    b = orient_quat_normalize(b);
    if (orient_quat_dot(a, b) < 0) b = quat_neg(b); /* shorter arc */
    /* The angle phi between a and b on S^3 from atan2(|a - b|, |a + b|) = phi/2: accurate for every phi,
     * unlike acos(a.b) near 0. */
    d = orient_quat_make(a.w - b.w, a.x - b.x, a.y - b.y, a.z - b.z);
    s = orient_quat_make(a.w + b.w, a.x + b.x, a.y + b.y, a.z + b.z);
    nd = orient_quat_norm(d); /* 2 sin(phi / 2) */
    ns = orient_quat_norm(s); /* 2 cos(phi / 2) */
    phi = 2 * orient_atan2(nd, ns);
    /* Nearly parallel: sin(phi) -> 0 makes the weights 0/0. nlerp deviates from the geodesic by at most
     * phi^3 / 60 rad, far below eps for phi < sqrt(eps). */
    if (phi < ORIENT_SQRT_EPSILON) return orient_quat_nlerp(a, b, t);
    sphi = ORIENT_R(0.5) * nd * ns; /* sin(phi), without another sin() */
    ka = orient_sin((1 - t) * phi) / sphi;
    kb = orient_sin(t * phi) / sphi;
    return orient_quat_normalize(orient_quat_make(ka * a.w + kb * b.w, ka * a.x + kb * b.x,
                                                  ka * a.y + kb * b.y, ka * a.z + kb * b.z));
}

orient_quat orient_quat_pow(orient_quat q, orient_real t)
{
    if (!isfinite(t)) return orient_quat_identity();
    return orient_quat_exp(orient_vec3_scale(orient_quat_log(q), t));
}

/*
 * orient_qspline: a cumulative cubic B-spline on SO(3) (Kim, Kim & Shin, "A general construction scheme for
 * unit quaternion curves with simple high order derivatives", SIGGRAPH 1995), with non-uniform knots.
 *
 * The orientations q_k are the control points and the times t_k the knots: control point k is the centre
 * of the cubic B-spline basis N_k whose support is [t_(k-2), t_(k+2)]. In the span [t_i, t_(i+1)],
 *   q(t) = P_(i-1) (x) exp(B_1(t) d_i) (x) exp(B_2(t) d_(i+1)) (x) exp(B_3(t) d_(i+2)),
 * with d_k = log(P_(k-1)^-1 P_k) and the cumulative bases B_j = sum of N_(i-1+l), l >= j. The basis is C2 at
 * distinct knots, so the curve is C2 on SO(3) and its angular velocity is continuous. The body-frame rate is
 * omega = sum_j Bdot_j d_j, each term rotated into the frame after the later factors (Sommer et al.,
 * "Efficient derivative computation for cumulative B-splines on Lie groups", CVPR 2020).
 *
 * It APPROXIMATES the interior knots (a B-spline does not pass through its control points: with uniform times
 * the curve at t_k sits at "(P_(k-1) + 4 P_k + P_(k+1)) / 6", i.e. within a sixth of the second difference of
 * the knots) and INTERPOLATES the two end knots: two phantom control points beyond the ends, P_-1 and P_n,
 * are placed on the geodesic through the end pair at the distance that makes q(t_0) = q_0 and
 * q(t_(n-1)) = q_(n-1) exactly (for n = 2 the curve is then exactly slerp). The knots beyond the ends are
 * extended at the spacing of the end interval. Evaluation is local (four control points, a binary search for
 * the span): no storage beyond the caller's arrays.
 */

int orient_qspline_init(orient_qspline *s, const orient_quat *knots, const orient_real *times, size_t n)
{
    size_t k;
    if (!s) return ORIENT_EINVAL;
    s->knots = NULL;
    s->times = NULL;
    s->n = 0;
    if (n == 0 || !knots || !times) return ORIENT_EINVAL;
    for (k = 0; k < n; k++) {
        if (!isfinite(times[k])) return ORIENT_EINVAL;
        if (k > 0 && !(times[k] > times[k - 1])) return ORIENT_EINVAL;
        if (!isfinite(knots[k].w) || !isfinite(knots[k].x) || !isfinite(knots[k].y) || !isfinite(knots[k].z))
            return ORIENT_EINVAL;
        if (!(orient_quat_dot(knots[k], knots[k]) > 0)) return ORIENT_EINVAL;
    }
    s->knots = knots;
    s->times = times;
    s->n = n;
    return ORIENT_OK;
}

/* Extended knot tau_k for k in [-2, n+1]. */
static orient_real spline_tau(const orient_qspline *s, long k)
{
    long n = (long)s->n;
    if (k < 0) return s->times[0] + (orient_real)k * (s->times[1] - s->times[0]);
    if (k >= n) return s->times[n - 1] + (orient_real)(k - n + 1) * (s->times[n - 1] - s->times[n - 2]);
    return s->times[k];
}

/* The four non-zero cubic basis values N_(i-1..i+2) and their derivatives at t in span [tau_i, tau_(i+1)]
 * (Piegl & Tiller, "The NURBS Book", 2nd ed., algorithms A2.2 and A2.3, degree 3, first derivative). */
static void spline_basis(const orient_qspline *s, long i, orient_real t, orient_real nb[4], orient_real db[4])
{
    orient_real left[4], right[4], ndu[4][4], saved, temp;
    int j, r;
    ndu[0][0] = 1;
    for (j = 1; j <= 3; j++) {
        left[j] = t - spline_tau(s, i + 1 - j);
        right[j] = spline_tau(s, i + j) - t;
        saved = 0;
        for (r = 0; r < j; r++) {
            ndu[j][r] = right[r + 1] + left[j - r]; /* lower triangle: knot differences */
            temp = ndu[r][j - 1] / ndu[j][r];
            ndu[r][j] = saved + right[r + 1] * temp; /* upper triangle: basis values of degree j */
            saved = left[j - r] * temp;
        }
        ndu[j][j] = saved;
    }
    for (r = 0; r < 4; r++) nb[r] = ndu[r][3];
    /* N'_(r,3) = 3 (N_(r,2) / (u_(r+3) - u_r) - N_(r+1,2) / (u_(r+4) - u_(r+1))) with the degree-2 values
     * ndu[.][2] and the knot differences ndu[3][.]. */
    for (r = 0; r < 4; r++) {
        orient_real d = 0;
        if (r >= 1) d += ndu[r - 1][2] / ndu[3][r - 1];
        if (r <= 2) d -= ndu[r][2] / ndu[3][r];
        db[r] = 3 * d;
    }
}

/* Tangent d_k = log(P_(k-1)^-1 P_k) for k in [0, n]; the phantom ends are scaled copies of the end tangents. */
static orient_vec3 spline_tangent(const orient_qspline *s, long k, const orient_real ratio[2])
{
    long n = (long)s->n;
    if (k <= 0) return orient_vec3_scale(spline_tangent(s, 1, ratio), ratio[0]);
    if (k >= n) return orient_vec3_scale(spline_tangent(s, n - 1, ratio), ratio[1]);
    return orient_quat_log(orient_quat_mul(orient_quat_conj(orient_quat_normalize(s->knots[k - 1])),
                                           orient_quat_normalize(s->knots[k])));
}

orient_quat orient_qspline_eval(const orient_qspline *s, orient_real t, orient_vec3 *omega)
{
    long n, i, lo, hi;
    orient_real nb[4], db[4], ratio[2], b[3], bd[3];
    orient_quat q, f[3];
    orient_vec3 d[3], w;
    int j;
    if (omega) *omega = orient_vec3_make(0, 0, 0);
    if (!s || !s->knots || !s->times || s->n == 0) return orient_quat_identity();
    n = (long)s->n;
    /* Clamped outside [t_0, t_(n-1)] (held orientation, zero rate); NaN t gives the first knot. */
    if (n == 1 || !(t >= s->times[0])) return orient_quat_normalize(s->knots[0]);
    if (t > s->times[n - 1]) return orient_quat_normalize(s->knots[n - 1]);
    /* Span: largest i <= n - 2 with times[i] <= t. */
    lo = 0;
    hi = n - 1;
    while (hi - lo > 1) {
        long mid = lo + (hi - lo) / 2;
        if (s->times[mid] <= t) lo = mid; else hi = mid;
    }
    i = lo;
    /* Phantom distances: at t_0 (span 0), q = P_0 exp((N_1 - r N_-1) d_1) = P_0 needs r = N_1 / N_-1; at
     * t_(n-1) (span n-2), q = P_(n-2) exp((N_(n-1) + N_n + r N_n) d_(n-1)) = P_(n-1) needs r = N_(n-2) / N_n. */
    spline_basis(s, 0, s->times[0], nb, db);
    ratio[0] = nb[2] / nb[0];
    spline_basis(s, n - 2, s->times[n - 1], nb, db);
    ratio[1] = nb[1] / nb[3];

    spline_basis(s, i, t, nb, db);
    b[0] = nb[1] + nb[2] + nb[3];
    b[1] = nb[2] + nb[3];
    b[2] = nb[3];
    bd[0] = db[1] + db[2] + db[3];
    bd[1] = db[2] + db[3];
    bd[2] = db[3];
    for (j = 0; j < 3; j++) d[j] = spline_tangent(s, i + j, ratio);
    if (i == 0) /* P_-1 = P_0 exp(-d_0) */
        q = orient_quat_mul(orient_quat_normalize(s->knots[0]), orient_quat_exp(orient_vec3_scale(d[0], -1)));
    else
        q = orient_quat_normalize(s->knots[i - 1]);
    for (j = 0; j < 3; j++) {
        f[j] = orient_quat_exp(orient_vec3_scale(d[j], b[j]));
        q = orient_quat_mul(q, f[j]);
    }
    if (omega) {
        w = orient_vec3_scale(d[0], bd[0]);
        for (j = 1; j < 3; j++)
            w = orient_vec3_add(orient_quat_rotate(orient_quat_conj(f[j]), w), orient_vec3_scale(d[j], bd[j]));
        *omega = w;
    }
    return orient_quat_normalize(q);
}
