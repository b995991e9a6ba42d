/* SPDX-License-Identifier: MIT */
/*
 * test_longrun.c - the estimator over a very long simulated run (issue 7, "Long run").
 *
 *   test_longrun            CTest: 10^6 updates (~3 h of data at 100 Hz), seconds
 *   test_longrun 100000000  the long run: 10^8 updates (~11.6 days at 100 Hz); prints the same figures
 *
 * Simulated data, made here so the run needs no file: a body turning smoothly about all axes (rates up to ~1 rad/s,
 * with still periods), gyro with a constant bias and white noise, accelerometer and magnetometer with white noise
 * (magnetometer every 4th sample). The truth is integrated in double precision with the exact exponential map of the
 * same piecewise-constant rate the gyro measures, renormalized each step (its own rounding is ~1e-8 rad over 10^8
 * steps, far below what is checked). The time base is a double t = k*dt, so t reaches 1e6 s in the long run: the
 * estimator must take dt from timestamps that large without losing it.
 * Checked at EVERY update: |q| within 1e-6 of 1, no NaN in q or the bias. Checked after the first 60 s: the 9D
 * total error's maximum and RMS stay under 10 and 2 deg (the estimator shows 0.16 deg RMS, 0.85 deg max here; an
 * early version showed 1.4 / 9.4 deg, so the bounds catch a divergence or a gross regression, not tuning noise).
 * The bias error is printed, not checked (the estimator's own tests own that). The last 10% of the run is
 * reported apart, to show no slow growth.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "check.h"
#include "orient.h"
#include "dquat.h"

/* v_body = q* (x) v_world (x) q */
static void dq_rotate_inv(dquat q, const double v[3], double out[3])
{
    double m[3][3];
    m[0][0] = 1 - 2 * (q.y * q.y + q.z * q.z), m[0][1] = 2 * (q.x * q.y - q.w * q.z), m[0][2] = 2 * (q.x * q.z + q.w * q.y);
    m[1][0] = 2 * (q.x * q.y + q.w * q.z), m[1][1] = 1 - 2 * (q.x * q.x + q.z * q.z), m[1][2] = 2 * (q.y * q.z - q.w * q.x);
    m[2][0] = 2 * (q.x * q.z - q.w * q.y), m[2][1] = 2 * (q.y * q.z + q.w * q.x), m[2][2] = 1 - 2 * (q.x * q.x + q.y * q.y);
    out[0] = m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2];
    out[1] = m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2];
    out[2] = m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2];
}

