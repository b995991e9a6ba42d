/* SPDX-License-Identifier: MIT */
/*
 * test_rotation.c - the rotation core (orient/{vec3,quat,mat3,euler,interp}.h) against the shared vectors
 * (tests/vectors/rotation.txt, oracle: scipy + float64 closed forms), property tests over the regimes named
 * in the issue (identity, tiny 1e-8, small, random, near pi, pi, w < 0, gimbal lock), totality on degenerate
 * input, the spline, and the long-run renormalization test of orient_quat_integrate.
 *
 * Tolerances are multiples of ORIENT_EPSILON, so the same test checks the float and the ORIENT_DOUBLE build.
 */
/* This file checks float results in double on purpose (float -> double is exact); -Wdouble-promotion is
 * meant for accidental double arithmetic in float code, which is not what happens here. */
#pragma GCC diagnostic ignored "-Wdouble-promotion"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "orient/config.h"
#include "orient/error.h"
#include "orient/euler.h"
#include "orient/interp.h"
#include "orient/mat3.h"
#include "orient/quat.h"
#include "orient/vec3.h"
#include "check.h"
#include "dquat.h"
#include "vecfile.h"

#ifndef ORIENT_SOURCE_DIR
#define ORIENT_SOURCE_DIR "."
#endif

/* Comparison tolerance: 100 eps (1.2e-5 in float, the "about 1e-5" of the vector format; 2.2e-14 in double). */
#define TOL (100.0 * (double)ORIENT_EPSILON)
#define PI 3.14159265358979323846

typedef orient_real R;

/* ---------- double-precision helpers (the test's own plain math, independent of the core) ---------- */
static dquat dq4(const double *a) { dquat r = {a[0], a[1], a[2], a[3]}; return r; }
static orient_quat fq4(const double *a) { return orient_quat_make((R)a[0], (R)a[1], (R)a[2], (R)a[3]); }
static orient_vec3 fv3(const double *a) { return orient_vec3_make((R)a[0], (R)a[1], (R)a[2]); }
static orient_mat3 fm9(const double *a)
{
    orient_mat3 m;
    int i;
    for (i = 0; i < 9; i++) m.m[i / 3][i % 3] = (R)a[i];
    return m;
}

/* Rz(yaw) Ry(pitch) Rx(roll) and Rz(a) Rx(b) Rz(c) in double, from elementary quaternions. */
static dquat dq_rpy(double roll, double pitch, double yaw)
{
    dquat qz = {cos(yaw / 2), 0, 0, sin(yaw / 2)}, qy = {cos(pitch / 2), 0, sin(pitch / 2), 0};
    dquat qx = {cos(roll / 2), sin(roll / 2), 0, 0};
    return dq_mul(dq_mul(qz, qy), qx);
}
static dquat dq_zxz(double a, double b, double c)
{
    dquat qa = {cos(a / 2), 0, 0, sin(a / 2)}, qb = {cos(b / 2), sin(b / 2), 0, 0};
    dquat qc = {cos(c / 2), 0, 0, sin(c / 2)};
    return dq_mul(dq_mul(qa, qb), qc);
}
/* Difference of two angles modulo 2 pi, in [0, pi]. */
static double angdiff(double a, double b)
{
    double d = fmod(fabs(a - b), 2 * PI);
    return d > PI ? 2 * PI - d : d;
}
static double qdist_sign(orient_quat a, dquat b) /* component distance up to sign */
{
    double p = fabs(a.w - b.w) + fabs(a.x - b.x) + fabs(a.y - b.y) + fabs(a.z - b.z);
    double m = fabs(a.w + b.w) + fabs(a.x + b.x) + fabs(a.y + b.y) + fabs(a.z + b.z);
    return p < m ? p : m;
}
static double qdist(orient_quat a, dquat b)
{
    double d = fabs(a.w - b.w), e;
    if ((e = fabs(a.x - b.x)) > d) d = e;
    if ((e = fabs(a.y - b.y)) > d) d = e;
    if ((e = fabs(a.z - b.z)) > d) d = e;
    return d;
}
static int qfinite(orient_quat q) { return isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z); }
static int vfinite(orient_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }
static int mfinite(orient_mat3 m)
{
    int i;
    for (i = 0; i < 9; i++)
        if (!isfinite(m.m[i / 3][i % 3])) return 0;
    return 1;
}
static double vdist(orient_vec3 a, const double *b)
{
    double d = fabs(a.x - b[0]), e;
    if ((e = fabs(a.y - b[1])) > d) d = e;
    if ((e = fabs(a.z - b[2])) > d) d = e;
    return d;
}
static double mdist(orient_mat3 a, const double *b)
{
    double d = 0, e;
    int i;
    for (i = 0; i < 9; i++)
        if ((e = fabs(a.m[i / 3][i % 3] - b[i])) > d) d = e;
    return d;
}
static double orthonormality_error(orient_mat3 m)
{
    orient_mat3 p = orient_mat3_mul(orient_mat3_transpose(m), m);
    double d = 0, e;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if ((e = fabs(p.m[i][j] - (i == j ? 1.0 : 0.0))) > d) d = e;
    return d;
}

/* Deterministic generator (splitmix64), so every run tests the same inputs. */
static uint64_t rng_state = 0x0123456789abcdefULL;
static double urand(void) /* [0, 1) */
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}
static double srand1(void) { return 2 * urand() - 1; }
static orient_vec3 rand_axis(void)
{
    for (;;) {
        double x = srand1(), y = srand1(), z = srand1(), n = sqrt(x * x + y * y + z * z);
        if (n > 0.1 && n <= 1) return orient_vec3_make((R)(x / n), (R)(y / n), (R)(z / n));
    }
}
static orient_quat rand_quat(void) { return orient_quat_from_axis_angle(rand_axis(), (R)(PI * urand())); }

/* A quaternion of each regime: identity, tiny (1e-8 rad), small, random, near pi, pi, w < 0 (k = 0..6). */
#define NREGIMES 7
static const char *const regime_name[NREGIMES] = {"identity", "tiny", "small", "random", "near_pi", "pi", "w_neg"};
static orient_quat regime_quat(int k)
{
    orient_vec3 a = rand_axis();
    switch (k) {
    case 0: return orient_quat_identity();
    case 1: return orient_quat_from_axis_angle(a, (R)(1e-8 * (1 + urand())));
    case 2: return orient_quat_from_axis_angle(a, (R)(1e-3 * (1 + urand())));
    case 3: return rand_quat();
    case 4: return orient_quat_from_axis_angle(a, (R)(PI - 1e-3 * urand()));
    case 5: return orient_quat_make(0, a.x, a.y, a.z);
    default: {
        orient_quat q = rand_quat();
        return orient_quat_make((R)(-fabs(q.w) - 0.01), q.x, q.y, q.z);
    }
    }
}

/* ---------------------------------------- the shared vectors ---------------------------------------- */
typedef struct { const char *op; int nin, nout; } op_arity;
static const op_arity ops[] = {
    {"quat_mul", 8, 4}, {"quat_inv", 4, 4}, {"quat_rotate", 7, 3}, {"quat_angle", 8, 1},
    {"quat_exp", 3, 4}, {"quat_log", 4, 3}, {"axis_angle_quat", 4, 4}, {"axis_angle_mat", 4, 9},
    {"mat_from_quat", 4, 9}, {"mat_to_quat", 9, 4}, {"rpy_to_quat", 3, 4}, {"quat_to_rpy", 4, 3},
    {"zxz_to_quat", 3, 4}, {"quat_to_zxz", 4, 3}, {"slerp", 9, 4}, {"quat_pow", 5, 4},
    {"nearest_rotation", 9, 9},
};

