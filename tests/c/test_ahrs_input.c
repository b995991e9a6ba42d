/* SPDX-License-Identifier: MIT */
/*
 * test_ahrs_input.c - the estimator's input handling (firmware/core/src/ahrs.c): sample rates from 5 Hz to 8 kHz
 * without false gaps, real gaps (flagged, uncertainty widened, filters recover), implausible and non-finite values
 * (flagged ORIENT_AHRS_BAD_INPUT, never used, nothing non-finite written), and the dt entry point sharing the
 * time-stamp one's code path.
 */
#include <math.h>
#include <string.h>

#include "ahrs_sim.h"
#include "check.h"

/* 6D over a tilting motion at the given rate for dur s; returns the RMS inclination error (deg) over the second
 * half and counts GAP flags */
static double run_rate(double rate, double dur, int *gaps)
{
    static orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_6D);
    const double dt = 1.0 / rate;
    orient_quat q = orient_quat_from_axis_angle(v3(1, 0, 0), (orient_real)(10 * DEG));
    double se = 0;
    long n = (long)(dur * rate), ne = 0;
    *gaps = 0;
    for (long i = 0; i < n; i++) {
        double t = (double)i * dt;
        /* interval-average rate of a slow wander (exact for a constant rate over the step) */
        orient_vec3 w = wander_rate(t, 0.3);
        if (i > 0) q = orient_quat_integrate(q, w, (orient_real)dt);
        orient_vec3 acc = to_body(q, G_WORLD);
        uint32_t f = orient_ahrs_update(&e, t, w, &acc, NULL);
        if (f & ORIENT_AHRS_GAP) (*gaps)++;
        if (t > dur / 2) {
            double d = incl_err_deg(orient_ahrs_quat(&e), q);
            se += d * d;
            ne++;
        }
    }
    return sqrt(se / (double)ne);
}

static void test_rates(void)
{
    const double rates[] = {5, 10, 100, 1000, 8000};
    for (int i = 0; i < 5; i++) {
        int gaps;
        double dur = rates[i] > 1000 ? 20 : 60;
        double rms = run_rate(rates[i], dur, &gaps);
        CHECK_MSG(gaps == 0, "%g Hz: %d samples flagged GAP (a steady rate has no gaps)", rates[i], gaps);
        CHECK_MSG(rms < 1.0, "%g Hz: inclination RMS %g deg", rates[i], rms);
    }
}

/* a sensor that turns 40 deg about x while no samples arrive for 2 s: flagged, uncertainty widened, and the
 * inclination is right again within seconds */
static void test_gap_recovery(void)
{
    static orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    const double dt = 0.01;
    orient_quat q = orient_quat_identity();
    double t = 0;
    for (int i = 0; i < 1000; i++, t += dt) {
        orient_vec3 w = v3(0, 0, 0.2 * sin(t));
        if (i > 0) q = orient_quat_integrate(q, w, (orient_real)dt);
        orient_vec3 acc = to_body(q, G_WORLD), mag = to_body(q, M_WORLD);
        orient_ahrs_update(&e, t, w, &acc, &mag);
    }
    orient_real si0, sh0, si1, sh1;
    orient_ahrs_uncertainty(&e, &si0, &sh0);
    /* the gap: 2 s, during which the body turned 40 deg about x (unseen) */
    q = orient_quat_mul(q, orient_quat_from_axis_angle(v3(1, 0, 0), (orient_real)(40 * DEG)));
    t += 2.0;
    /* the first sample after the gap is gyro-only (a filter that restarts takes the next accelerometer and
     * magnetometer readings as its fresh start, with the start-up uncertainty) */
    uint32_t f = orient_ahrs_update(&e, t, v3(0, 0, 0), NULL, NULL);
    CHECK(f & ORIENT_AHRS_GAP);
    orient_ahrs_uncertainty(&e, &si1, &sh1);
    CHECK_MSG(si1 > 2 * si0 && sh1 > 2 * sh0, "a gap widens the uncertainty: incl %g -> %g, heading %g -> %g rad",
              (double)si0, (double)si1, (double)sh0, (double)sh1);
    double worst_incl = 0, worst_head = 0;
    orient_vec3 acc, mag;
    for (int i = 0; i < 1000; i++) {
        t += dt;
        orient_vec3 w = v3(0, 0.1 * sin(t), 0);
        q = orient_quat_integrate(q, w, (orient_real)dt);
        acc = to_body(q, G_WORLD);
        mag = to_body(q, M_WORLD);
        f = orient_ahrs_update(&e, t, w, &acc, &mag);
        CHECK(!(f & ORIENT_AHRS_GAP));
        if (i >= 300) { /* 3 s after the gap */
            double di = incl_err_deg(orient_ahrs_quat(&e), q), dh = heading_err_deg(orient_ahrs_quat(&e), q);
            worst_incl = di > worst_incl ? di : worst_incl;
            worst_head = dh > worst_head ? dh : worst_head;
        }
    }
    CHECK_MSG(worst_incl < 1.0, "inclination 3-10 s after the gap: up to %g deg", worst_incl);
    CHECK_MSG(worst_head < 2.0, "heading 3-10 s after the gap: up to %g deg", worst_head);
}

/* one gyro sample of 1e30 rad/s (and one beyond gyr_max, and accelerometer/magnetometer garbage): flagged, the
 * estimate does not move */