/* Deterministic noise: xorshift64* and Box-Muller. */
static uint64_t rng_state = 0x9E3779B97F4A7C15ull;
static double uniform01(void)
{
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return ((double)((rng_state * 2685821657736338717ull) >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}
static double gauss(void)
{
    static int have;
    static double spare;
    double u, v;
    if (have) {
        have = 0;
        return spare;
    }
    u = uniform01(), v = uniform01();
    spare = sqrt(-2 * log(u)) * sin(6.283185307179586 * v);
    have = 1;
    return sqrt(-2 * log(u)) * cos(6.283185307179586 * v);
}

/* Body rate (rad/s) at time t: smooth, all three axes, with a still period of 20 s every 200 s (so rest detection
 * and the bias-at-rest path take part). */
static void body_rate(double t, double w[3])
{
    double ph = fmod(t, 200.0), env = ph < 20.0 ? 0.0 : (ph < 25.0 ? (ph - 20.0) / 5.0 : 1.0);
    w[0] = env * 0.8 * sin(0.31 * t + 0.4);
    w[1] = env * 0.6 * sin(0.17 * t + 1.3) * cos(0.05 * t);
    w[2] = env * (0.9 * sin(0.23 * t) + 0.3 * sin(1.1 * t));
}

int main(int argc, char **argv)
{
    const double rate = 100.0, dt = 1.0 / rate, settle = 60.0;
    const double bias[3] = {0.010, -0.015, 0.006};         /* rad/s */
    const double gyr_noise = 0.004, acc_noise = 0.05, mag_noise = 0.3; /* rad/s, m/s^2, uT (per sample) */
    const double g_world[3] = {0.0, 0.0, 9.81}, m_world[3] = {0.0, 20.0, -45.0}; /* ENU; field north and down */
    /* Bounds (checked after `settle`): well above what this run shows (printed), well below a failure. */
    const double max_err_bound = 10.0 * 3.14159265358979 / 180.0, rms_err_bound = 2.0 * 3.14159265358979 / 180.0;
    long long n = 1000000, k;
    double max_norm_dev = 0.0, max_err = 0.0, t_max_err = 0.0, sum_sq = 0.0, max_bias_err = 0.0;
    long long nscored = 0, n_nan = 0, n_norm_bad = 0, tail_start;
    double max_err_tail = 0.0, sum_sq_tail = 0.0; /* the last 10% of the run: no slow degradation */
    dquat truth = dq_normalize(dq_exp(0.3, -1.2, 2.0));
    static orient_ahrs ahrs;
    if (argc > 1) {
        char *end;
        n = strtoll(argv[1], &end, 10);
        if (*end != '\0' || n < 1000) {
            fprintf(stderr, "usage: %s [N >= 1000 updates]\n", argv[0]);
            return 2;
        }
    }
    tail_start = n - n / 10;
    orient_ahrs_init(&ahrs, &orient_ahrs_default_settings, ORIENT_MODE_9D);
    for (k = 0; k < n; k++) {
        double t = (double)k * dt, w[3], a[3], m[3];
        orient_vec3 gyr, acc, mag;
        orient_quat q;
        orient_vec3 b;
        double norm, err;
        /* The gyro sample at t_k stands for the interval (t_k-1, t_k]; the truth moves by exactly that rate. */
        body_rate(t - 0.5 * dt, w);
        if (k > 0) truth = dq_normalize(dq_mul(truth, dq_exp(w[0] * dt, w[1] * dt, w[2] * dt)));
        dq_rotate_inv(truth, g_world, a);
        dq_rotate_inv(truth, m_world, m);
        gyr.x = (orient_real)(w[0] + bias[0] + gyr_noise * gauss());
        gyr.y = (orient_real)(w[1] + bias[1] + gyr_noise * gauss());
        gyr.z = (orient_real)(w[2] + bias[2] + gyr_noise * gauss());
        acc.x = (orient_real)(a[0] + acc_noise * gauss());
        acc.y = (orient_real)(a[1] + acc_noise * gauss());
        acc.z = (orient_real)(a[2] + acc_noise * gauss());
        mag.x = (orient_real)(m[0] + mag_noise * gauss());
        mag.y = (orient_real)(m[1] + mag_noise * gauss());
        mag.z = (orient_real)(m[2] + mag_noise * gauss());
        (void)orient_ahrs_update(&ahrs, t, gyr, &acc, (k % 4 == 0) ? &mag : NULL);

        q = orient_ahrs_quat(&ahrs);
        b = orient_ahrs_bias(&ahrs);
        if (!(isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z) && isfinite(b.x) &&
              isfinite(b.y) && isfinite(b.z))) {
            if (n_nan++ == 0) fprintf(stderr, "first NaN at update %lld (t = %.2f s)\n", k, t);
            continue;
        }
        norm = dq_norm(dq(q));
        if (fabs(norm - 1.0) > max_norm_dev) max_norm_dev = fabs(norm - 1.0);
        if (fabs(norm - 1.0) > 1e-6 && n_norm_bad++ == 0)
            fprintf(stderr, "first |q| off 1 by %.3g at update %lld\n", fabs(norm - 1.0), k);
        if (t >= settle) {
            double be = fabs((double)b.x - bias[0]);
            if (fabs((double)b.y - bias[1]) > be) be = fabs((double)b.y - bias[1]);
            if (fabs((double)b.z - bias[2]) > be) be = fabs((double)b.z - bias[2]);
            if (be > max_bias_err) max_bias_err = be;
            err = dq_angle(dq_normalize(dq(q)), truth);
            if (err > max_err) max_err = err, t_max_err = t;
            sum_sq += err * err;
            nscored++;
            if (k >= tail_start) {
                if (err > max_err_tail) max_err_tail = err;
                sum_sq_tail += err * err;
            }
        }
    }
    printf("long run: %lld updates (9D, %.0f Hz, %.0f s of data = %.2f days)\n", n, rate, (double)n * dt,
           (double)n * dt / 86400.0);
    printf("  max | |q| - 1 |     %.3g   (bound 1e-6; updates over it: %lld)\n", max_norm_dev, n_norm_bad);
    printf("  NaN outputs         %lld\n", n_nan);
    printf("  9D error after %.0f s: RMS %.3f deg, max %.3f deg at t = %.0f s (bounds: max %.0f, RMS %.0f deg)\n", settle,
           nscored ? sqrt(sum_sq / (double)nscored) * 180.0 / 3.14159265358979 : 0.0,
           max_err * 180.0 / 3.14159265358979, t_max_err, max_err_bound * 180.0 / 3.14159265358979,
           rms_err_bound * 180.0 / 3.14159265358979);
    printf("  9D error, last 10%% of the run: RMS %.3f deg, max %.3f deg\n",
           sqrt(sum_sq_tail / (double)(n - tail_start)) * 180.0 / 3.14159265358979, max_err_tail * 180.0 / 3.14159265358979);
    printf("  max bias error      %.4f rad/s (reported, not checked; true bias %.3f, %.3f, %.3f)\n", max_bias_err,
           bias[0], bias[1], bias[2]);
    CHECK(n_nan == 0);
    CHECK(n_norm_bad == 0);
    CHECK_MSG(max_err <= max_err_bound, "max error %.3f deg", max_err * 180.0 / 3.14159265358979);
    CHECK_MSG(nscored > 0 && sqrt(sum_sq / (double)nscored) <= rms_err_bound, "RMS error %.3f deg",
              nscored ? sqrt(sum_sq / (double)nscored) * 180.0 / 3.14159265358979 : 0.0);
    return check_report("test_longrun");
}