static void check_vector(const vecfile *vf, long *counts)
{
    const double *in = vf->in, *out = vf->out;
    const char *op = vf->op;
    size_t k;
    int found = -1;
    double scale = 1, err = 0;
    int i;
    for (k = 0; k < sizeof ops / sizeof ops[0]; k++)
        if (strcmp(op, ops[k].op) == 0) found = (int)k;
    CHECK_MSG(found >= 0, "%s:%ld: unknown op '%s'", vf->path, vf->line, op);
    if (found < 0) return;
    CHECK_MSG(vf->nin == ops[found].nin && vf->nout == ops[found].nout,
              "%s:%ld: %s takes %d : %d numbers, line has %d : %d", vf->path, vf->line, op, ops[found].nin,
              ops[found].nout, vf->nin, vf->nout);
    if (vf->nin != ops[found].nin || vf->nout != ops[found].nout) return;
    counts[found]++;
    for (i = 0; i < vf->nin; i++)
        if (fabs(in[i]) > scale) scale = fabs(in[i]);

#define EXPECT(e, tol)                                                                                      \
    CHECK_MSG((err = (e)) <= (tol), "%s:%ld: %s %s: error %.3g > tolerance %.3g", vf->path, vf->line, op,   \
              vf->tag, err, (double)(tol))

    if (strcmp(op, "quat_mul") == 0) {
        EXPECT(qdist(orient_quat_mul(fq4(in), fq4(in + 4)), dq4(out)), TOL * scale * scale);
    } else if (strcmp(op, "quat_inv") == 0) {
        double n2 = in[0] * in[0] + in[1] * in[1] + in[2] * in[2] + in[3] * in[3];
        EXPECT(qdist(orient_quat_inv(fq4(in)), dq4(out)), TOL * (n2 > 0 ? 1 / sqrt(n2) : 1));
    } else if (strcmp(op, "quat_rotate") == 0) {
        double vn = sqrt(in[4] * in[4] + in[5] * in[5] + in[6] * in[6]);
        EXPECT(vdist(orient_quat_rotate(fq4(in), fv3(in + 4)), out), TOL * (vn > 1 ? vn : 1));
    } else if (strcmp(op, "quat_angle") == 0) {
        EXPECT(fabs(orient_quat_angle_between(fq4(in), fq4(in + 4)) - out[0]), TOL);
    } else if (strcmp(op, "quat_exp") == 0) {
        EXPECT(qdist(orient_quat_exp(fv3(in)), dq4(out)), TOL * scale);
    } else if (strcmp(op, "quat_log") == 0) {
        orient_vec3 r = orient_quat_log(fq4(in));
        double rn = sqrt((double)r.x * r.x + (double)r.y * r.y + (double)r.z * r.z);
        CHECK_MSG(rn <= PI + TOL, "%s:%ld: log angle %.9g > pi", vf->path, vf->line, rn);
        /* As a rotation always; component-wise except at exactly pi, where +-axis * pi are both right. */
        EXPECT(dq_angle(dq(orient_quat_exp(r)), dq4(in)), TOL);
        if (strcmp(vf->tag, "pi") != 0) EXPECT(vdist(r, out), TOL);
    } else if (strcmp(op, "axis_angle_quat") == 0) {
        EXPECT(qdist(orient_quat_from_axis_angle(fv3(in), (R)in[3]), dq4(out)), TOL * (1 + fabs(in[3])));
    } else if (strcmp(op, "axis_angle_mat") == 0) {
        EXPECT(mdist(orient_mat3_from_axis_angle(fv3(in), (R)in[3]), out), TOL * (1 + fabs(in[3])));
    } else if (strcmp(op, "mat_from_quat") == 0) {
        EXPECT(mdist(orient_mat3_from_quat(fq4(in)), out), TOL);
    } else if (strcmp(op, "mat_to_quat") == 0) {
        orient_quat q = orient_mat3_to_quat(fm9(in));
        CHECK_MSG(q.w >= 0, "%s:%ld: mat_to_quat gave w < 0", vf->path, vf->line);
        EXPECT(qdist_sign(q, dq4(out)), TOL);
    } else if (strcmp(op, "rpy_to_quat") == 0) {
        EXPECT(qdist(orient_quat_from_rpy(fv3(in)), dq4(out)), TOL * scale);
        {
            orient_mat3 m = orient_mat3_from_rpy(fv3(in)), mq = orient_mat3_from_quat(fq4(out));
            double d = 0, e;
            for (i = 0; i < 9; i++)
                if ((e = fabs(m.m[i / 3][i % 3] - mq.m[i / 3][i % 3])) > d) d = e;
            EXPECT(d, TOL * scale);
        }
    } else if (strcmp(op, "zxz_to_quat") == 0) {
        orient_mat3 m = orient_mat3_from_zxz(fv3(in)), mq = orient_mat3_from_quat(fq4(out));
        double d = 0, e;
        EXPECT(qdist(orient_quat_from_zxz(fv3(in)), dq4(out)), TOL * scale);
        for (i = 0; i < 9; i++)
            if ((e = fabs(m.m[i / 3][i % 3] - mq.m[i / 3][i % 3])) > d) d = e;
        EXPECT(d, TOL * scale);
    } else if (strcmp(op, "quat_to_rpy") == 0 || strcmp(op, "quat_to_zxz") == 0) {
        int rpy = op[8] == 'r';
        int gimbal = strcmp(vf->tag, "gimbal") == 0, near = strstr(vf->tag, "gimbal") != NULL;
        orient_quat q = fq4(in);
        orient_vec3 e = rpy ? orient_quat_to_rpy(q) : orient_quat_to_zxz(q);
        orient_vec3 em = rpy ? orient_mat3_to_rpy(orient_mat3_from_quat(q)) : orient_mat3_to_zxz(orient_mat3_from_quat(q));
        dquat back = rpy ? dq_rpy(e.x, e.y, e.z) : dq_zxz(e.x, e.y, e.z);
        dquat backm = rpy ? dq_rpy(em.x, em.y, em.z) : dq_zxz(em.x, em.y, em.z);
        /* Ranges: (-pi, pi] for the outer angles, [-pi/2, pi/2] or [0, pi] for the middle one. */
        CHECK_MSG(e.x > -ORIENT_PI && e.x <= ORIENT_PI && e.z > -ORIENT_PI && e.z <= ORIENT_PI &&
                      (rpy ? (e.y >= -ORIENT_PI / 2 && e.y <= ORIENT_PI / 2) : (e.y >= 0 && e.y <= ORIENT_PI)),
                  "%s:%ld: angles (%g %g %g) out of range", vf->path, vf->line, (double)e.x, (double)e.y,
                  (double)e.z);
        EXPECT(dq_angle(back, dq4(in)), TOL);
        EXPECT(dq_angle(backm, dq4(in)), TOL);
        if (gimbal) {
            /* canonical: roll = 0 (RPY) or c = 0 (ZXZ), and the middle angle exactly at the lock */
            EXPECT(fabs(rpy ? e.x : e.z), 0.0);
            EXPECT(fabs(e.y - out[1]), TOL);
            EXPECT(rpy ? angdiff(e.z, out[2]) : angdiff(e.x, out[0]), TOL);
        } else if (!near) {
            EXPECT(angdiff(e.x, out[0]), TOL);
            EXPECT(fabs(e.y - out[1]), TOL);
            EXPECT(angdiff(e.z, out[2]), TOL);
        }
    } else if (strcmp(op, "slerp") == 0) {
        EXPECT(qdist_sign(orient_quat_slerp(fq4(in), fq4(in + 4), (R)in[8]), dq4(out)), TOL);
    } else if (strcmp(op, "quat_pow") == 0) {
        EXPECT(qdist_sign(orient_quat_pow(fq4(in), (R)in[4]), dq4(out)), TOL * (1 + fabs(in[4])));
    } else if (strcmp(op, "nearest_rotation") == 0) {
        int ok = -1;
        orient_mat3 r = orient_mat3_nearest_rotation(fm9(in), &ok);
        EXPECT(mdist(r, out), TOL * 10);
        CHECK_MSG(ok == (strcmp(vf->tag, "singular") != 0), "%s:%ld: ok = %d", vf->path, vf->line, ok);
    }
#undef EXPECT
}

