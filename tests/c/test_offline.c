/* SPDX-License-Identifier: MIT */
/*
 * test_offline.c - the offline (forward-backward) estimate (orient/offline.h): it beats the online estimate on a
 * simulated recording with a gyro bias and a moving start, in 9D and 6D; a field disturbance of 30 % for 10 s does
 * not turn its heading; a 25 Hz magnetometer, a constant hard iron and a gap are handled; the output is finite, unit and
 * deterministic; bad arguments are refused without touching the outputs.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "orient/batch.h"
#include "orient/error.h"
#include "orient/offline.h"

#define PI 3.14159265358979323846
#define DEGR (PI / 180.0)

typedef struct { double w, x, y, z; } tq;

static tq tq_mul(tq a, tq b)
{
    tq r = {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
    return r;
}

static tq tq_exp(double x, double y, double z)
{
    double a = sqrt(x * x + y * y + z * z);
    tq r = {1, 0, 0, 0};
    if (a < 1e-15) return r;
    double s = sin(a / 2) / a;
    r.w = cos(a / 2);
    r.x = x * s;
    r.y = y * s;
    r.z = z * s;
    return r;
}

/* v_body = q* (x) v_world (x) q */
static void to_body(tq q, const double w[3], double out[3])
{
    tq c = {q.w, -q.x, -q.y, -q.z}, v = {0, w[0], w[1], w[2]};
    tq r = tq_mul(tq_mul(c, v), q);
    out[0] = r.x;
    out[1] = r.y;
    out[2] = r.z;
}

/* BROAD's errors of an estimate against the truth: e = q_est (x) q_truth^-1 */
static void errs(const double *qe, tq qt, double *total, double *heading, double *incl)
{
    tq e = tq_mul((tq){qe[0], qe[1], qe[2], qe[3]}, (tq){qt.w, -qt.x, -qt.y, -qt.z});
    double n = sqrt(e.w * e.w + e.x * e.x + e.y * e.y + e.z * e.z), ew = fabs(e.w) / n, ez = e.z / n;
    *total = 2 * acos(ew > 1 ? 1 : ew);
    *heading = 2 * atan2(fabs(ez), ew);
    double c = sqrt(ew * ew + ez * ez);
    *incl = 2 * acos(c > 1 ? 1 : c);
}

static uint32_t rng = 2463534242u;
static double gauss(void)
{
    double u[2];
    for (int i = 0; i < 2; i++) {
        rng ^= rng << 13;
        rng ^= rng >> 17;
        rng ^= rng << 5;
        u[i] = ((double)rng + 0.5) / 4294967296.0;
    }
    return sqrt(-2 * log(u[0])) * cos(2 * PI * u[1]);
}

typedef struct {
    size_t n;
    double *t, *gyr, *acc, *mag;
    tq *truth;
} rec;

/* A recording moving from its first sample (no rest to learn the bias from), at rate hz for dur s: a constant gyro
 * bias (rad/s), noise, a magnetometer every mag_every samples (NaN rows between), optionally a field disturbance
 * of dist_frac of the Earth field from 25 to 35 s and a gap of gap_s at 30 s. */
static double lin_acc = 0; /* m/s^2: amplitude of a non-gravity acceleration (a jog's bounce), 0 = none */

