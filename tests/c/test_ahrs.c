/* SPDX-License-Identifier: MIT */
/*
 * test_ahrs.c - unit tests of the attitude estimator (orient/ahrs.h): integration step, gaps, bad input,
 * initialization, rest detection and bias estimation, acceleration and magnetic disturbance rejection (also
 * during the heading filter's fast start),
 * a slower magnetometer, state size, finite unit output.
 */
#include <math.h>
#include <string.h>

#include "ahrs_sim.h"
#include "check.h"
#include "orient/ahrs.h"
#include "orient/quat.h"
#include "orient/vec3.h"

static void test_constant_rate_exact(void)
{
    /* exp-map integration is exact for a constant rate, here up to 2000 deg/s at 100 Hz */
    const double rates[] = {0.5, 5.0, 34.9};
    for (int r = 0; r < 3; r++) {
        orient_vec3 w = orient_vec3_scale(orient_vec3_normalize(v3(1, -2, 0.5)), (orient_real)rates[r]);
        orient_ahrs e, eu;
        orient_ahrs_settings s = orient_ahrs_default_settings;
        orient_ahrs_init(&e, &s, ORIENT_MODE_GYRO);
        s.integrator = ORIENT_INTEGRATOR_EULER;
        orient_ahrs_init(&eu, &s, ORIENT_MODE_GYRO);
        for (int i = 0; i <= 100; i++) {
            orient_ahrs_update(&e, i * 0.01, w, NULL, NULL);
            orient_ahrs_update(&eu, i * 0.01, w, NULL, NULL);
        }
        orient_quat truth = orient_quat_exp(orient_vec3_scale(w, 1.0f));
        double err = angle_deg(orient_ahrs_quat(&e), truth), err_euler = angle_deg(orient_ahrs_quat(&eu), truth);
        CHECK_MSG(err < 0.01, "rate %g rad/s: exp-map error %g deg after 1 s", rates[r], err);
        if (rates[r] > 10) {
            CHECK_MSG(err_euler > 10 * err + 0.1, "first order should be much worse: %g vs %g deg", err_euler, err);
        }
    }
}

static void test_jitter_and_gap(void)
{
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_GYRO); /* a gap: longer than 5 nominal steps and than 0.1 s */
    orient_vec3 w = v3(0, 0, 1.0);
    /* jittered time steps: the integrated angle follows the actual t differences */
    double t = 0;
    uint32_t f = orient_ahrs_update(&e, t, w, NULL, NULL);
    for (int i = 0; i < 50; i++) {
        t += (i % 3 == 0) ? 0.013 : 0.007;
        f = orient_ahrs_update(&e, t, w, NULL, NULL);
        CHECK(!(f & ORIENT_AHRS_GAP));
    }
    orient_quat expect = orient_quat_exp(v3(0, 0, t));
    CHECK_MSG(angle_deg(orient_ahrs_quat(&e), expect) < 0.01, "jitter: %g deg", angle_deg(orient_ahrs_quat(&e), expect));
    /* a 0.5 s gap is flagged and not integrated */
    orient_quat before = orient_ahrs_quat(&e);
    f = orient_ahrs_update(&e, t + 0.5, w, NULL, NULL);
    CHECK(f & ORIENT_AHRS_GAP);
    CHECK(angle_deg(orient_ahrs_quat(&e), before) < 1e-4);
    f = orient_ahrs_update(&e, t + 0.51, w, NULL, NULL);
    CHECK(!(f & ORIENT_AHRS_GAP));
    CHECK_NEAR(angle_deg(orient_ahrs_quat(&e), before), 0.01 / DEG, 1e-3);
}