static void test_vectors(void)
{
    const char *path = ORIENT_SOURCE_DIR "/tests/vectors/rotation.txt";
    vecfile vfs, *vf = &vfs;
    long counts[sizeof ops / sizeof ops[0]] = {0}, total = 0;
    int rc;
    size_t k;
    rc = vecfile_open(vf, path);
    CHECK_MSG(rc == 0, "%s", vf->err);
    if (rc != 0) return;
    while ((rc = vecfile_next(vf)) == 1) {
        check_vector(vf, counts);
        total++;
    }
    CHECK_MSG(rc == 0, "%s", vf->err);
    vecfile_close(vf);
    printf("vectors: %ld cases from %s\n", total, path);
    for (k = 0; k < sizeof ops / sizeof ops[0]; k++)
        CHECK_MSG(counts[k] > 0, "no vectors for op %s", ops[k].op);
}

/* ---------------------------------------- property tests ---------------------------------------- */
static void test_group_identities(void)
{
    int k, rep;
    for (k = 0; k < NREGIMES; k++) {
        for (rep = 0; rep < 20; rep++) {
            orient_quat q = regime_quat(k), p = regime_quat(3);
            orient_quat u = orient_quat_normalize(q);
            orient_vec3 r = orient_quat_log(q);
            orient_quat e = orient_quat_exp(r);
            orient_quat id = orient_quat_mul(q, orient_quat_inv(q));
            orient_quat id2 = orient_quat_mul(orient_quat_inv(q), q);
            orient_quat c = orient_quat_mul(orient_quat_mul(p, q), orient_quat_inv(q));
            double th = sqrt((double)r.x * r.x + (double)r.y * r.y + (double)r.z * r.z);
            /* exp(log q) = +-q, as components (exact up to sign) */
            CHECK_MSG(qdist_sign(e, dq(u)) <= TOL, "%s: exp(log q) off by %g", regime_name[k], qdist_sign(e, dq(u)));
            CHECK_MSG(th <= PI + TOL, "%s: log angle %g", regime_name[k], th);
            CHECK_MSG(qdist(id, dq(orient_quat_identity())) <= TOL && qdist(id2, dq(orient_quat_identity())) <= TOL,
                      "%s: q q^-1 != 1", regime_name[k]);
            CHECK_MSG(qdist(c, dq(p)) <= TOL, "%s: p q q^-1 != p", regime_name[k]);
            /* log(exp(v)) = v for |v| < pi (at pi the sign of the axis is free); relative near zero. */
            if (th < PI - 1e-2) {
                orient_vec3 r2 = orient_quat_log(orient_quat_exp(r));
                double d[3] = {r.x, r.y, r.z};
                CHECK_MSG(vdist(r2, d) <= TOL * (th > 0 ? th : 1), "%s: log(exp(v)) off by %g", regime_name[k],
                          vdist(r2, d));
            }
            /* axis-angle agrees with exp and with Rodrigues' matrix */
            {
                orient_vec3 ax;
                orient_real an;
                orient_quat_to_axis_angle(q, &ax, &an);
                CHECK_MSG(fabs(an - th) <= TOL * (th > 1 ? th : 1) &&
                              qdist_sign(orient_quat_from_axis_angle(ax, an), dq(u)) <= TOL,
                          "%s: axis-angle round trip", regime_name[k]);
                CHECK_MSG(orthonormality_error(orient_mat3_from_axis_angle(ax, an)) <= TOL,
                          "%s: Rodrigues matrix not orthonormal", regime_name[k]);
                {
                    orient_mat3 ma = orient_mat3_from_axis_angle(ax, an), mq = orient_mat3_from_quat(q);
                    double dd = 0, ee;
                    int i;
                    for (i = 0; i < 9; i++)
                        if ((ee = fabs(ma.m[i / 3][i % 3] - mq.m[i / 3][i % 3])) > dd) dd = ee;
                    CHECK_MSG(dd <= TOL, "%s: Rodrigues != from_quat by %g", regime_name[k], dd);
                }
            }
            /* matrix round trips */
            {
                orient_mat3 m = orient_mat3_from_quat(q);
                orient_quat q2 = orient_mat3_to_quat(m);
                orient_mat3 m2 = orient_mat3_from_quat(q2);
                orient_vec3 v = rand_axis();
                orient_vec3 a = orient_quat_rotate(u, v), b = orient_mat3_mul_vec(m, v);
                double bd[3] = {b.x, b.y, b.z};
                double md[9];
                int i;
                for (i = 0; i < 9; i++) md[i] = m.m[i / 3][i % 3];
                CHECK_MSG(qdist_sign(q2, dq(u)) <= TOL && q2.w >= 0, "%s: to_quat(from_quat(q)) != q", regime_name[k]);
                CHECK_MSG(mdist(m2, md) <= TOL, "%s: matrix round trip", regime_name[k]);
                CHECK_MSG(orthonormality_error(m) <= TOL && fabs(orient_mat3_det(m) - 1) <= TOL,
                          "%s: from_quat not a rotation", regime_name[k]);
                CHECK_MSG(vdist(a, bd) <= TOL, "%s: quat_rotate != R v", regime_name[k]);
                /* composition: R(p q) = R(p) R(q) */
                {
                    orient_mat3 pq = orient_mat3_mul(orient_mat3_from_quat(p), m);
                    orient_mat3 pq2 = orient_mat3_from_quat(orient_quat_mul(p, q));
                    for (i = 0; i < 9; i++) md[i] = pq.m[i / 3][i % 3];
                    CHECK_MSG(mdist(pq2, md) <= TOL, "%s: R(pq) != R(p)R(q)", regime_name[k]);
                }
            }
            /* angle_between: symmetric, matches the log angle, invariant under sign flips */
            {
                orient_quat mq = orient_quat_make(-u.w, -u.x, -u.y, -u.z);
                double ab = orient_quat_angle_between(orient_quat_identity(), q);
                CHECK_MSG(fabs(ab - th) <= TOL, "%s: angle_between %g vs log %g", regime_name[k], ab, th);
                CHECK(fabs(orient_quat_angle_between(p, q) - orient_quat_angle_between(q, p)) <= TOL);
                CHECK(orient_quat_angle_between(u, mq) <= TOL);
            }
        }
    }
    /* canonical sign representative */
    {
        orient_quat c = orient_quat_canonical(orient_quat_make(0, 0, -1, 0));
        CHECK(c.y > 0);
        c = orient_quat_canonical(orient_quat_make(-0.5f, 0.5f, 0.5f, 0.5f));
        CHECK(c.w > 0 && c.x < 0);
        c = orient_quat_canonical(orient_quat_make(0, 0, 0, -1));
        CHECK(c.z > 0);
    }
    /* Tiny and subnormal rotation vectors are exact: exp gives (1, v/2), log gives 2 v back. */
    {
        R s = (R)1e-30;
        orient_quat e = orient_quat_exp(orient_vec3_make(s, -2 * s, 3 * s));
        orient_vec3 l;
        CHECK(e.w >= 1 && e.x > 0 && fabs(e.x / s - 0.5) <= TOL && fabs(e.z / s - 1.5) <= TOL);
        l = orient_quat_log(e);
        CHECK(fabs(l.x / s - 1) <= TOL && fabs(l.y / s + 2) <= TOL && fabs(l.z / s - 3) <= TOL);
        e = orient_quat_exp(orient_vec3_make((R)1e-8, 0, 0));
        CHECK_NEAR(e.x, 5e-9, 5e-9 * TOL);
    }
}

