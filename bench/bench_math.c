/* SPDX-License-Identifier: MIT */
/*
 * bench_math.c - cost of the rotation core's hot operations, each next to peers measured in the same run:
 *   naive-double : textbook double-precision code written here (two full products for rotate, acos slerp)
 *   Fusion       : x-io Fusion's FusionMath.h inline functions where Fusion has the operation (built only by
 *                  bench/bench_math.sh, which fetches Fusion into /tmp; Fusion has no exp map or slerp)
 * Every timed loop is a dependency chain (each call's input depends on the previous result) ending in a
 * volatile sink, so the compiler can neither delete nor overlap the work: the figures are latencies per call.
 * Usage: bench_math [iterations]   (default 2000000; best of 5 repeats)
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "orient/config.h"
#include "orient/interp.h"
#include "orient/quat.h"
#include "orient/vec3.h"
#ifdef ORIENT_BENCH_FUSION
#include "FusionMath.h"
#endif

#define NIN 1024 /* inputs cycled through (fit in L1) */

typedef struct { double w, x, y, z; } dq;
typedef struct { double x, y, z; } dv;

static orient_quat in_q[NIN];
static orient_vec3 in_v[NIN];
static dq in_dq[NIN];
static dv in_dv[NIN];
static volatile double sink;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* ---- naive double peers ---- */
static dq d_mul(dq a, dq b)
{
    dq r = {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
    return r;
}
static dq d_exp(dv v)
{
    double th = sqrt(v.x * v.x + v.y * v.y + v.z * v.z), k = th > 0 ? sin(th / 2) / th : 0.5;
    dq r = {cos(th / 2), k * v.x, k * v.y, k * v.z};
    return r;
}
static dq d_normalize(dq q)
{
    double n = sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    dq r = {q.w / n, q.x / n, q.y / n, q.z / n};
    return r;
}
static dq d_slerp(dq a, dq b, double t)
{
    double d = a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z, th, s, ka, kb;
    if (d < 0) { d = -d; b.w = -b.w; b.x = -b.x; b.y = -b.y; b.z = -b.z; }
    if (d > 0.9995) { ka = 1 - t; kb = t; }
    else { th = acos(d); s = sin(th); ka = sin((1 - t) * th) / s; kb = sin(t * th) / s; }
    {
        dq r = {ka * a.w + kb * b.w, ka * a.x + kb * b.x, ka * a.y + kb * b.y, ka * a.z + kb * b.z};
        return d_normalize(r);
    }
}
static dv d_rotate(dq q, dv v) /* q (0, v) q*, two full products */
{
    dq p = {0, v.x, v.y, v.z}, c = {q.w, -q.x, -q.y, -q.z};
    dq r = d_mul(d_mul(q, p), c);
    dv o = {r.x, r.y, r.z};
    return o;
}

/* ---- one timed loop per (op, implementation); each returns ns per call ---- */
typedef double (*bench_fn)(long n);

static double b_mul_orient(long n)
{
    orient_quat a = in_q[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) a = orient_quat_mul(a, in_q[i & (NIN - 1)]);
    sink = (double)a.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_mul_double(long n)
{
    dq a = in_dq[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) a = d_mul(a, in_dq[i & (NIN - 1)]);
    sink = a.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_exp_orient(long n)
{
    orient_quat a = orient_quat_identity();
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) {
        orient_vec3 v = in_v[i & (NIN - 1)];
        v.x += a.x * ORIENT_R(1e-3); /* dependency on the previous result */
        a = orient_quat_exp(v);
    }
    sink = (double)a.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_exp_double(long n)
{
    dq a = {1, 0, 0, 0};
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) {
        dv v = in_dv[i & (NIN - 1)];
        v.x += a.x * 1e-3;
        a = d_exp(v);
    }
    sink = a.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_slerp_orient(long n)
{
    orient_quat a = in_q[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) a = orient_quat_slerp(a, in_q[i & (NIN - 1)], ORIENT_R(0.3));
    sink = (double)a.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_slerp_double(long n)
{
    dq a = in_dq[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) a = d_slerp(a, in_dq[i & (NIN - 1)], 0.3);
    sink = a.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_rotate_orient(long n)
{
    orient_vec3 v = in_v[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) v = orient_quat_rotate(in_q[i & (NIN - 1)], v);
    sink = (double)v.x;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_rotate_double(long n)
{
    dv v = in_dv[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) v = d_rotate(in_dq[i & (NIN - 1)], v);
    sink = v.x;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_integrate_orient(long n)
{
    orient_quat q = orient_quat_identity();
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) q = orient_quat_integrate(q, in_v[i & (NIN - 1)], ORIENT_R(0.005));
    sink = (double)q.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_integrate_double(long n)
{
    dq q = {1, 0, 0, 0};
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) {
        dv w = in_dv[i & (NIN - 1)];
        dv v = {w.x * 0.005, w.y * 0.005, w.z * 0.005};
        q = d_normalize(d_mul(q, d_exp(v)));
    }
    sink = q.w;
    return (now_s() - t0) / (double)n * 1e9;
}

#ifdef ORIENT_BENCH_FUSION
static FusionQuaternion fq_in[NIN];
static FusionVector fv_in[NIN];
static double b_mul_fusion(long n)
{
    FusionQuaternion a = fq_in[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) a = FusionQuaternionProduct(a, fq_in[i & (NIN - 1)]);
    sink = (double)a.element.w;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_rotate_fusion(long n) /* Fusion rotates through the matrix (as FusionAhrsGetEarthAcceleration) */
{
    FusionVector v = fv_in[0];
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) v = FusionMatrixMultiply(FusionQuaternionToMatrix(fq_in[i & (NIN - 1)]), v);
    sink = (double)v.axis.x;
    return (now_s() - t0) / (double)n * 1e9;
}
static double b_integrate_fusion(long n) /* FusionAhrs.c's gyro step: first order, then FusionQuaternionNormalise */
{
    FusionQuaternion q = {.element = {1, 0, 0, 0}};
    long i;
    double t0 = now_s();
    for (i = 0; i < n; i++) {
        const FusionVector half = FusionVectorScale(fv_in[i & (NIN - 1)], 0.5f * 0.005f);
        q = FusionQuaternionAdd(q, FusionQuaternionVectorProduct(q, half));
        q = FusionQuaternionNormalise(q);
    }
    sink = (double)q.element.w;
    return (now_s() - t0) / (double)n * 1e9;
}
#endif

static double best_of(bench_fn f, long n)
{
    double best = 1e300;
    int r;
    for (r = 0; r < 5; r++) {
        double t = f(n);
        if (t < best) best = t;
    }
    return best;
}

static void row(const char *op, bench_fn mine, const char *peer, bench_fn other, long n)
{
    double a = best_of(mine, n);
    if (other) {
        double b = best_of(other, n);
        printf("%-14s %10.2f   %-14s %10.2f %8.2f\n", op, a, peer, b, a / b);
    } else {
        printf("%-14s %10.2f   %-14s %10s %8s\n", op, a, peer, "-", "-");
    }
}

int main(int argc, char **argv)
{
    long n = argc > 1 ? atol(argv[1]) : 2000000;
    int i;
    unsigned s = 1u;
    if (n <= 0) {
        fprintf(stderr, "bench_math: iterations must be a positive integer, got '%s'\n", argv[1]);
        return 2;
    }
    for (i = 0; i < NIN; i++) { /* deterministic inputs: unit quaternions, rates up to ~2 rad/s */
        double r[7];
        int k;
        for (k = 0; k < 7; k++) {
            s = s * 1103515245u + 12345u;
            r[k] = ((double)(s >> 8) / 16777216.0) * 2 - 1;
        }
        in_dq[i] = d_exp((dv){2 * r[0], 2 * r[1], 2 * r[2]});
        in_dv[i] = (dv){2 * r[4], 2 * r[5], 2 * r[6]};
        in_q[i] = orient_quat_make((orient_real)in_dq[i].w, (orient_real)in_dq[i].x, (orient_real)in_dq[i].y,
                                   (orient_real)in_dq[i].z);
        in_v[i] = orient_vec3_make((orient_real)in_dv[i].x, (orient_real)in_dv[i].y, (orient_real)in_dv[i].z);
#ifdef ORIENT_BENCH_FUSION
        fq_in[i].element.w = (float)in_dq[i].w;
        fq_in[i].element.x = (float)in_dq[i].x;
        fq_in[i].element.y = (float)in_dq[i].y;
        fq_in[i].element.z = (float)in_dq[i].z;
        fv_in[i].axis.x = (float)in_dv[i].x;
        fv_in[i].axis.y = (float)in_dv[i].y;
        fv_in[i].axis.z = (float)in_dv[i].z;
#endif
    }
    printf("bench_math: ns per call (latency, dependency chain), best of 5 x %ld calls; orient core in %s\n", n,
           ORIENT_DOUBLE ? "double" : "float");
    printf("%-14s %10s   %-14s %10s %8s\n", "op", "orient ns", "peer", "peer ns", "ratio");
    row("quat_mul", b_mul_orient, "naive-double", b_mul_double, n);
    row("exp_map", b_exp_orient, "naive-double", b_exp_double, n);
    row("slerp", b_slerp_orient, "naive-double", b_slerp_double, n);
    row("rotate_vec", b_rotate_orient, "naive-double", b_rotate_double, n);
    row("integrate", b_integrate_orient, "naive-double", b_integrate_double, n);
#ifdef ORIENT_BENCH_FUSION
    row("quat_mul", b_mul_orient, "Fusion", b_mul_fusion, n);
    row("exp_map", b_exp_orient, "Fusion (none)", NULL, n);
    row("slerp", b_slerp_orient, "Fusion (none)", NULL, n);
    row("rotate_vec", b_rotate_orient, "Fusion q->mat", b_rotate_fusion, n);
    row("integrate", b_integrate_orient, "Fusion 1st-ord", b_integrate_fusion, n);
#else
    printf("(Fusion peers not built: run bench/bench_math.sh)\n");
#endif
    return 0;
}