static void test_bad_input(void)
{
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    orient_vec3 acc = G_WORLD, mag = to_body(orient_quat_identity(), M_WORLD);
    for (int i = 0; i < 100; i++) {
        orient_ahrs_update(&e, i * 0.01, v3(0.01, 0, 0), &acc, &mag);
    }
    orient_ahrs saved = e;
    orient_vec3 bad = v3((double)NAN, 0, 0), inf = v3(0, (double)INFINITY, 0);
    uint32_t f;
    /* time or gyro unusable: the sample is ignored, the state untouched */
    f = orient_ahrs_update(&e, 1.0, bad, &acc, &mag);
    CHECK(f & ORIENT_AHRS_BAD_INPUT);
    f = orient_ahrs_update(&e, 1.0, v3(0, 1e30, 0), &acc, &mag);
    CHECK(f & ORIENT_AHRS_BAD_INPUT);
    f = orient_ahrs_update(&e, (double)NAN, v3(0, 0, 0), &acc, &mag);
    CHECK(f & ORIENT_AHRS_BAD_INPUT);
    f = orient_ahrs_update(&e, 0.5, v3(0, 0, 0), &acc, &mag); /* time going backwards */
    CHECK(f & ORIENT_AHRS_BAD_INPUT);
    f = orient_ahrs_update(&e, 0.99, v3(0, 0, 0), &acc, &mag); /* repeated time */
    CHECK(f & ORIENT_AHRS_BAD_INPUT);
    CHECK_MSG(memcmp(&saved, &e, sizeof e) == 0, "rejected input changed the state");
    /* accelerometer or magnetometer unusable: that reading is left out, the gyro still integrated */
    f = orient_ahrs_update(&e, 1.0, v3(0.5, 0, 0), &inf, &mag);
    CHECK(f & ORIENT_AHRS_BAD_INPUT);
    f = orient_ahrs_update(&e, 1.01, v3(0.5, 0, 0), &acc, &bad);
    CHECK(f & ORIENT_AHRS_BAD_INPUT);
    CHECK_MSG(angle_deg(orient_ahrs_quat(&e), orient_ahrs_quat(&saved)) > 0.5 * 0.5 * 0.02 / DEG,
              "the gyro of a sample with a bad accelerometer/magnetometer reading is still integrated");
    f = orient_ahrs_update(&e, 1.02, v3(0.01, 0, 0), &acc, &mag);
    CHECK(!(f & ORIENT_AHRS_BAD_INPUT));
}

static void test_init_from_first_samples(void)
{
    orient_quat truth = orient_quat_normalize(orient_quat_mul(
        orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)(120 * DEG)),
        orient_quat_from_axis_angle(v3(1, 1, 0), (orient_real)(40 * DEG))));
    orient_vec3 acc = to_body(truth, G_WORLD), mag = to_body(truth, M_WORLD);
    orient_ahrs e6, e9;
    orient_ahrs_init(&e6, NULL, ORIENT_MODE_6D);
    orient_ahrs_init(&e9, NULL, ORIENT_MODE_9D);
    uint32_t f6 = orient_ahrs_update(&e6, 0.0, v3(0, 0, 0), &acc, NULL);
    uint32_t f9 = orient_ahrs_update(&e9, 0.0, v3(0, 0, 0), &acc, &mag);
    CHECK(f6 & ORIENT_AHRS_INITIALIZED);
    CHECK(f9 & ORIENT_AHRS_INITIALIZED);
    CHECK(f9 & ORIENT_AHRS_MAG_USED);
    CHECK_MSG(incl_err_deg(orient_ahrs_quat(&e6), truth) < 0.05, "6D init: %g deg",
              incl_err_deg(orient_ahrs_quat(&e6), truth));
    CHECK_MSG(angle_deg(orient_ahrs_quat(&e9), truth) < 0.1, "9D init: %g deg", angle_deg(orient_ahrs_quat(&e9), truth));
    /* reset forgets the orientation and re-initializes from the next samples */
    orient_ahrs_reset(&e9);
    orient_ahrs_update(&e9, 0.01, v3(0, 0, 0), &acc, &mag);
    CHECK(angle_deg(orient_ahrs_quat(&e9), truth) < 0.1);
    /* zero_heading: heading becomes 0, inclination is kept */
    orient_ahrs_zero_heading(&e9);
    orient_vec3 xw = orient_quat_rotate(orient_ahrs_quat(&e9), v3(1, 0, 0));
    CHECK_NEAR(atan2((double)xw.y, (double)xw.x), 0.0, 1e-4);
    CHECK(incl_err_deg(orient_ahrs_quat(&e9), truth) < 0.1);
}