static void test_euler(void)
{
    int rep, k;
    const double lock[] = {PI / 2, -PI / 2};
    /* away from the singularity: angles come back */
    for (rep = 0; rep < 300; rep++) {
        double r = PI * srand1() * 0.999, p = (PI / 2) * srand1() * 0.98, y = PI * srand1() * 0.999;
        orient_vec3 in = orient_vec3_make((R)r, (R)p, (R)y);
        orient_vec3 o = orient_quat_to_rpy(orient_quat_from_rpy(in));
        orient_vec3 om = orient_mat3_to_rpy(orient_mat3_from_rpy(in));
        double a = PI * srand1() * 0.999, b = PI * (0.01 + 0.98 * urand()), c = PI * srand1() * 0.999;
        orient_vec3 zin = orient_vec3_make((R)a, (R)b, (R)c);
        orient_vec3 z = orient_quat_to_zxz(orient_quat_from_zxz(zin));
        orient_vec3 zm = orient_mat3_to_zxz(orient_mat3_from_zxz(zin));
        /* error in the angles grows as 1/cos(pitch) (1/sin(b)) near the lock */
        double tr = TOL / cos(p), tz = TOL / sin(b);
        CHECK_MSG(angdiff(o.x, in.x) <= tr && fabs(o.y - in.y) <= TOL && angdiff(o.z, in.z) <= tr,
                  "rpy round trip (%g %g %g) -> (%g %g %g)", r, p, y, (double)o.x, (double)o.y, (double)o.z);
        CHECK_MSG(angdiff(om.x, in.x) <= tr && fabs(om.y - in.y) <= TOL && angdiff(om.z, in.z) <= tr,
                  "rpy matrix round trip (%g %g %g)", r, p, y);
        CHECK_MSG(angdiff(z.x, zin.x) <= tz && fabs(z.y - zin.y) <= TOL && angdiff(z.z, zin.z) <= tz,
                  "zxz round trip (%g %g %g) -> (%g %g %g)", a, b, c, (double)z.x, (double)z.y, (double)z.z);
        CHECK_MSG(angdiff(zm.x, zin.x) <= tz && fabs(zm.y - zin.y) <= TOL && angdiff(zm.z, zin.z) <= tz,
                  "zxz matrix round trip (%g %g %g)", a, b, c);
    }
    /* the documented example: RPY(0, 90, 0) and RPY(90, 90, 90 deg) are one orientation; both give (0, 90, 0) */
    {
        orient_quat q1 = orient_quat_from_rpy(orient_vec3_make(0, ORIENT_PI / 2, 0));
        orient_quat q2 = orient_quat_from_rpy(orient_vec3_make(ORIENT_PI / 2, ORIENT_PI / 2, ORIENT_PI / 2));
        orient_vec3 e1 = orient_quat_to_rpy(q1), e2 = orient_quat_to_rpy(q2);
        CHECK(orient_quat_angle_between(q1, q2) <= TOL);
        CHECK(fabs(e1.x) <= 0 && fabs(e1.y - PI / 2) <= TOL && fabs(e1.z) <= TOL);
        CHECK(fabs(e2.x) <= 0 && fabs(e2.y - PI / 2) <= TOL && fabs(e2.z) <= TOL);
    }
    /* sweep through the lock: the extracted angles always reproduce the rotation; at the lock roll / c = 0 */
    for (k = 0; k < 2; k++) {
        const double deltas[] = {1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-9, 0};
        size_t j;
        for (j = 0; j < sizeof deltas / sizeof deltas[0]; j++) {
            for (rep = 0; rep < 20; rep++) {
                double r = PI * srand1() * 0.999, y = PI * srand1() * 0.999;
                double p = lock[k] - (k == 0 ? 1 : -1) * deltas[j];
                double b = k == 0 ? deltas[j] : PI - deltas[j];
                dquat want = dq_rpy((R)r, (R)p, (R)y), wantz = dq_zxz((R)r, (R)b, (R)y);
                orient_quat q = orient_quat_from_rpy(orient_vec3_make((R)r, (R)p, (R)y));
                orient_quat qz = orient_quat_from_zxz(orient_vec3_make((R)r, (R)b, (R)y));
                orient_vec3 e = orient_quat_to_rpy(q), em = orient_mat3_to_rpy(orient_mat3_from_quat(q));
                orient_vec3 z = orient_quat_to_zxz(qz), zm = orient_mat3_to_zxz(orient_mat3_from_quat(qz));
                CHECK_MSG(dq_angle(dq_rpy(e.x, e.y, e.z), want) <= TOL &&
                              dq_angle(dq_rpy(em.x, em.y, em.z), want) <= TOL,
                          "rpy sweep pitch = %.12g: rotation off by %g", p, dq_angle(dq_rpy(e.x, e.y, e.z), want));
                CHECK_MSG(dq_angle(dq_zxz(z.x, z.y, z.z), wantz) <= TOL &&
                              dq_angle(dq_zxz(zm.x, zm.y, zm.z), wantz) <= TOL,
                          "zxz sweep b = %.12g: rotation off by %g", b, dq_angle(dq_zxz(z.x, z.y, z.z), wantz));
                CHECK(e.y >= -ORIENT_PI / 2 && e.y <= ORIENT_PI / 2 && z.y >= 0 && z.y <= ORIENT_PI);
                if (deltas[j] <= 0) {
                    CHECK_MSG(fabs(e.x) <= 0 && fabs(fabs(e.y) - PI / 2) <= TOL, "rpy at lock: (%g %g %g)",
                              (double)e.x, (double)e.y, (double)e.z);
                    CHECK_MSG(fabs(z.z) <= 0, "zxz at lock: (%g %g %g)", (double)z.x, (double)z.y, (double)z.z);
                }
            }
        }
    }
}