static rec make(double hz, double dur, const double bias[3], int mag_every, double dist_frac, double gap_s)
{
    rec r;
    size_t cap = (size_t)(hz * dur) + 1, k = 0;
    r.t = malloc(cap * sizeof(double));
    r.gyr = malloc(3 * cap * sizeof(double));
    r.acc = malloc(3 * cap * sizeof(double));
    r.mag = malloc(3 * cap * sizeof(double));
    r.truth = malloc(cap * sizeof(tq));
    static const double g[3] = {0, 0, 9.81}, b_earth[3] = {0, 20.0, -45.0};
    tq q = tq_exp(0.3, -0.2, 2.0);
    double dt = 1.0 / hz;
    for (size_t i = 0; i < cap; i++) {
        double t = (double)i * dt;
        /* a smooth wander about changing axes, up to about 1.5 rad/s, from t = 0 */
        double w[3] = {1.2 * sin(0.9 * t + 0.3), 0.9 * sin(0.61 * t + 1.0), 1.0 * cos(0.37 * t)};
        q = tq_mul(q, tq_exp(w[0] * dt, w[1] * dt, w[2] * dt)); /* the rate over (t - dt, t] */
        if (gap_s > 0 && t > 30.0 && t < 30.0 + gap_s) continue;
        r.t[k] = t;
        r.truth[k] = q;
        for (size_t j = 0; j < 3; j++) r.gyr[3 * k + j] = w[j] + bias[j] + 0.003 * gauss();
        double f[3], m[3], bw[3] = {b_earth[0], b_earth[1], b_earth[2]};
        /* specific force: gravity's reaction plus the body's acceleration (a bounded velocity: sinusoids) */
        double gf[3] = {g[0] + lin_acc * sin(2 * PI * 1.7 * t), g[1] + 0.6 * lin_acc * cos(2 * PI * 1.3 * t + 0.4),
                        g[2] + 0.8 * lin_acc * sin(2 * PI * 2.9 * t + 1.1)};
        to_body(q, gf, f);
        for (size_t j = 0; j < 3; j++) r.acc[3 * k + j] = f[j] + 0.05 * gauss();
        if (dist_frac > 0 && t > 25.0 && t < 35.0) {
            double nb = sqrt(20.0 * 20.0 + 45.0 * 45.0) * dist_frac;
            bw[0] += nb; /* an added field pointing east: norm, dip and heading all pulled */
        }
        to_body(q, bw, m);
        for (size_t j = 0; j < 3; j++) r.mag[3 * k + j] = (i % (size_t)mag_every == 0) ? m[j] + 0.3 * gauss() : (double)NAN;
        k++;
    }
    r.n = k;
    return r;
}

static void drop(rec *r)
{
    free(r->t);
    free(r->gyr);
    free(r->acc);
    free(r->mag);
    free(r->truth);
}

typedef struct {
    double *q, *b, *s;
    uint32_t *f;
} out;

static out alloc_out(size_t n)
{
    out o = {malloc(4 * n * sizeof(double)), malloc(3 * n * sizeof(double)), malloc(2 * n * sizeof(double)),
             malloc(n * sizeof(uint32_t))};
    return o;
}

static void free_out(out *o)
{
    free(o->q);
    free(o->b);
    free(o->s);
    free(o->f);
}

static int offline(const rec *r, orient_mode mode, out *o)
{
    size_t ws = orient_offline_work_size(r->n, mode);
    void *w = ws ? malloc(ws) : NULL;
    int rc = orient_offline_run(NULL, mode, r->n, r->t, r->gyr, r->acc, r->mag, o->q, o->b, o->s, o->f, w, ws);
    free(w);
    return rc;
}

static void online(const rec *r, orient_mode mode, out *o)
{
    static orient_batch b;
    orient_batch_init(&b, NULL, mode);
    orient_batch_run(&b, r->n, r->t, r->gyr, r->acc, r->mag, NULL, o->q, o->b, o->s, o->f);
}

/* RMS (deg) of the total (9D) or inclination (6D) error over the rows with t in [t0, t1] */
static double rms(const rec *r, const out *o, int which, double t0, double t1)
{
    double s = 0;
    size_t c = 0;
    for (size_t k = 0; k < r->n; k++) {
        if (r->t[k] < t0 || r->t[k] > t1) continue;
        double tot, head, inc;
        errs(o->q + 4 * k, r->truth[k], &tot, &head, &inc);
        double e = which == 0 ? tot : which == 1 ? head : inc;
        s += e * e;
        c++;
    }
    return c ? sqrt(s / (double)c) / DEGR : (double)NAN;
}