static void test_rest_and_bias(void)
{
    /* level sensor at rest, gyro with a constant bias: rest is detected and the bias learned */
    const orient_vec3 bias = v3(0.01, -0.02, 0.005);
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_6D);
    orient_vec3 acc = G_WORLD;
    uint32_t f = 0;
    int rest_seen_at = -1;
    for (int i = 0; i < 6000; i++) { /* 60 s at 100 Hz */
        f = orient_ahrs_update(&e, i * 0.01, bias, &acc, NULL);
        if ((f & ORIENT_AHRS_REST) && rest_seen_at < 0) rest_seen_at = i;
    }
    CHECK_MSG(rest_seen_at > 0 && rest_seen_at < 300, "rest detected at sample %d", rest_seen_at);
    orient_vec3 b = orient_ahrs_bias(&e);
    CHECK_NEAR((double)b.x, (double)bias.x, 2e-4);
    CHECK_NEAR((double)b.y, (double)bias.y, 2e-4);
    CHECK_NEAR((double)b.z, (double)bias.z, 2e-4);
    /* the vertical bias is unobservable from the accelerometer: only rest detection gives it, so the heading
     * stops drifting once it is learned */
    orient_quat q0 = orient_ahrs_quat(&e);
    for (int i = 6000; i < 7000; i++) {
        orient_ahrs_update(&e, i * 0.01, bias, &acc, NULL);
    }
    CHECK_MSG(angle_deg(orient_ahrs_quat(&e), q0) < 0.1, "drift after bias learned: %g deg (unlearned: 13)",
              angle_deg(orient_ahrs_quat(&e), q0));
    /* rotation is not rest */
    for (int i = 7000; i < 7100; i++) {
        orient_quat q = orient_ahrs_quat(&e);
        orient_vec3 a = to_body(q, G_WORLD);
        f = orient_ahrs_update(&e, i * 0.01, orient_vec3_add(bias, v3(0, 0, 1.0)), &a, NULL);
    }
    CHECK(!(f & ORIENT_AHRS_REST));
}

/* A rotation that starts slowly out of rest (rate ramping up at 0.01 rad/s^2 about x): the gyro deviations stay
 * far below the rest threshold (0.08 rad/s), so only the tilt it causes (0.6 deg) ends rest; the bias learned from the first moments of the ramp
 * is undone. Returns the largest bias error (rad/s) after rest has ended. */
static double slow_start_bias_error(void)
{
    const orient_vec3 bias = v3(0.004, -0.003, 0.002);
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_6D);
    orient_quat truth = orient_quat_identity();
    double worst = 0, dt = 0.01;
    bool left_rest = false;
    for (int i = 0; i < 2000; i++) { /* 10 s still, then 10 s of the ramp */
        double t = i * dt, w = t < 10 ? 0 : 0.01 * (t - 10);
        truth = orient_quat_normalize(orient_quat_mul(truth, orient_quat_exp(v3(w * dt, 0, 0))));
        orient_vec3 acc = to_body(truth, G_WORLD);
        uint32_t f = orient_ahrs_update(&e, t, orient_vec3_add(v3(w, 0, 0), bias), &acc, NULL);
        left_rest = left_rest || (t > 10 && !(f & ORIENT_AHRS_REST));
        if (left_rest) {
            orient_vec3 d = orient_vec3_sub(orient_ahrs_bias(&e), bias);
            double m = fmax(fabs((double)d.x), fmax(fabs((double)d.y), fabs((double)d.z)));
            if (m > worst) worst = m;
        }
    }
    CHECK_MSG(left_rest, "a rotation reaching 0.1 rad/s must end rest");
    return worst;
}

static void test_slow_start_is_not_bias(void)
{
    /* without the tilt check (when it could still be turned off, rest_th_tilt = 0) the error was more than twice
     * the bound */
    double with = slow_start_bias_error();
    CHECK_MSG(with < 0.004, "bias error after a slow start: %g rad/s", with);
}

static void test_acc_disturbance(void)
{
    /* a level sensor pushed sideways and stopped (a = +3 m/s^2 for 0.5 s, then -3 for 0.5 s): the inclination
     * must stay close, whereas trusting the accelerometer sample by sample would tilt by up to 17 deg */
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_6D);
    orient_quat truth = orient_quat_identity();
    double worst = 0;
    for (int i = 0; i < 1000; i++) {
        double t = i * 0.01, ax = 0;
        if (t >= 5.0 && t < 5.5) ax = 3.0;
        else if (t >= 5.5 && t < 6.0) ax = -3.0;
        orient_vec3 acc = orient_vec3_add(G_WORLD, v3(ax, 0, 0));
        orient_ahrs_update(&e, t, v3(0, 0, 0), &acc, NULL);
        double err = incl_err_deg(orient_ahrs_quat(&e), truth);
        if (t > 1.0 && err > worst) worst = err;
    }
    CHECK_MSG(worst < 2.0, "inclination error under a 3 m/s^2 push: %g deg", worst);
}