static void test_matrices(void)
{
    int rep;
    for (rep = 0; rep < 50; rep++) {
        orient_quat q = rand_quat();
        orient_mat3 r = orient_mat3_from_quat(q), a, s, n, o;
        double rd[9];
        int i, j, ok = 0;
        for (i = 0; i < 9; i++) rd[i] = r.m[i / 3][i % 3];
        /* polar decomposition: R S with S symmetric positive definite gives R back */
        for (i = 0; i < 3; i++)
            for (j = i; j < 3; j++) s.m[i][j] = s.m[j][i] = (R)(i == j ? 1 + 2 * urand() : 0.3 * srand1());
        a = orient_mat3_mul(r, s);
        n = orient_mat3_nearest_rotation(a, &ok);
        CHECK_MSG(ok == 1 && mdist(n, rd) <= 10 * TOL, "nearest_rotation(R S) off by %g", mdist(n, rd));
        /* scale invariance, tiny and huge scales */
        {
            const double scales[] = {1e-30, 1e-3, 1e3, 1e30};
            size_t t;
            for (t = 0; t < sizeof scales / sizeof scales[0]; t++) {
                orient_mat3 b = a;
                for (i = 0; i < 9; i++) b.m[i / 3][i % 3] = (R)(b.m[i / 3][i % 3] * scales[t]);
                ok = 0;
                n = orient_mat3_nearest_rotation(b, &ok);
                CHECK_MSG(ok == 1 && mdist(n, rd) <= 10 * TOL, "nearest_rotation(%g R S) off by %g", scales[t],
                          mdist(n, rd));
            }
        }
        /* a drifted matrix is repaired to a nearby rotation */
        a = r;
        for (i = 0; i < 9; i++) a.m[i / 3][i % 3] += (R)(1e-3 * srand1());
        o = orient_mat3_orthonormalize(a);
        n = orient_mat3_nearest_rotation(a, &ok);
        CHECK_MSG(orthonormality_error(o) <= TOL && fabs(orient_mat3_det(o) - 1) <= TOL, "orthonormalize");
        CHECK_MSG(mdist(o, rd) <= 5e-3, "orthonormalize moved by %g", mdist(o, rd));
        CHECK_MSG(orthonormality_error(n) <= TOL && fabs(orient_mat3_det(n) - 1) <= TOL, "nearest");
        /* the nearest rotation is at least as close (Frobenius) as the re-orthonormalized one and as R */
        {
            double dn = 0, dox = 0, dr = 0;
            for (i = 0; i < 9; i++) {
                double an = a.m[i / 3][i % 3];
                dn += (an - n.m[i / 3][i % 3]) * (an - n.m[i / 3][i % 3]);
                dox += (an - o.m[i / 3][i % 3]) * (an - o.m[i / 3][i % 3]);
                dr += (an - rd[i]) * (an - rd[i]);
            }
            CHECK_MSG(dn <= dox * (1 + TOL) + TOL * TOL && dn <= dr * (1 + TOL) + TOL * TOL,
                      "nearest not nearest: %g vs %g, %g", dn, dox, dr);
        }
        /* det < 0: still a proper rotation, and the best one: no small rotation of it does better */
        a = r;
        for (i = 0; i < 3; i++) a.m[i][2] = -a.m[i][2];
        for (i = 0; i < 9; i++) a.m[i / 3][i % 3] += (R)(0.2 * srand1());
        n = orient_mat3_nearest_rotation(a, &ok);
        CHECK(ok == 1 && orthonormality_error(n) <= TOL && fabs(orient_mat3_det(n) - 1) <= TOL);
        {
            double best = 0;
            int t;
            for (i = 0; i < 9; i++) best += (double)a.m[i / 3][i % 3] * n.m[i / 3][i % 3];
            for (t = 0; t < 20; t++) {
                orient_mat3 p = orient_mat3_mul(n, orient_mat3_from_axis_angle(rand_axis(), (R)1e-2));
                double tr = 0;
                for (i = 0; i < 9; i++) tr += (double)a.m[i / 3][i % 3] * p.m[i / 3][i % 3];
                CHECK_MSG(tr <= best + TOL, "tr(R^T A) not maximal: %g > %g", tr, best);
            }
        }
    }
}

static void test_slerp_pow(void)
{
    int k, rep;
    for (k = 0; k < NREGIMES; k++) {
        for (rep = 0; rep < 20; rep++) {
            orient_quat a = rand_quat();
            orient_quat b = orient_quat_mul(a, regime_quat(k)); /* b - a in regime k */
            orient_quat bn = orient_quat_make(-b.w, -b.x, -b.y, -b.z);
            double th = orient_quat_angle_between(a, b);
            orient_quat s0 = orient_quat_slerp(a, b, 0), s1 = orient_quat_slerp(a, b, 1);
            orient_quat m = orient_quat_slerp(a, b, 0.5f), mn = orient_quat_slerp(a, bn, 0.5f);
            double t = urand();
            orient_quat st = orient_quat_slerp(a, b, (R)t);
            CHECK_MSG(qdist_sign(s0, dq(a)) <= TOL && qdist_sign(s1, dq(orient_quat_normalize(b))) <= TOL,
                      "%s: slerp endpoints", regime_name[k]);
            /* the midpoint halves the angle, and -b gives the same (shorter-arc) curve */
            CHECK_MSG(fabs(orient_quat_angle_between(a, m) - th / 2) <= TOL &&
                          fabs(orient_quat_angle_between(m, b) - th / 2) <= TOL,
                      "%s: slerp midpoint: %g, %g of %g", regime_name[k], (double)orient_quat_angle_between(a, m),
                      (double)orient_quat_angle_between(m, b), th);
            /* At exactly pi (k == 5) both arcs are equally short and either is right. */
            CHECK_MSG(k == 5 || orient_quat_angle_between(m, mn) <= TOL, "%s: slerp(a, -b) != slerp(a, b)",
                      regime_name[k]);
            /* constant angular speed along one geodesic: slerp(t) = a exp(t log(a^-1 b)) */
            CHECK_MSG(fabs(orient_quat_angle_between(a, st) - t * th) <= TOL &&
                          fabs(orient_quat_angle_between(st, b) - (1 - t) * th) <= TOL,
                      "%s: slerp(%g) not at t * angle", regime_name[k], t);
            CHECK(k == 5 || qdist_sign(st, dq(orient_quat_mul(a, orient_quat_pow(orient_quat_mul(orient_quat_conj(a), b),
                                                                                 (R)t)))) <= TOL);
            /* nlerp: endpoints, and on the geodesic (only the speed differs) */
            CHECK(qdist_sign(orient_quat_nlerp(a, b, 0), dq(a)) <= TOL);
            CHECK(qdist_sign(orient_quat_nlerp(a, bn, 1), dq(orient_quat_normalize(b))) <= TOL);
            {
                orient_quat nl = orient_quat_nlerp(a, b, (R)t);
                CHECK(fabs(orient_quat_angle_between(a, nl) + orient_quat_angle_between(nl, b) - th) <= 2 * TOL);
            }
            /* pow: q^(1/n) applied n times gives q; q^0 = 1; q^1 = q */
            {
                orient_quat q = regime_quat(k), r = orient_quat_pow(q, (R)(1.0 / 7)), acc = orient_quat_identity();
                int i;
                for (i = 0; i < 7; i++) acc = orient_quat_mul(acc, r);
                CHECK_MSG(orient_quat_angle_between(acc, q) <= 4 * TOL, "%s: (q^(1/7))^7 off by %g", regime_name[k],
                          (double)orient_quat_angle_between(acc, q));
                CHECK(qdist(orient_quat_pow(q, 0), dq(orient_quat_identity())) <= 0);
                CHECK(qdist_sign(orient_quat_pow(q, 1), dq(orient_quat_normalize(q))) <= TOL);
            }
        }
    }
}

/* Rotation vector of a^-1 b in double (for finite differences of the spline). */
static void dq_logdiff(orient_quat a, orient_quat b, double out[3])
{
    dquat c = {a.w, -a.x, -a.y, -a.z};
    dquat r = dq_mul(c, dq(b));
    double s, k;
    if (r.w < 0) { r.w = -r.w; r.x = -r.x; r.y = -r.y; r.z = -r.z; }
    s = sqrt(r.x * r.x + r.y * r.y + r.z * r.z);
    k = s > 0 ? 2 * atan2(s, r.w) / s : 2;
    out[0] = k * r.x; out[1] = k * r.y; out[2] = k * r.z;
}

