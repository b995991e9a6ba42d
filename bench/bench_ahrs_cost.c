/* SPDX-License-Identifier: MIT */
/*
 * bench_ahrs_cost.c - cost of one estimator step (issue 10 benchmark 3), driven by bench/bench_cost.sh.
 *
 * One harness, three adapters chosen at compile time, so every estimator sees the same input, loop and timing.
 * A step is the update call plus reading the quaternion (what a user does with every sample):
 *   (default)          Orient: orient_ahrs_update + orient_ahrs_quat (this repo, C)
 *   -DCOST_PEER_FUSION  x-io Fusion: FusionAhrsUpdate / FusionAhrsUpdateNoMagnetometer + FusionAhrsGetQuaternion
 *                       (C; sources from the PyPI sdist)
 *   -DCOST_PEER_VQF     VQF: VQF::update + getQuat9D / getQuat6D (C++; the file is then compiled as C++; sources
 *                       from the vqf package)
 * A magnetometer sample that is NaN (a slower magnetometer, e.g. a phone's at 25-50 Hz) is not passed: Orient gets
 * a NULL field, VQF the 2-argument update; Fusion, whose API has no such call in 9D, gets the last measured field.
 * Peers are compiled by bench_cost.sh under /tmp with the same compiler family and flags; never part of the build.
 *
 * Usage: bench_ahrs_cost INPUT.bin 6d|9d [PASSES]
 *   INPUT.bin: int64 n, then n rows of 10 float64: t (s), gyr (rad/s), acc (m/s^2), mag (uT, NaN where not measured)
 *   (bench_cost.sh writes it from a BROAD or phone trial). PASSES > 0: time PASSES passes over the data (after one warm-up pass), print the best
 *   pass in ns per update. PASSES = 0: one pass, no timing: for `valgrind --tool=callgrind --toggle-collect=...`
 *   which counts the instructions inside the update and quaternion functions only.
 * Prints: "name mode ns_per_step state_bytes checksum" (checksum: the sum of every quaternion read, so the work is
 * kept).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NCOL 10

#if defined(COST_PEER_VQF)
#include "vqf.hpp"
#define COST_NAME "vqf"
typedef vqf_real_t in_real;
static VQF *peer;
static int peer_9d;
static void peer_init(double rate_hz, int nine_d)
{
    delete peer;
    peer = new VQF(1.0 / rate_hz); /* default parameters, as the Python package uses */
    peer_9d = nine_d;
}
static void peer_convert(const double *row, in_real *out)
{
    for (int k = 0; k < 9; k++) out[k] = (in_real)row[1 + k];
}
static void peer_update(const in_real *x, double t)
{
    (void)t;
    if (peer_9d && x[6] == x[6])
        peer->update(x, x + 3, x + 6);
    else
        peer->update(x, x + 3);
}
static double peer_read(void)
{
    vqf_real_t q[4];
    if (peer_9d)
        peer->getQuat9D(q);
    else
        peer->getQuat6D(q);
    return (double)(q[0] + q[1] + q[2] + q[3]);
}
static size_t peer_state_bytes(void) { return sizeof(VQF); }

#elif defined(COST_PEER_FUSION)
#include "Fusion.h"
#define COST_NAME "fusion"
typedef float in_real;
static FusionAhrs peer;
static int peer_9d;
static float last_mag[3];
static void peer_init(double rate_hz, int nine_d)
{
    /* Settings of Fusion's README example (gain 0.5, 2000 dps range, 10 deg rejections, 5 s timeout), ENU. */
    FusionAhrsSettings s = fusionAhrsDefaultSettings;
    s.sampleRate = (float)rate_hz;
    s.convention = FusionConventionEnu;
    s.gain = 0.5f;
    s.gyroscopeRange = 2000.0f;
    s.accelerationRejection = 10.0f;
    s.magneticRejection = 10.0f;
    s.rejectionTimeout = 5.0f;
    FusionAhrsInitialise(&peer);
    FusionAhrsSetSettings(&peer, &s);
    peer_9d = nine_d;
}
static void peer_convert(const double *row, in_real *out)
{
    int k;
    for (k = 0; k < 3; k++) out[k] = (float)(row[1 + k] * 57.29577951308232); /* deg/s */
    for (k = 0; k < 3; k++) out[3 + k] = (float)(row[4 + k] / 9.80665);      /* g */
    if (row[7] == row[7]) {
        for (k = 0; k < 3; k++) last_mag[k] = (float)row[7 + k]; /* uT (any unit); held where not measured */
    }
    for (k = 0; k < 3; k++) out[6 + k] = last_mag[k];
}
static void peer_update(const in_real *x, double t)
{
    FusionVector g = {{x[0], x[1], x[2]}}, a = {{x[3], x[4], x[5]}}, m = {{x[6], x[7], x[8]}};
    (void)t;
    if (peer_9d)
        FusionAhrsUpdate(&peer, g, a, m);
    else
        FusionAhrsUpdateNoMagnetometer(&peer, g, a);
}
static double peer_read(void)
{
    FusionQuaternion q = FusionAhrsGetQuaternion(&peer);
    return (double)(q.element.w + q.element.x + q.element.y + q.element.z);
}
static size_t peer_state_bytes(void) { return sizeof(FusionAhrs); }