static double run_mag_scenario(orient_ahrs *e, double t0, double t1, double heading, orient_vec3 extra,
                               int mag_every, uint32_t *any_flags, uint32_t *last_flags)
{
    orient_quat truth = orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)(heading * DEG));
    orient_vec3 acc = to_body(truth, G_WORLD);
    orient_vec3 mag = orient_vec3_add(to_body(truth, M_WORLD), extra);
    double worst = 0;
    int n = (int)((t1 - t0) / 0.01 + 0.5);
    for (int i = 0; i < n; i++) {
        uint32_t f = orient_ahrs_update(e, t0 + i * 0.01, v3(0, 0, 0), &acc, (i % mag_every) == 0 ? &mag : NULL);
        *any_flags |= f;
        *last_flags = f;
        double err = heading_err_deg(orient_ahrs_quat(e), truth);
        if (err > worst) worst = err;
    }
    return worst;
}

static void test_mag_disturbance_and_recovery(void)
{
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    uint32_t any = 0, last = 0;
    run_mag_scenario(&e, 0, 30, 30, v3(0, 0, 0), 1, &any, &last);
    CHECK(!(last & ORIENT_AHRS_MAG_REJECTED));
    CHECK(heading_err_deg(orient_ahrs_quat(&e), orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)(30 * DEG))) < 0.5);
    /* a magnet nearby (+25 uT along body x) for 10 s: rejected, heading held */
    any = 0;
    double worst = run_mag_scenario(&e, 30, 40, 30, v3(25, 0, 0), 1, &any, &last);
    CHECK(any & ORIENT_AHRS_MAG_REJECTED);
    CHECK_MSG(worst < 1.0, "heading error during the disturbance: %g deg", worst);
    /* gone again: accepted again, heading still right */
    any = 0;
    worst = run_mag_scenario(&e, 40, 50, 30, v3(0, 0, 0), 1, &any, &last);
    CHECK(!(last & ORIENT_AHRS_MAG_REJECTED));
    CHECK(last & ORIENT_AHRS_MAG_USED);
    CHECK_MSG(worst < 1.0, "heading error after recovery: %g deg", worst);
    orient_real si, sh;
    orient_ahrs_uncertainty(&e, &si, &sh);
    CHECK(si > 0 && si < ORIENT_R(0.05) && sh > 0 && sh < ORIENT_R(0.1));
}

/* A magnet brought near before the heading filter has finished its fast start (the first tau_mag seconds average
 * every heading with a 1/n gain): once a reference field exists, disturbed samples stay out of that average. */
static void test_mag_disturbance_during_start(void)
{
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    uint32_t any = 0, last = 0;
    run_mag_scenario(&e, 0, 10, 30, v3(0, 0, 0), 1, &any, &last); /* the reference is set after mag_new_first_t */
    CHECK(!(last & ORIENT_AHRS_MAG_REJECTED));
    any = 0;
    double worst = run_mag_scenario(&e, 10, 20, 30, v3(25, 0, 0), 1, &any, &last);
    CHECK(any & ORIENT_AHRS_MAG_REJECTED);
    CHECK_MSG(worst < 1.0, "heading error during a disturbance in the first tau_mag seconds: %g deg", worst);
    worst = run_mag_scenario(&e, 20, 40, 30, v3(0, 0, 0), 1, &any, &last);
    CHECK(!(last & ORIENT_AHRS_MAG_REJECTED));
    CHECK_MSG(worst < 1.0, "heading error after it: %g deg", worst);
}