static void test_spline(void)
{
    enum { N = 7 };
    orient_quat knots[N];
    R times[N];
    orient_qspline sp;
    int i, rep;
    /* init errors */
    times[0] = 0; times[1] = 1; times[2] = 1;
    knots[0] = knots[1] = knots[2] = orient_quat_identity();
    CHECK(orient_qspline_init(&sp, knots, times, 0) == ORIENT_EINVAL);
    CHECK(orient_qspline_init(&sp, NULL, times, 2) == ORIENT_EINVAL);
    CHECK(orient_qspline_init(&sp, knots, NULL, 2) == ORIENT_EINVAL);
    CHECK(orient_qspline_init(NULL, knots, times, 2) == ORIENT_EINVAL);
    CHECK(orient_qspline_init(&sp, knots, times, 3) == ORIENT_EINVAL); /* equal times */
    times[2] = (R)NAN;
    CHECK(orient_qspline_init(&sp, knots, times, 3) == ORIENT_EINVAL);
    times[2] = 2;
    knots[1] = orient_quat_make(0, 0, 0, 0);
    CHECK(orient_qspline_init(&sp, knots, times, 3) == ORIENT_EINVAL);
    /* n = 1: constant */
    knots[0] = rand_quat();
    CHECK(orient_qspline_init(&sp, knots, times, 1) == ORIENT_OK);
    {
        orient_vec3 w;
        orient_quat q = orient_qspline_eval(&sp, 5, &w);
        CHECK(qdist(q, dq(knots[0])) <= TOL && w.x == 0 && w.y == 0 && w.z == 0);
    }
    /* n = 2: exactly slerp, with a constant rate log(q0^-1 q1) / (t1 - t0) */
    knots[0] = rand_quat();
    knots[1] = orient_quat_mul(knots[0], orient_quat_from_axis_angle(rand_axis(), 1.2f));
    times[0] = 1; times[1] = 3;
    CHECK(orient_qspline_init(&sp, knots, times, 2) == ORIENT_OK);
    for (i = 0; i <= 10; i++) {
        orient_vec3 w;
        R t = (R)(1 + 0.2 * i);
        orient_quat q = orient_qspline_eval(&sp, t, &w);
        orient_vec3 l = orient_quat_log(orient_quat_mul(orient_quat_conj(knots[0]), knots[1]));
        double ld[3] = {l.x / 2, l.y / 2, l.z / 2};
        CHECK_MSG(orient_quat_angle_between(q, orient_quat_slerp(knots[0], knots[1], (R)(0.1 * i))) <= 4 * TOL,
                  "2-knot spline != slerp at %g", (double)t);
        CHECK_MSG(vdist(w, ld) <= 4 * TOL, "2-knot spline rate at %g", (double)t);
    }
    /* n = 7, non-uniform times, large motion */
    for (rep = 0; rep < 10; rep++) {
        times[0] = (R)urand();
        knots[0] = rand_quat();
        for (i = 1; i < N; i++) {
            times[i] = times[i - 1] + (R)(0.2 + urand());
            knots[i] = orient_quat_mul(knots[i - 1], orient_quat_from_axis_angle(rand_axis(), (R)(1.0 * urand())));
        }
        CHECK(orient_qspline_init(&sp, knots, times, N) == ORIENT_OK);
        /* exact at the end knots, near the interior ones, clamped outside */
        CHECK(orient_quat_angle_between(orient_qspline_eval(&sp, times[0], NULL), knots[0]) <= 4 * TOL);
        CHECK(orient_quat_angle_between(orient_qspline_eval(&sp, times[N - 1], NULL), knots[N - 1]) <= 4 * TOL);
        CHECK(orient_quat_angle_between(orient_qspline_eval(&sp, times[0] - 1, NULL), knots[0]) <= TOL);
        CHECK(orient_quat_angle_between(orient_qspline_eval(&sp, times[N - 1] + 1, NULL), knots[N - 1]) <= TOL);
        for (i = 1; i < N - 1; i++) {
            /* a B-spline stays within the size of the knot-to-knot steps next to the knot */
            double dev = orient_quat_angle_between(orient_qspline_eval(&sp, times[i], NULL), knots[i]);
            double step = orient_quat_angle_between(knots[i - 1], knots[i]) + orient_quat_angle_between(knots[i], knots[i + 1]);
            CHECK_MSG(dev <= step / 2, "spline %g rad from knot %d (steps %g)", dev, i, step);
        }
        /* omega = finite-difference derivative, and continuous across every knot */
        for (i = 0; i < N - 1; i++) {
            int j;
            for (j = 1; j <= 9; j++) {
                double t = times[i] + ((double)times[i + 1] - times[i]) * j / 10.0, h = 1e-3, fd[3];
                orient_vec3 w;
                R ta = (R)(t - h), tb = (R)(t + h);
                orient_quat qa = orient_qspline_eval(&sp, ta, NULL), qb = orient_qspline_eval(&sp, tb, NULL);
                double wn, dt = (double)tb - (double)ta;
                orient_qspline_eval(&sp, (R)t, &w);
                wn = orient_vec3_norm(w);
                dq_logdiff(qa, qb, fd);
                fd[0] /= dt; fd[1] /= dt; fd[2] /= dt;
                /* central difference: O(h^2) truncation plus rounding eps / h */
                CHECK_MSG(vdist(w, fd) <= 1e-3 * (1 + wn) + 10 * (double)ORIENT_EPSILON / h,
                          "spline omega at %g: (%g %g %g) vs finite difference (%g %g %g)", t, (double)w.x,
                          (double)w.y, (double)w.z, fd[0], fd[1], fd[2]);
            }
        }
        for (i = 1; i < N - 1; i++) {
            double e = 1e-4 * (times[i + 1] - times[i - 1]);
            orient_vec3 wl, wr, wll, wrr;
            double dw;
            orient_qspline_eval(&sp, (R)(times[i] - e), &wl);
            orient_qspline_eval(&sp, (R)(times[i] + e), &wr);
            orient_qspline_eval(&sp, (R)(times[i] - 2 * e), &wll);
            orient_qspline_eval(&sp, (R)(times[i] + 2 * e), &wrr);
            dw = orient_vec3_norm(orient_vec3_sub(wr, wl));
            /* C1: the rate jump across the knot is O(e); C2: the rate's slope matches on both sides, so the
             * second difference across the knot is O(e^2) and far below the one-sided difference. */
            CHECK_MSG(dw <= 1e-2 * (1 + orient_vec3_norm(wl)), "omega jumps by %g at knot %d", dw, i);
            {
                orient_vec3 sl = orient_vec3_sub(wl, wll), sr = orient_vec3_sub(wrr, wr);
                double accel_l = orient_vec3_norm(sl) / e, accel_r = orient_vec3_norm(sr) / e;
                double jump = orient_vec3_norm(orient_vec3_sub(sr, sl)) / e;
                CHECK_MSG(jump <= 1e-2 * (1 + accel_l + accel_r) +
                                      100 * (double)ORIENT_EPSILON * (1 + orient_vec3_norm(wl)) / e,
                          "angular acceleration jumps at knot %d: %g (%g, %g)", i, jump, accel_l, accel_r);
            }
        }
    }
}