#else
#include "orient.h"
#define COST_NAME "orient"
typedef orient_real in_real;
static orient_ahrs peer;
static int peer_9d;
static void peer_init(double rate_hz, int nine_d)
{
    (void)rate_hz; /* Orient takes dt from the timestamps */
    orient_ahrs_init(&peer, &orient_ahrs_default_settings, nine_d ? ORIENT_MODE_9D : ORIENT_MODE_6D);
    peer_9d = nine_d;
}
static void peer_convert(const double *row, in_real *out)
{
    int k;
    for (k = 0; k < 9; k++) out[k] = (in_real)row[1 + k];
}
static void peer_update(const in_real *x, double t)
{
    orient_vec3 g, a, m;
    g.x = x[0], g.y = x[1], g.z = x[2];
    a.x = x[3], a.y = x[4], a.z = x[5];
    m.x = x[6], m.y = x[7], m.z = x[8];
    (void)orient_ahrs_update(&peer, t, g, &a, peer_9d && x[6] == x[6] ? &m : NULL);
}
static double peer_read(void)
{
    orient_quat q = orient_ahrs_quat(&peer);
    return (double)(q.w + q.x + q.y + q.z);
}
static size_t peer_state_bytes(void) { return sizeof(orient_ahrs); }
#endif

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static double run_pass(const in_real *x, const double *t, long n, double rate_hz, int nine_d)
{
    long i;
    double sum = 0.0;
    peer_init(rate_hz, nine_d);
    for (i = 0; i < n; i++) {
        peer_update(x + (size_t)i * 9, t[i]);
        sum += peer_read();
    }
    return sum;
}

int main(int argc, char **argv)
{
    FILE *fp;
    int64_t n64;
    long n, i, passes;
    int nine_d;
    double *rows, *t, rate_hz, best = 1e300, check = 0.0;
    in_real *x;
    if (argc < 3 || (strcmp(argv[2], "6d") != 0 && strcmp(argv[2], "9d") != 0)) {
        fprintf(stderr, "usage: %s INPUT.bin 6d|9d [PASSES]\n", argv[0]);
        return 2;
    }
    nine_d = strcmp(argv[2], "9d") == 0;
    passes = argc > 3 ? strtol(argv[3], NULL, 10) : 10;
    fp = fopen(argv[1], "rb");
    if (!fp || fread(&n64, sizeof n64, 1, fp) != 1 || n64 < 2 || n64 > 100000000) {
        fprintf(stderr, "%s: cannot read the sample count\n", argv[1]);
        return 1;
    }
    n = (long)n64;
    rows = (double *)malloc((size_t)n * NCOL * sizeof(double));
    t = (double *)malloc((size_t)n * sizeof(double));
    x = (in_real *)malloc((size_t)n * 9 * sizeof(in_real));
    if (!rows || !t || !x || fread(rows, sizeof(double) * NCOL, (size_t)n, fp) != (size_t)n) {
        fprintf(stderr, "%s: cannot read %ld samples\n", argv[1], n);
        return 1;
    }
    fclose(fp);
    for (i = 0; i < n; i++) {
        t[i] = rows[(size_t)i * NCOL];
        peer_convert(rows + (size_t)i * NCOL, x + (size_t)i * 9);
    }
    rate_hz = (double)(n - 1) / (t[n - 1] - t[0]);
    if (passes <= 0) {
        check = run_pass(x, t, n, rate_hz, nine_d);
        best = 0.0;
    } else {
        check = run_pass(x, t, n, rate_hz, nine_d); /* warm caches and branch predictors */
        for (i = 0; i < passes; i++) {
            double t0 = now_ns(), dt;
            check += run_pass(x, t, n, rate_hz, nine_d);
            dt = (now_ns() - t0) / (double)n;
            if (dt < best) best = dt;
        }
    }
    printf("%s %s %.1f %zu %.9g\n", COST_NAME, nine_d ? "9d" : "6d", best, peer_state_bytes(), check);
    free(rows);
    free(t);
    free(x);
    return 0;
}