static void test_slow_magnetometer(void)
{
    /* magnetometer at a tenth of the gyro rate: heading taken from it and kept */
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    uint32_t any = 0, last = 0;
    run_mag_scenario(&e, 0, 20, -75, v3(0, 0, 0), 10, &any, &last);
    CHECK(last & ORIENT_AHRS_MAG_USED);
    CHECK(heading_err_deg(orient_ahrs_quat(&e), orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)(-75 * DEG))) < 0.5);
    /* and missing for a while: the heading is held by the gyro; the heading std grows */
    orient_real sh0, sh1, si;
    orient_ahrs_uncertainty(&e, &si, &sh0);
    orient_quat truth = orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)(-75 * DEG));
    orient_vec3 acc = to_body(truth, G_WORLD);
    for (int i = 0; i < 500; i++) {
        orient_ahrs_update(&e, 20 + i * 0.01, v3(0, 0, 0), &acc, NULL);
    }
    orient_ahrs_uncertainty(&e, &si, &sh1);
    CHECK(sh1 > sh0);
    CHECK(heading_err_deg(orient_ahrs_quat(&e), truth) < 0.5);
}

static void test_output_always_unit(void)
{
    /* wild but finite input never yields NaN or a non-unit quaternion */
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    unsigned seed = 12345;
    for (int i = 0; i < 5000; i++) {
        float r[9];
        for (int k = 0; k < 9; k++) {
            seed = seed * 1103515245u + 12345u;
            r[k] = ((float)((seed >> 8) & 0xffff) / 32768.0f - 1.0f) * ((i % 7 == 0) ? 1e6f : 50.0f);
        }
        orient_vec3 g = v3((double)r[0], (double)r[1], (double)r[2]), a = v3((double)r[3], (double)r[4], (double)r[5]),
                    m = v3((double)r[6], (double)r[7], (double)r[8]);
        if (i % 11 == 0) a = v3(0, 0, 0);
        if (i % 13 == 0) m = v3(0, 0, 0);
        orient_ahrs_update(&e, i * 0.004 + (i % 5) * 0.001, g, &a, (i % 3) ? &m : NULL);
        orient_quat q = orient_ahrs_quat(&e);
        double n = sqrt((double)(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z));
        CHECK_MSG(isfinite(n) && fabs(n - 1) < 1e-5, "sample %d: |q| = %g", i, n);
        if (!(isfinite(n) && fabs(n - 1) < 1e-5)) break;
    }
    orient_real si, sh;
    orient_ahrs_uncertainty(&e, &si, &sh);
    CHECK(isfinite(si) && isfinite(sh));
}

/* interval-average rate over [t0, t1] of the motion q(t) = exp(W t z) exp(b x) exp(-W t z) (classic coning) */
static orient_quat coning_q(double t, double beta, double W)
{
    orient_quat a = orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)(W * t));
    orient_quat b = orient_quat_from_axis_angle(v3(1, 0, 0), (orient_real)beta);
    return orient_quat_mul(orient_quat_mul(a, b), orient_quat_conj(a));
}

static void test_coning_correction(void)
{
    /* 10 deg cone at 2 Hz sampled at 100 Hz for 10 s: with interval-average rates the coning correction must
     * beat the plain exponential map (Savage's two-sample algorithm removes most of the coning drift) */
    const double beta = 10 * DEG, W = 2 * 3.14159265358979 * 2, dt = 0.01;
    orient_ahrs ex, ec;
    orient_ahrs_settings s = orient_ahrs_default_settings;
    s.integrator = ORIENT_INTEGRATOR_EXP;
    orient_ahrs_init(&ex, &s, ORIENT_MODE_GYRO);
    s.integrator = ORIENT_INTEGRATOR_EXP_CONING;
    orient_ahrs_init(&ec, &s, ORIENT_MODE_GYRO);
    orient_ahrs_set_quat(&ex, coning_q(0, beta, W));
    orient_ahrs_set_quat(&ec, coning_q(0, beta, W));
    orient_ahrs_update(&ex, 0, v3(0, 0, 0), NULL, NULL);
    orient_ahrs_update(&ec, 0, v3(0, 0, 0), NULL, NULL);
    for (int i = 1; i <= 1000; i++) {
        /* interval-average body rate (1/dt) * integral of w(t) dt, as a real gyro's sample: summed from 50 small
         * increments (each one's log is its rate to second order). Not log(q[k-1]^-1 q[k]) / dt: for that, the
         * plain exponential map is exact and there is no coning error to correct. */
        orient_vec3 w = v3(0, 0, 0);
        for (int j = 0; j < 50; j++) {
            double ta = (i - 1) * dt + j * dt / 50, tb = ta + dt / 50;
            orient_quat d = orient_quat_mul(orient_quat_conj(coning_q(ta, beta, W)), coning_q(tb, beta, W));
            w = orient_vec3_add(w, orient_quat_log(d));
        }
        w = orient_vec3_scale(w, (orient_real)(1.0 / dt));
        orient_ahrs_update(&ex, i * dt, w, NULL, NULL);
        orient_ahrs_update(&ec, i * dt, w, NULL, NULL);
    }
    orient_quat truth = coning_q(1000 * dt, beta, W);
    double e_exp = angle_deg(orient_ahrs_quat(&ex), truth), e_con = angle_deg(orient_ahrs_quat(&ec), truth);
    CHECK_MSG(e_con < 0.5 * e_exp, "coning: exp %g deg, exp+coning %g deg after 10 s", e_exp, e_con);
}