/* Rounding-level accuracy across the regime thresholds (Taylor vs closed form, nlerp fallback): angles from
 * 1e-9 to pi against double closed forms, within a few eps relative. */
static void test_precision(void)
{
    int i, rep;
    for (i = 0; i <= 90; i++) {
        double th = pow(10.0, -9.0 + i * 0.1) > PI ? PI : pow(10.0, -9.0 + i * 0.1);
        for (rep = 0; rep < 4; rep++) {
            orient_vec3 ax = rand_axis();
            double v[3] = {(double)ax.x * th, (double)ax.y * th, (double)ax.z * th};
            orient_vec3 vf = fv3(v);
            double vfd[3] = {vf.x, vf.y, vf.z};
            dquat want = dq_exp(vfd[0], vfd[1], vfd[2]);
            orient_quat e = orient_quat_exp(vf);
            orient_vec3 l = orient_quat_log(e);
            double thf = sqrt(vfd[0] * vfd[0] + vfd[1] * vfd[1] + vfd[2] * vfd[2]);
            /* exp: w to eps, the vector part to eps relative to its size sin(th/2) */
            CHECK_MSG(fabs(e.w - want.w) <= 2 * ORIENT_EPSILON &&
                          qdist(orient_quat_make(0, e.x, e.y, e.z), (dquat){0, want.x, want.y, want.z}) <=
                              4 * ORIENT_EPSILON * sin(thf / 2),
                      "exp at angle %g: off by %g", thf, qdist(e, want));
            /* log(exp(v)) = v to a few eps relative (below pi - 1e-3, where the axis sign is not in question) */
            if (thf < PI - 1e-3)
                CHECK_MSG(vdist(l, vfd) <= 8 * ORIENT_EPSILON * thf, "log(exp(v)) at angle %g: off by %g relative",
                          thf, vdist(l, vfd) / thf);
            /* slerp from identity: angle t * th exactly, through the nlerp fallback and out of it */
            {
                orient_quat a = orient_quat_identity(), b = e;
                const R t = (R)0.3;
                orient_quat m = orient_quat_slerp(a, b, t);
                dquat wm = dq_exp(t * vfd[0], t * vfd[1], t * vfd[2]);
                CHECK_MSG(dq_angle(dq(m), wm) <= 4 * ORIENT_EPSILON * (thf > 1e-3 ? 1 : thf * 1e3) + 2 * ORIENT_EPSILON * thf,
                          "slerp at angle %g: off by %g rad", thf, dq_angle(dq(m), wm));
            }
        }
    }
}