static void test_huge_sample_harmless(void)
{
    static orient_ahrs e, ref;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    orient_ahrs_init(&ref, NULL, ORIENT_MODE_9D);
    const double dt = 0.01;
    orient_quat q = orient_quat_identity();
    double worst = 0;
    for (int i = 0; i < 3000; i++) {
        double t = i * dt;
        orient_vec3 w = wander_rate(t, 0.5);
        if (i > 0) q = orient_quat_integrate(q, w, (orient_real)dt);
        orient_vec3 acc = to_body(q, G_WORLD), mag = to_body(q, M_WORLD);
        orient_vec3 wg = w, ag = acc, mg = mag;
        uint32_t expect_bad = 0;
        if (i == 1000) wg = v3(1e30, 0, 0), expect_bad = 1;
        if (i == 1200) wg = v3(0, 0, -(double)orient_ahrs_default_settings.gyr_max * 1.01), expect_bad = 1;
        if (i == 1400) ag = v3(0, 5e3, 0), expect_bad = 1;
        if (i == 1600) mg = v3(1e30, 0, 0), expect_bad = 1;
        if (i == 1800) ag = v3(0, (double)NAN, 0), mg = v3((double)INFINITY, 0, 0), expect_bad = 1;
        uint32_t f = orient_ahrs_update(&e, t, wg, &ag, &mg);
        CHECK_MSG(((f & ORIENT_AHRS_BAD_INPUT) != 0) == (expect_bad != 0), "sample %d: flags 0x%x", i, (unsigned)f);
        if (!expect_bad || i == 1000 || i == 1200) {
            orient_ahrs_update(&ref, t, w, &acc, &mag);
        } else {
            orient_ahrs_update(&ref, t, w, i == 1400 || i == 1800 ? NULL : &acc, i == 1600 || i == 1800 ? NULL : &mag);
        }
        orient_quat qe = orient_ahrs_quat(&e);
        CHECK(isfinite(qe.w) && isfinite(qe.x) && isfinite(qe.y) && isfinite(qe.z));
        if (i >= 1000) {
            double d = angle_deg(qe, q);
            worst = d > worst ? d : worst;
        }
    }
    CHECK_MSG(worst < 2.0, "after the bad samples the estimate stays within %g deg of the truth", worst);
    /* the ignored gyro samples act as dropped samples: the reference that never saw them ends within a hair */
    CHECK_MSG(angle_deg(orient_ahrs_quat(&e), orient_ahrs_quat(&ref)) < 0.5, "%g deg from a run without the bad values",
              angle_deg(orient_ahrs_quat(&e), orient_ahrs_quat(&ref)));
}

/* the uncertainty outputs stay finite and at most pi, in 6D (heading never referenced) over a long run and
 * after enormous gaps */
static void test_uncertainty_clamped(void)
{
    static orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_6D);
    double t = 0;
    for (int i = 0; i < 2000; i++) {
        t += (i % 100 == 99) ? 1e6 : 0.01;
        orient_vec3 acc = G_WORLD;
        orient_ahrs_update(&e, t, v3(0.3, -2, 1), &acc, NULL);
        orient_real si, sh;
        orient_ahrs_uncertainty(&e, &si, &sh);
        CHECK(isfinite(si) && isfinite(sh) && si >= 0 && sh >= 0 && si <= (orient_real)ORIENT_PI &&
              sh <= (orient_real)ORIENT_PI);
        orient_quat q = orient_ahrs_quat(&e);
        CHECK(isfinite(q.w) && isfinite(q.x) && isfinite(q.y) && isfinite(q.z));
    }
}

/* orient_ahrs_update_dt with the steps the time stamps give: the same code path, bit-identical state */
static void test_update_dt_same_path(void)
{
    static orient_ahrs a, b;
    orient_ahrs_init(&a, NULL, ORIENT_MODE_9D);
    orient_ahrs_init(&b, NULL, ORIENT_MODE_9D);
    orient_quat q = orient_quat_identity();
    double t = 0, tp = 0;
    for (int i = 0; i < 3000; i++) {
        tp = t;
        t += (i % 7 == 3) ? 0.013 : 0.01;
        orient_vec3 w = wander_rate(t, 1.0);
        q = orient_quat_integrate(q, w, (orient_real)(t - tp));
        orient_vec3 acc = to_body(q, G_WORLD), mag = to_body(q, M_WORLD);
        uint32_t fa = orient_ahrs_update(&a, t, w, &acc, (i % 4) ? NULL : &mag);
        uint32_t fb = orient_ahrs_update_dt(&b, (orient_real)(t - tp), w, &acc, (i % 4) ? NULL : &mag);
        CHECK(fa == fb);
    }
    orient_quat qa = orient_ahrs_quat(&a), qb = orient_ahrs_quat(&b);
    CHECK_MSG(memcmp(&qa, &qb, sizeof qa) == 0, "update and update_dt differ by %g deg", angle_deg(qa, qb));
    /* a non-positive or non-finite step is bad input, ignored */
    orient_ahrs saved = b;
    CHECK(orient_ahrs_update_dt(&b, 0, v3(0, 0, 0), NULL, NULL) & ORIENT_AHRS_BAD_INPUT);
    CHECK(orient_ahrs_update_dt(&b, (orient_real)-0.01, v3(0, 0, 0), NULL, NULL) & ORIENT_AHRS_BAD_INPUT);
    CHECK(orient_ahrs_update_dt(&b, (orient_real)NAN, v3(0, 0, 0), NULL, NULL) & ORIENT_AHRS_BAD_INPUT);
    CHECK(memcmp(&saved, &b, sizeof b) == 0);
}

int main(void)
{
    test_rates();
    test_gap_recovery();
    test_huge_sample_harmless();
    test_uncertainty_clamped();
    test_update_dt_same_path();
    return check_report("test_ahrs_input");
}