/* Runs 6D over 600 s of smooth rotation about all axes (up to ~3 rad/s) seen by a gyro with scale-factor and
 * cross-axis errors E (reads (I + E) w); returns the RMS inclination error over the last 200 s and leaves the
 * estimator's correction matrix in m. */
static double run_scaled_gyro(const orient_ahrs_settings *s, const double E[9], orient_real m[9])
{
    orient_ahrs e;
    orient_ahrs_init(&e, s, ORIENT_MODE_6D);
    orient_quat truth = orient_quat_from_axis_angle(v3(1, 1, 0), (orient_real)0.3);
    const double dt = 0.005;
    double se = 0;
    int n = 0;
    for (int i = 0; i < 120000; i++) {
        double t = i * dt, tm = t - dt / 2;
        double w[3] = {3.0 * sin(0.7 * tm), 2.5 * sin(1.1 * tm + 1), 2.0 * sin(0.5 * tm + 2)};
        if (i > 0) {
            truth = orient_quat_normalize(orient_quat_mul(truth, orient_quat_exp(v3(w[0] * dt, w[1] * dt, w[2] * dt))));
        }
        orient_vec3 g = v3(w[0] + E[0] * w[0] + E[1] * w[1] + E[2] * w[2], w[1] + E[3] * w[0] + E[4] * w[1] + E[5] * w[2],
                           w[2] + E[6] * w[0] + E[7] * w[1] + E[8] * w[2]);
        orient_vec3 a = to_body(truth, G_WORLD);
        orient_ahrs_update(&e, t, g, &a, NULL);
        if (t >= 400) {
            double d = incl_err_deg(orient_ahrs_quat(&e), truth);
            se += d * d;
            n++;
        }
    }
    orient_ahrs_gyro_correction(&e, m);
    return sqrt(se / n);
}

static void test_gyro_scale_estimation(void)
{
    /* 1.5% / -1% scale errors on x / y and 0.8% cross-axis (y reads 0.008 of x): learned in motion from the
     * inclination corrections, so that the drift they cause no longer tilts the estimate */
    const double E[9] = {0.015, 0, 0, 0.008, -0.01, 0, 0, 0, 0};
    orient_real m[9], m_off[9];
    orient_ahrs_settings s = orient_ahrs_default_settings;
    double err_on = run_scaled_gyro(&s, E, m);
    s.tau_scale = 0;
    double err_off = run_scaled_gyro(&s, E, m_off);
    /* M corrects (I + E) w back to w: M = (I + E)^-1 - I ~ -E. The scale factors and the symmetric part of the
     * cross-axis error are learned well; its antisymmetric part (a small rotation of the gyro's axes against the
     * accelerometer's) only weakly observable, so it is not checked. */
    double sym = ((double)m[1] + (double)m[3]) / 2;
    CHECK_MSG(fabs((double)m[0] + 0.015) < 0.002 && fabs((double)m[4] - 0.01) < 0.002 && fabs(sym + 0.004) < 0.002,
              "correction diag %g %g, symmetric (0,1) %g; expected about -0.015, 0.01, -0.004", (double)m[0],
              (double)m[4], sym);
    CHECK_MSG(m_off[0] == 0 && m_off[4] == 0, "tau_scale 0 must leave M at zero");
    CHECK_MSG(err_on < 0.5 * err_off, "inclination RMS with the scale loop %g deg, without %g deg", err_on, err_off);
}