static void check_sane(const rec *r, const out *o, const char *what)
{
    size_t bad = 0;
    for (size_t k = 0; k < r->n; k++) {
        const double *q = o->q + 4 * k;
        double nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(fabs(nq - 1) < 1e-6) || !(o->s[2 * k] >= 0 && o->s[2 * k] <= PI) ||
            !(o->s[2 * k + 1] >= 0 && o->s[2 * k + 1] <= PI) || !isfinite(o->b[3 * k]) ||
            !(o->f[k] & ORIENT_AHRS_INITIALIZED))
            bad++;
    }
    CHECK_MSG(bad == 0, "%s: %zu rows not unit / std outside [0, pi] / not initialized", what, bad);
}

static void test_beats_online_with_bias(void)
{
    /* 1.5, -2, 2.5 deg/s: a phone's turn-on bias, unknown at the start, and no rest */
    const double bias[3] = {1.5 * DEGR, -2.0 * DEGR, 2.5 * DEGR};
    rec r = make(100, 90, bias, 2, 0, 0);
    out on = alloc_out(r.n), off = alloc_out(r.n);
    for (int m = 0; m < 2; m++) {
        orient_mode mode = m ? ORIENT_MODE_9D : ORIENT_MODE_6D;
        int which = m ? 0 : 2;
        online(&r, mode, &on);
        CHECK(offline(&r, mode, &off) == ORIENT_OK);
        check_sane(&r, &off, m ? "9D" : "6D");
        double e_on = rms(&r, &on, which, 0, 90), e_off = rms(&r, &off, which, 0, 90);
        double s_on = rms(&r, &on, which, 0, 10), s_off = rms(&r, &off, which, 0, 10);
        printf("%s %s RMS: online %.2f deg, offline %.2f (first 10 s: %.2f, %.2f)\n", m ? "9D" : "6D",
               m ? "total" : "inclination", e_on, e_off, s_on, s_off);
        CHECK_MSG(e_off < 0.8 * e_on, "offline %.2f deg is not clearly below online %.2f", e_off, e_on);
        CHECK_MSG(s_off < e_on, "the start (%.2f deg) is not helped by the later samples", s_off);
        if (m) CHECK_MSG(e_off < 3.0, "9D offline total %.2f deg", e_off);
        /* the bias learned in hindsight, at the start too */
        double be = 0;
        for (int j = 0; j < 3; j++) be += (off.b[j] - bias[j]) * (off.b[j] - bias[j]);
        if (!m) CHECK_MSG(sqrt(be) < 0.3 * DEGR, "bias at row 0 off by %.3f deg/s", sqrt(be) / DEGR);
    }
    free_out(&on);
    free_out(&off);
    drop(&r);
}

static void test_field_disturbance_and_slow_magnetometer(void)
{
    /* a 30 % field pulling east from 25 to 35 s, the magnetometer at 25 Hz of a 100 Hz gyro, a bias */
    const double bias[3] = {0.5 * DEGR, -0.5 * DEGR, 1.0 * DEGR};
    rec r = make(100, 80, bias, 4, 0.30, 0);
    out off = alloc_out(r.n);
    CHECK(offline(&r, ORIENT_MODE_9D, &off) == ORIENT_OK);
    check_sane(&r, &off, "9D disturbed");
    double h_dist = rms(&r, &off, 1, 25, 35), h_all = rms(&r, &off, 1, 0, 80);
    printf("9D heading RMS with a 30 %% disturbance for 10 s: %.2f deg during it, %.2f overall\n", h_dist, h_all);
    CHECK_MSG(h_dist < 2.0, "heading %.2f deg during the disturbance", h_dist);
    size_t rejected = 0;
    for (size_t k = 0; k < r.n; k++)
        if (r.t[k] > 26 && r.t[k] < 34 && !isnan(r.mag[3 * k]) && (off.f[k] & ORIENT_AHRS_MAG_REJECTED)) rejected++;
    CHECK_MSG(rejected > 150, "only %zu of the disturbed field samples flagged MAG_REJECTED", rejected);
    free_out(&off);
    drop(&r);
}