/* Every function on zero / NaN / infinite / huge input: the documented, finite result. */
static void test_totality(void)
{
    const R nan = (R)NAN, inf = (R)INFINITY, huge = (R)1e30;
    orient_quat zero = orient_quat_make(0, 0, 0, 0), qn = orient_quat_make(nan, 0, 0, 0);
    orient_quat qi = orient_quat_make(1, inf, 0, 0), qh = orient_quat_make(huge, huge, 0, 0);
    orient_vec3 v0 = orient_vec3_make(0, 0, 0), vn = orient_vec3_make(0, nan, 0), vi = orient_vec3_make(inf, 0, 0);
    orient_vec3 vh = orient_vec3_make(huge, -huge, huge);
    dquat id = {1, 0, 0, 0};
    orient_quat bad[4];
    orient_vec3 badv[4];
    int i, ok;
    bad[0] = zero; bad[1] = qn; bad[2] = qi; bad[3] = qh;
    badv[0] = v0; badv[1] = vn; badv[2] = vi; badv[3] = vh;
    CHECK(qdist(orient_quat_normalize(zero), id) <= 0 && qdist(orient_quat_normalize(qn), id) <= 0);
    CHECK(qdist(orient_quat_normalize(qi), id) <= 0);
    CHECK(fabs(orient_quat_normalize(qh).w - sqrt(0.5)) <= TOL);
    CHECK(qdist(orient_quat_inv(zero), id) <= 0 && qdist(orient_quat_inv(qn), id) <= 0);
    CHECK(fabs(orient_quat_inv(orient_quat_make((R)1e-30, 0, 0, 0)).w - 1e30) <= 1e30 * TOL);
    CHECK(vdist(orient_vec3_normalize(v0), (const double[3]){0, 0, 0}) <= 0);
    CHECK(vdist(orient_vec3_normalize(vn), (const double[3]){0, 0, 0}) <= 0);
    CHECK(fabs(orient_vec3_normalize(vh).x - 1 / sqrt(3.0)) <= TOL);
    CHECK(fabs(orient_vec3_normalize(orient_vec3_make((R)1e-40, 0, 0)).x - 1) <= 0);
    CHECK(isnan(orient_quat_angle_between(qn, orient_quat_identity()))); /* a measurement: NaN in, NaN out */
    CHECK(orient_quat_angle_between(zero, orient_quat_identity()) <= 0);
    for (i = 0; i < 4; i++) {
        orient_quat q = bad[i];
        orient_vec3 v = badv[i], ax;
        orient_real an = -1;
        orient_mat3 m = orient_mat3_from_quat(q);
        CHECK_MSG(qfinite(orient_quat_exp(v)) && fabs(orient_quat_norm(orient_quat_exp(v)) - 1) <= TOL, "exp %d", i);
        CHECK_MSG(vfinite(orient_quat_log(q)), "log %d", i);
        CHECK_MSG(qfinite(orient_quat_from_axis_angle(v, 1)) && qfinite(orient_quat_from_axis_angle(orient_vec3_make(1, 0, 0), v.y)),
                  "from_axis_angle %d", i);
        orient_quat_to_axis_angle(q, &ax, &an);
        CHECK_MSG(vfinite(ax) && isfinite(an) && an >= 0, "to_axis_angle %d", i);
        CHECK_MSG(qfinite(orient_quat_integrate(q, v, (R)0.01)) && qfinite(orient_quat_integrate(orient_quat_identity(), v, (R)0.01)),
                  "integrate %d", i);
        CHECK_MSG(qfinite(orient_quat_integrate(orient_quat_identity(), orient_vec3_make(1, 0, 0), nan)), "integrate dt %d", i);
        CHECK_MSG(mfinite(m) && orthonormality_error(m) <= TOL, "mat_from_quat %d", i);
        CHECK_MSG(mfinite(orient_mat3_from_axis_angle(v, 1)), "mat_from_axis_angle %d", i);
        CHECK_MSG(vfinite(orient_quat_to_rpy(q)) && vfinite(orient_quat_to_zxz(q)), "to_euler %d", i);
        CHECK_MSG(qfinite(orient_quat_from_rpy(v)) && qfinite(orient_quat_from_zxz(v)), "from_euler %d", i);
        CHECK_MSG(mfinite(orient_mat3_from_rpy(v)) && mfinite(orient_mat3_from_zxz(v)), "mat_from_euler %d", i);
        CHECK_MSG(qfinite(orient_quat_slerp(q, orient_quat_identity(), 0.5f)) &&
                      qfinite(orient_quat_slerp(orient_quat_identity(), q, 0.5f)) &&
                      qfinite(orient_quat_slerp(orient_quat_identity(), rand_quat(), v.y)),
                  "slerp %d", i);
        CHECK_MSG(qfinite(orient_quat_nlerp(q, orient_quat_identity(), 0.5f)), "nlerp %d", i);
        CHECK_MSG(qfinite(orient_quat_pow(q, 0.3f)) && qfinite(orient_quat_pow(rand_quat(), v.y)), "pow %d", i);
        CHECK_MSG(qfinite(orient_quat_canonical(orient_quat_normalize(q))), "canonical %d", i);
    }
    /* exactly opposite inputs to nlerp at t = 1/2 would cancel; the shorter-arc flip prevents it */
    CHECK(qfinite(orient_quat_nlerp(orient_quat_identity(), orient_quat_make(-1, 0, 0, 0), 0.5f)));
    CHECK(qfinite(orient_quat_slerp(orient_quat_identity(), orient_quat_make(-1, 0, 0, 0), 0.5f)));
    /* matrices: NaN, zero and singular */
    {
        orient_mat3 mz, mn = orient_mat3_identity(), r;
        double idm[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        memset(&mz, 0, sizeof mz);
        mn.m[1][2] = nan;
        CHECK(qdist(orient_mat3_to_quat(mn), id) <= 0);
        CHECK(qfinite(orient_mat3_to_quat(mz)));
        ok = 1;
        r = orient_mat3_nearest_rotation(mz, &ok);
        CHECK(ok == 0 && mdist(r, idm) <= 0);
        ok = 1;
        r = orient_mat3_nearest_rotation(mn, &ok);
        CHECK(ok == 0 && mdist(r, idm) <= 0);
        r = orient_mat3_nearest_rotation(mz, NULL);
        CHECK(mdist(r, idm) <= 0);
        CHECK(mfinite(orient_mat3_orthonormalize(mz)) && mfinite(orient_mat3_orthonormalize(mn)));
        CHECK(vfinite(orient_mat3_to_rpy(mn)) && vfinite(orient_mat3_to_zxz(mz)));
    }
    /* spline: NaN time, uninitialized */
    {
        orient_qspline sp;
        orient_quat k[2];
        R t[2] = {0, 1};
        orient_vec3 w;
        k[0] = orient_quat_identity();
        k[1] = rand_quat();
        CHECK(orient_qspline_init(&sp, k, t, 2) == ORIENT_OK);
        CHECK(qfinite(orient_qspline_eval(&sp, nan, &w)) && vfinite(w));
        CHECK(orient_qspline_init(&sp, k, t, 0) == ORIENT_EINVAL);
        CHECK(qfinite(orient_qspline_eval(&sp, 0.5f, &w)) && vfinite(w)); /* a failed init leaves an empty curve */
        CHECK(qfinite(orient_qspline_eval(NULL, 0.5f, &w)));
    }
    for (i = -12; i <= 1; i++) CHECK(orient_strerror(i) != NULL && orient_strerror(i)[0] != '\0');
}

/*
 * 10^7 strapdown steps with orient_quat_integrate (random rates up to 2 rad/s per axis, dt = 5 ms) against a
 * plain double-precision reference fed the same float rates and step.
 *
 * Bound. Each float step commits ~5 roundings per quaternion component at the component's own size (the
 * product w * e_w, three sums, the renormalizing scale); each has std at most u |q_i| / sqrt 3 (u = eps / 2),
 * which makes at most ~1.1 eps rad of rotation error per step (measured: 0.55 eps RMS). Were the steps
 * independent, the error would random-walk to 1.1 sqrt(N) eps = 4.2e-4 rad for N = 1e7. They are not quite:
 * the rounding has a small orientation-dependent bias (~0.03 eps per step) that keeps its direction while the
 * attitude stays within about a radian (~1e4 steps at these rates), so the sums of world-frame step errors over
 * L steps grow as sqrt(L) * 0.55 eps for L <= 100 but as sqrt(L) * 2.8 eps for L >= 1e5 (measured with the
 * float core on x86-64; the same with exact 1/sqrt normalization or without the Taylor branch, so it is the
 * arithmetic, not the algorithm). The effective random-walk coefficient is thus ~3 eps: RMS error
 * 3 sqrt(N) eps = 1.1e-3 rad. The test allows 8 sqrt(N) eps = 3.0e-3 rad (2.7 RMS; a 3-D Gaussian exceeds it
 * with probability ~1e-4). What it rules out is error that grows faster than sqrt(N): a biased step (e.g. a
 * first-order exp, or normalization that shrinks) grows like N and misses by orders of magnitude. In the
 * ORIENT_DOUBLE build the reference has the same precision as the code under test and both errors count: x3.
 * The norm must stay within 1e-6 of 1 at every step.
 */
#ifndef ORIENT_TEST_INTEGRATE_STEPS /* fewer under qemu-system-arm (scripts/cross.sh m4f); the bound scales with N */
#define ORIENT_TEST_INTEGRATE_STEPS 10000000
#endif
static void test_integrate_long(void)
{
    const long N = ORIENT_TEST_INTEGRATE_STEPS;
    const R dt = (R)0.005;
    orient_quat q = orient_quat_identity();
    dquat qd = {1, 0, 0, 0};
    double maxnorm = 0, err, bound = (ORIENT_DOUBLE ? 24 : 8) * sqrt((double)N) * (double)ORIENT_EPSILON;
    long i;
    uint32_t s = 12345u;
    for (i = 0; i < N; i++) {
        orient_vec3 w;
        double n2;
        /* xorshift32: cheap, deterministic rates in [-2, 2) rad/s */
        s ^= s << 13; s ^= s >> 17; s ^= s << 5;
        w.x = (R)((double)(s & 0xffff) * (4.0 / 65536.0) - 2.0);
        w.y = (R)((double)((s >> 16) & 0xffff) * (4.0 / 65536.0) - 2.0);
        s ^= s << 13; s ^= s >> 17; s ^= s << 5;
        w.z = (R)((double)(s & 0xffff) * (4.0 / 65536.0) - 2.0);
        q = orient_quat_integrate(q, w, dt);
        qd = dq_normalize(dq_mul(qd, dq_exp((double)w.x * (double)dt, (double)w.y * (double)dt,
                                            (double)w.z * (double)dt)));
        n2 = fabs(orient_quat_norm(q) - 1.0);
        if (n2 > maxnorm) maxnorm = n2;
    }
    err = dq_angle(dq(q), qd);
    printf("integrate: %ld steps: max | |q| - 1 | = %.3g, angle to double reference = %.3g rad (bound %.3g)\n", N,
           maxnorm, err, bound);
    CHECK_MSG(maxnorm <= 1e-6, "norm drifted by %g", maxnorm);
    CHECK_MSG(err <= bound, "integrated rotation off by %g rad > %g", err, bound);
    CHECK(fabs(dq_norm(qd) - 1) <= 1e-12);
    /* one step agrees with the definition normalize(q exp(w dt)), also for large and tiny steps */
    {
        const double steps[] = {0, 1e-9, 1e-4, 0.3, 3.0, 10.0};
        size_t k;
        for (k = 0; k < sizeof steps / sizeof steps[0]; k++) {
            orient_quat a = rand_quat();
            orient_vec3 ax = rand_axis(), wv = orient_vec3_scale(ax, (R)steps[k]);
            orient_quat r = orient_quat_integrate(a, wv, 1);
            orient_quat d = orient_quat_normalize(orient_quat_mul(a, orient_quat_exp(wv)));
            CHECK_MSG(qdist(r, dq(d)) <= TOL, "integrate step %g", steps[k]);
        }
    }
}

int main(void)
{
    test_vectors();
    test_group_identities();
    test_euler();
    test_matrices();
    test_slerp_pow();
    test_precision();
    test_spline();
    test_totality();
    test_integrate_long();
    return check_report("test_rotation");
}