static void test_hard_iron(void)
{
    /* a magnet fixed to the sensor (+15 uT along body z, -8 along x) while it turns about changing axes: the
     * online estimate finds it and the heading stays right */
    const orient_vec3 hard = v3(-8, 0, 15);
    orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    orient_quat q = orient_quat_identity();
    double worst_late = 0;
    const double dt = 0.01;
    for (int i = 0; i < 12000; i++) { /* 120 s */
        double t = i * dt;
        orient_vec3 w = v3(0.8 * sin(0.37 * t), 0.6 * sin(0.23 * t + 1), 1.0 * cos(0.11 * t));
        if (i > 0) q = orient_quat_integrate(q, w, (orient_real)dt);
        orient_vec3 acc = to_body(q, G_WORLD);
        orient_vec3 mag = orient_vec3_add(to_body(q, M_WORLD), hard);
        orient_ahrs_update(&e, t, w, &acc, &mag);
        if (t > 90) { /* (the world-frame heading: the body x axis's swings with tilt where x points nearly up) */
            double err = world_heading_err_deg(orient_ahrs_quat(&e), q);
            if (err > worst_late) worst_late = err;
        }
    }
    orient_vec3 d = orient_vec3_sub(e.hi.b, hard);
    CHECK_MSG(orient_vec3_norm(d) < ORIENT_R(1.0), "hard iron estimate (%g, %g, %g), true (-8, 0, 15)", (double)e.hi.b.x,
              (double)e.hi.b.y, (double)e.hi.b.z);
    CHECK_MSG(worst_late < 2.0, "heading error with a hard iron, after 90 s: %g deg", worst_late);
}

/* Inclination change that an accelerometer offset appearing at rest (0.05 m/s^2 along x, 0.29 deg: below the
 * rest tilt threshold, 0.6 deg, so it stays rest) causes within 20 s, with the given tau_acc (the time constant in
 * motion; at rest the longer of it and the fixed 10 s). */
static double rest_offset_tilt(orient_real tau_acc)
{
    orient_ahrs_settings s = orient_ahrs_default_settings;
    s.tau_acc = tau_acc;
    orient_ahrs e;
    orient_ahrs_init(&e, &s, ORIENT_MODE_6D);
    const double dt = 0.01;
    for (int i = 0; i < 3000; i++) { /* 10 s still, then 20 s still with the offset */
        orient_vec3 acc = orient_vec3_add(G_WORLD, v3(i >= 1000 ? 0.05 : 0.0, 0, 0));
        orient_ahrs_update(&e, i * dt, v3(0, 0, 0), &acc, NULL);
    }
    CHECK_MSG(orient_ahrs_flags(&e) & ORIENT_AHRS_REST, "a still sensor must be at rest");
    return incl_err_deg(orient_ahrs_quat(&e), orient_quat_identity());
}

static void test_rest_keeps_tilt(void)
{
    /* at rest the tilt found in motion (where frame I averages a body-fixed accelerometer offset away) is kept with
     * the longer rest time constant (10 s): after 20 s it has followed well under the offset's full 0.29 deg (with
     * tau_acc, 2.5 s, at rest too, when that could still be set, it followed 0.25 .. 0.33 deg) */
    const double full = atan(0.05 / 9.81) / DEG;
    double on = rest_offset_tilt(orient_ahrs_default_settings.tau_acc);
    CHECK_MSG(on < 0.75 * full && on > 0.025, "offset followed at rest: %g deg (the offset: %g)", on, full);
    /* with tau_acc beyond the rest time constant it applies at rest too: slower still */
    double slow = rest_offset_tilt(ORIENT_R(40.0));
    CHECK_MSG(slow < on, "offset followed at rest with tau_acc 40 s: %g deg (default: %g)", slow, on);
}

int main(void)
{
    /* issue 4: at most 1 KiB in the default (float) build; a double build doubles most of it */
    CHECK_MSG(sizeof(orient_ahrs) <= (ORIENT_DOUBLE ? 2048u : 1024u), "state is %u bytes", (unsigned)sizeof(orient_ahrs));
    test_constant_rate_exact();
    test_jitter_and_gap();
    test_bad_input();
    test_init_from_first_samples();
    test_rest_and_bias();
    test_slow_start_is_not_bias();
    test_acc_disturbance();
    test_mag_disturbance_and_recovery();
    test_mag_disturbance_during_start();
    test_slow_magnetometer();
    test_output_always_unit();
    test_coning_correction();
    test_gyro_scale_estimation();
    test_hard_iron();
    test_rest_keeps_tilt();
    return check_report("test_ahrs");
}