static void test_hard_iron(void)
{
    /* a magnet fixed to the board for the whole recording: a constant 15 uT offset in the body frame */
    const double bias[3] = {0.5 * DEGR, -0.3 * DEGR, 0.4 * DEGR}, hi[3] = {12.0, -6.0, 6.0};
    rec r = make(100, 90, bias, 2, 0, 0);
    for (size_t k = 0; k < r.n; k++)
        for (size_t j = 0; j < 3; j++) r.mag[3 * k + j] += hi[j]; /* NaN rows stay NaN */
    out off = alloc_out(r.n);
    CHECK(offline(&r, ORIENT_MODE_9D, &off) == ORIENT_OK);
    double h = rms(&r, &off, 1, 0, 90);
    printf("9D heading RMS with a 15 uT hard iron: %.2f deg\n", h);
    CHECK_MSG(h < 2.0, "heading %.2f deg with a constant hard iron", h);
    free_out(&off);
    drop(&r);
}

static void test_gap(void)
{
    const double bias[3] = {0.5 * DEGR, 0.2 * DEGR, -0.4 * DEGR};
    rec r = make(100, 60, bias, 1, 0, 1.5);
    out off = alloc_out(r.n);
    CHECK(offline(&r, ORIENT_MODE_9D, &off) == ORIENT_OK);
    size_t gaps = 0;
    for (size_t k = 0; k < r.n; k++) gaps += (off.f[k] & ORIENT_AHRS_GAP) != 0;
    CHECK_MSG(gaps == 1, "%zu rows flagged GAP (one gap in the input)", gaps);
    double e = rms(&r, &off, 0, 0, 60);
    printf("9D total RMS across a 1.5 s gap: %.2f deg\n", e);
    CHECK_MSG(e < 5.0, "total %.2f deg with a gap", e); /* the rotation in the gap is lost; it recovers */
    free_out(&off);
    drop(&r);
}

static void test_deterministic(void)
{
    const double bias[3] = {0.01, -0.02, 0.015};
    rec r = make(50, 30, bias, 2, 0.1, 0);
    out a = alloc_out(r.n), b = alloc_out(r.n);
    CHECK(offline(&r, ORIENT_MODE_9D, &a) == ORIENT_OK);
    CHECK(offline(&r, ORIENT_MODE_9D, &b) == ORIENT_OK);
    CHECK(memcmp(a.q, b.q, 4 * r.n * sizeof(double)) == 0);
    CHECK(memcmp(a.s, b.s, 2 * r.n * sizeof(double)) == 0);
    CHECK(memcmp(a.b, b.b, 3 * r.n * sizeof(double)) == 0);
    CHECK(memcmp(a.f, b.f, r.n * sizeof(uint32_t)) == 0);
    free_out(&a);
    free_out(&b);
    drop(&r);
}

/* Running: a large non-gravity acceleration all the time (4 m/s^2 bounces) on top of the turning and an unknown
 * bias. The causal passes, each correcting with a few seconds of accelerometer, keep some of the bounce and learn a
 * biased bias; in hindsight the accelerometer is averaged zero-phase in a frame the gyro carries, with the bias
 * that keeps gravity steadiest in it. (The join of the causal passes alone, before: 0.31 deg here; now 0.09.) */
static void test_running_bounce(void)
{
    const double bias[3] = {2.0 * DEGR, -1.5 * DEGR, 3.0 * DEGR};
    lin_acc = 4.0;
    rec r = make(100, 90, bias, 2, 0, 0);
    lin_acc = 0;
    out on = alloc_out(r.n), off = alloc_out(r.n);
    online(&r, ORIENT_MODE_6D, &on);
    CHECK(offline(&r, ORIENT_MODE_6D, &off) == ORIENT_OK);
    check_sane(&r, &off, "6D running");
    double e_on = rms(&r, &on, 2, 0, 90), e_off = rms(&r, &off, 2, 0, 90), be = 0;
    for (size_t k = 0; k < r.n; k++)
        for (size_t j = 0; j < 3; j++) be += (off.b[3 * k + j] - bias[j]) * (off.b[3 * k + j] - bias[j]);
    be = sqrt(be / (double)r.n) / DEGR;
    printf("6D inclination RMS with 4 m/s^2 bounces: online %.2f deg, offline %.2f; bias RMS error %.3f deg/s\n", e_on,
           e_off, be);
    CHECK_MSG(e_off < 0.2, "offline inclination %.2f deg through the bounces", e_off);
    CHECK_MSG(be < 0.15, "offline bias off by %.3f deg/s RMS", be);
    free_out(&on);
    free_out(&off);
    drop(&r);
}

static void test_bad_arguments(void)
{
    const double bias[3] = {0, 0, 0};
    rec r = make(50, 2, bias, 1, 0, 0);
    out o = alloc_out(r.n);
    memset(o.q, 0x5a, 4 * r.n * sizeof(double));
    double before = o.q[0];
    size_t ws = orient_offline_work_size(r.n, ORIENT_MODE_9D);
    void *w = malloc(ws);
    CHECK(ws == r.n * 24 * sizeof(double));
    CHECK(orient_offline_work_size(r.n, ORIENT_MODE_6D) == r.n * 16 * sizeof(double));
    CHECK(orient_offline_run(NULL, ORIENT_MODE_9D, 0, r.t, r.gyr, r.acc, r.mag, o.q, o.b, o.s, o.f, w, ws) ==
          ORIENT_EINVAL);
    CHECK(orient_offline_run(NULL, ORIENT_MODE_GYRO, r.n, r.t, r.gyr, r.acc, r.mag, o.q, o.b, o.s, o.f, w, ws) ==
          ORIENT_EINVAL);
    CHECK(orient_offline_run(NULL, ORIENT_MODE_9D, r.n, r.t, r.gyr, r.acc, r.mag, o.q, o.b, o.s, o.f, w, ws - 8) ==
          ORIENT_EINVAL);
    CHECK(orient_offline_run(NULL, ORIENT_MODE_9D, r.n, r.t, r.gyr, r.acc, r.mag, o.q, o.b, o.s, NULL, w, ws) ==
          ORIENT_EINVAL);
    CHECK(orient_offline_run(NULL, ORIENT_MODE_6D, r.n, NULL, r.gyr, r.acc, r.mag, o.q, o.b, o.s, o.f, NULL, 0) ==
          ORIENT_EINVAL);
    CHECK(memcmp(&o.q[0], &before, sizeof before) == 0);
    /* no magnetometer at all in 9D: the 6D estimate, not an error */
    CHECK(orient_offline_run(NULL, ORIENT_MODE_9D, r.n, r.t, r.gyr, r.acc, NULL, o.q, o.b, o.s, o.f, w, ws) ==
          ORIENT_OK);
    check_sane(&r, &o, "9D without a magnetometer");
    /* one sample */
    CHECK(orient_offline_run(NULL, ORIENT_MODE_9D, 1, r.t, r.gyr, r.acc, r.mag, o.q, o.b, o.s, o.f, w, ws) ==
          ORIENT_OK);
    CHECK(isfinite(o.q[0]));
    free(w);
    free_out(&o);
    drop(&r);
}

int main(void)
{
    test_beats_online_with_bias();
    test_field_disturbance_and_slow_magnetometer();
    test_hard_iron();
    test_gap();
    test_running_bounce();
    test_deterministic();
    test_bad_arguments();
    return check_report("test_offline");
}
