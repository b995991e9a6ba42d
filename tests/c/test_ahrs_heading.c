/* SPDX-License-Identifier: MIT */
/*
 * test_ahrs_heading.c - the heading/vertical-bias filter and magnetic disturbance handling
 * (firmware/core/src/ahrs_heading.c): moving start, a vertical gyro bias learned in motion, a disturbance that
 * pulls the heading, a new homogeneous field, and reported heading/inclination std that cover the error.
 */
#include <math.h>
#include <string.h>

#include "ahrs_sim.h"
#include "check.h"

static double soft_iron_ = 0; /* when set: the magnetometer reads (I + soft_iron_ S) m, a residual calibration error */

typedef struct {
    double rms_head_late, worst_head_late; /* after t_late */
    double cover_head, cover_incl;         /* fraction of samples (after 10 s) within 1 sigma */
    uint32_t flags_last, flags_any_mid;    /* flags at the end, any flag between t_a and t_b */
} run_result;

/* 9D run at 100 Hz: wandering rotation of amplitude amp; gyro bias gb (body); field m_a, and m_b between t_a and
 * t_b (world frames); noise on the sensors when noisy */
static run_result run9(double dur, double amp, orient_vec3 gb, orient_vec3 m_a, orient_vec3 m_b, double t_a,
                       double t_b, double t_late, int noisy, orient_ahrs *e)
{
    run_result r = {0, 0, 0, 0, 0, 0};
    orient_ahrs_init(e, NULL, ORIENT_MODE_9D);
    const double dt = 0.01;
    orient_quat q = orient_quat_from_axis_angle(v3(0.3, -0.2, 1), (orient_real)1.0);
    double se = 0;
    long ne = 0, nc = 0, ch = 0, ci = 0;
    sim_rng_ = 777u;
    for (long i = 0; i < (long)(dur / dt); i++) {
        double t = (double)i * dt;
        orient_vec3 w = wander_rate(t, amp);
        if (i > 0) q = orient_quat_integrate(q, w, (orient_real)dt);
        orient_vec3 acc = to_body(q, G_WORLD);
        orient_vec3 mag = to_body(q, (t >= t_a && t < t_b) ? m_b : m_a);
        if (soft_iron_ > 0) {
            orient_real k = (orient_real)soft_iron_;
            mag = v3((double)(mag.x + k * (mag.x + mag.y)), (double)(mag.y + k * (mag.x - mag.y + mag.z)),
                     (double)(mag.z + k * (mag.y + mag.z)));
        }
        orient_vec3 gm = orient_vec3_add(w, gb);
        if (noisy) {
            gm = orient_vec3_add(gm, sim_noise3(0.002));
            acc = orient_vec3_add(acc, sim_noise3(0.03));
            mag = orient_vec3_add(mag, sim_noise3(0.3));
        }
        uint32_t f = orient_ahrs_update(e, t, gm, &acc, (i % 2) ? NULL : &mag);
        if (t >= t_a && t < t_b) r.flags_any_mid |= f;
        r.flags_last = f;
        orient_quat qe = orient_ahrs_quat(e);
        /* the truth's north is that of the field in use at the end (a new field defines the heading) */
        double dh = heading_err_deg(qe, q), di = incl_err_deg(qe, q);
        if (t > t_late) {
            se += dh * dh;
            ne++;
            r.worst_head_late = dh > r.worst_head_late ? dh : r.worst_head_late;
        }
        if (t > 10) {
            orient_real si, sh;
            orient_ahrs_uncertainty(e, &si, &sh);
            nc++;
            ch += dh <= (double)sh / DEG;
            ci += di <= (double)si / DEG;
        }
    }
    r.rms_head_late = ne ? sqrt(se / (double)ne) : 0;
    r.cover_head = nc ? (double)ch / (double)nc : 0;
    r.cover_incl = nc ? (double)ci / (double)nc : 0;
    return r;
}

/* moving from the first sample, with a turn-on bias of 0.5 deg/s on every axis: the heading converges, and the
 * std it reports is honest while it does */
static void test_moving_start(void)
{
    static orient_ahrs e;
    orient_vec3 gb = v3(0.0087, -0.0087, 0.0087);
    run_result r = run9(60, 1.0, gb, M_WORLD, M_WORLD, 1e9, 1e9, 20, 1, &e);
    CHECK_MSG(r.rms_head_late < 2.0, "moving start: heading RMS after 20 s %g deg", r.rms_head_late);
    CHECK_MSG(r.worst_head_late < 8.0, "moving start: worst heading after 20 s %g deg", r.worst_head_late);
}

/* a vertical (body z, the body mostly upright) gyro bias of 5 deg/s, in motion from a clean field: learned */
static void test_vertical_bias_learned(void)
{
    static orient_ahrs e;
    orient_vec3 gb = v3(0, 0, 5 * DEG);
    run_result r = run9(120, 0.6, gb, M_WORLD, M_WORLD, 1e9, 1e9, 90, 0, &e);
    orient_vec3 b = orient_ahrs_bias(&e);
    CHECK_MSG(fabs((double)b.z - 5 * DEG) < 0.5 * DEG, "vertical bias learned %g deg/s (true 5)", (double)b.z / DEG);
    CHECK_MSG(r.worst_head_late < 2.0, "heading with a 5 deg/s vertical bias after 90 s: %g deg", r.worst_head_late);
}

/* field disturbances for 10 s: a magnet's field of 10 % of the earth field's norm added (east and down: the norm
 * rises 7 %, the horizontal part turns 11 deg), a field 12 % stronger, one whose dip is 15 deg flatter: flagged,
 * and the heading stays within 1 deg */
static void test_disturbance_rejected(void)
{
    static orient_ahrs e;
    double nb = (double)orient_vec3_norm(M_WORLD);
    orient_vec3 md = orient_vec3_add(M_WORLD, v3(0.1 * nb / sqrt(2.0), 0, -0.1 * nb / sqrt(2.0)));
    /* (a field that comes at once is found by the innovation's step, which the gyro does not back: the heading
     * holds; with the sensors' noise too) */
    for (int noisy = 0; noisy <= 1; noisy++) {
        run_result r = run9(60, 0.5, v3(0, 0, 0), M_WORLD, md, 30, 40, 30, noisy, &e);
        CHECK(r.flags_any_mid & ORIENT_AHRS_MAG_REJECTED);
        CHECK_MSG(r.worst_head_late < 1.0, "heading during and after a 10 %% magnet field (noise %d): up to %g deg",
                  noisy, r.worst_head_late);
    }
    run_result r;
    orient_vec3 ms = orient_vec3_scale(M_WORLD, (orient_real)1.12);
    r = run9(60, 0.5, v3(0, 0, 0), M_WORLD, ms, 30, 40, 30, 0, &e);
    CHECK(r.flags_any_mid & ORIENT_AHRS_MAG_REJECTED);
    CHECK_MSG(r.worst_head_late < 1.0, "heading with a 12 %% stronger field: up to %g deg", r.worst_head_late);
    orient_vec3 mdip = orient_quat_rotate(orient_quat_from_axis_angle(v3(1, 0, 0), (orient_real)(15 * DEG)), M_WORLD);
    r = run9(60, 0.5, v3(0, 0, 0), M_WORLD, mdip, 30, 40, 30, 0, &e);
    CHECK(r.flags_any_mid & ORIENT_AHRS_MAG_REJECTED);
    CHECK_MSG(r.worst_head_late < 1.0, "heading with a 15 deg dip disturbance: up to %g deg", r.worst_head_late);
    /* the hardest case: 10 % of the norm added exactly east (norm and dip change by under 1 %: only the heading
     * innovation shows it, 16 deg against the gyro): its step is held out too */
    orient_vec3 me = orient_vec3_add(M_WORLD, v3(0.1 * nb, 0, 0));
    for (int noisy = 0; noisy <= 1; noisy++) {
        r = run9(60, 0.5, v3(0, 0, 0), M_WORLD, me, 30, 40, 30, noisy, &e);
        CHECK(r.flags_any_mid & ORIENT_AHRS_MAG_REJECTED);
        CHECK_MSG(r.worst_head_late < 1.0, "heading with 10 %% of the field added east (noise %d): up to %g deg",
                  noisy, r.worst_head_late);
    }
}

/* a new homogeneous field (30 % stronger, its north 12 deg away: another place) from 20 s on, while turning:
 * accepted without a human; the heading then follows its north */
static void test_new_field_accepted(void)
{
    static orient_ahrs e;
    orient_quat rz = orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)(12 * DEG));
    orient_vec3 mb = orient_vec3_scale(orient_quat_rotate(rz, M_WORLD), (orient_real)1.3);
    /* truth heading is referenced to the new field's north: compare against the truth turned by +12 deg */
    run_result r = run9(150, 0.7, v3(0, 0, 0), M_WORLD, mb, 20, 1e9, 1e9, 0, &e);
    CHECK_MSG(!(r.flags_last & ORIENT_AHRS_MAG_REJECTED), "the new field is still rejected after 130 s");
    /* the estimate's heading against the truth: -12 deg (the new field's north is 12 deg east of the old) */
    orient_quat q = orient_quat_from_axis_angle(v3(0.3, -0.2, 1), (orient_real)1.0);
    for (long i = 1; i < 15000; i++) q = orient_quat_integrate(q, wander_rate((double)i * 0.01, 0.7), (orient_real)0.01);
    double d = heading_err_signed_deg(orient_ahrs_quat(&e), orient_quat_mul(orient_quat_conj(rz), q));
    CHECK_MSG(fabs(d) < 2.0, "heading against the new field's north: %g deg", d);
}

/* the reported std covers the error: about 68 % of the samples within 1 sigma (accepted: 50 .. 99 %), with sensor
 * noise, a gyro bias and a residual soft-iron error of 5 % (what a roughly calibrated magnetometer keeps) */
static void test_std_covers_error(void)
{
    static orient_ahrs e;
    soft_iron_ = 0.05;
    run_result r = run9(120, 1.0, v3(0.005, -0.003, 0.004), M_WORLD, M_WORLD, 1e9, 1e9, 1e9, 1, &e);
    CHECK_MSG(r.cover_head >= 0.5 && r.cover_head <= 0.99, "heading within 1 sigma: %.0f %% of samples",
              100 * r.cover_head);
    CHECK_MSG(r.cover_incl >= 0.5 && r.cover_incl <= 0.999, "inclination within 1 sigma: %.0f %% of samples",
              100 * r.cover_incl);
    soft_iron_ = 0;
}

/* a phone's raw gyro: a turn-on bias of 3 deg/s on each axis, ten times the MEMS prior (bias_sigma_init), in motion
 * from the first sample. The bias loop's covariance settles within seconds whatever the error, so it says nothing
 * of that; the loop's innovations do, and the reported inclination std takes them in (share of the samples within
 * 1 sigma: 25 % from the covariance alone, 48 % with the innovations; this wander turns faster than the benchmark
 * families' motions, on which the inclination is covered on 72-92 %). The heading std holds. */
static void test_std_covers_large_turn_on_bias(void)
{
    static orient_ahrs e;
    run_result r = run9(40, 1.0, v3(3 * DEG, -3 * DEG, 3 * DEG), M_WORLD, M_WORLD, 1e9, 1e9, 1e9, 1, &e);
    printf("turn-on bias 3 deg/s: heading %.0f %%, inclination %.0f %% of samples within 1 sigma\n",
           100 * r.cover_head, 100 * r.cover_incl);
    CHECK_MSG(r.cover_head >= 0.5 && r.cover_head <= 0.99, "heading within 1 sigma: %.0f %% of samples",
              100 * r.cover_head);
    CHECK_MSG(r.cover_incl >= 0.4 && r.cover_incl <= 0.999, "inclination within 1 sigma: %.0f %% of samples",
              100 * r.cover_incl);
}

/* a phone held roughly level and turned about the vertical (texting), its raw gyro with a vertical bias of 4 deg/s
 * (and 0.2 / -0.3 deg/s horizontal), from a moving start, field at 25 Hz: the vertical bias is learned from the field
 * and the heading holds after 20 s (RMS 4.3 deg with the earlier 0.29 deg/s bias prior and the tilt weighed by the
 * covariance alone, 0.6 now) */
static void test_level_phone_vertical_bias(void)
{
    static orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    const double dt = 0.01;
    orient_quat q = orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)0.5);
    const orient_vec3 gb = v3(0.2 * DEG, -0.3 * DEG, 4 * DEG);
    sim_rng_ = 777u;
    double se = 0;
    long n = 0;
    for (long i = 0; i < 6000; i++) {
        double t = (double)i * dt;
        orient_vec3 w = v3(0.1 * sin(0.9 * t), 0.1 * cos(0.7 * t), 0.8 * sin(0.5 * t) + 0.3 * sin(1.3 * t));
        if (i > 0) q = orient_quat_integrate(q, w, (orient_real)dt);
        orient_vec3 acc = orient_vec3_add(to_body(q, G_WORLD), sim_noise3(0.03));
        orient_vec3 mag = orient_vec3_add(to_body(q, M_WORLD), sim_noise3(0.3));
        orient_vec3 gm = orient_vec3_add(orient_vec3_add(w, gb), sim_noise3(0.002));
        orient_ahrs_update(&e, t, gm, &acc, (i % 4) ? NULL : &mag);
        if (t > 20) {
            double dh = heading_err_deg(orient_ahrs_quat(&e), q);
            se += dh * dh;
            n++;
        }
    }
    double rms = sqrt(se / (double)n);
    orient_vec3 b = orient_ahrs_bias(&e);
    CHECK_MSG(rms < 2.5, "level phone, 4 deg/s vertical bias: heading RMS after 20 s %g deg", rms);
    CHECK_MSG(fabs((double)b.z - 4 * DEG) < 0.3 * DEG, "vertical bias learned %g deg/s (true 4)", (double)b.z / DEG);
}


/* one 100 Hz sample of the magnet tests: the truth q turned by w over dt (not at i = 0), noisy gyro, accelerometer
 * and field (plus the magnet's hard iron while it is on) into the estimator */
static void magnet_step(orient_ahrs *e, orient_quat *q, int i, double dt, orient_vec3 w, int magnet_on,
                        orient_vec3 hard)
{
    if (i > 0) *q = orient_quat_integrate(*q, w, (orient_real)dt);
    orient_vec3 acc = orient_vec3_add(to_body(*q, G_WORLD), sim_noise3(0.03));
    orient_vec3 mag = orient_vec3_add(to_body(*q, M_WORLD), sim_noise3(0.3));
    if (magnet_on) mag = orient_vec3_add(mag, hard);
    orient_ahrs_update(e, i * dt, orient_vec3_add(w, sim_noise3(0.002)), &acc, &mag);
}

/* a magnet fixed to the sensor (+25 uT along body z, -10 along x) put on at 30 s while the sensor rests with the
 * heading learned; it turns from 35 s on: the field fails the norm/dip tests and the heading holds on the gyro
 * while the hard iron is learned (quickly: the rest taught the estimate nothing). The first estimates applied are
 * still partial; they must not re-take the heading (widen its variance or restart it) from a field they correct
 * only partly: the heading was not learned through the old correction while the field was rejected. */
static void test_magnet_attached_at_rest(void)
{
    const orient_vec3 hard = v3(-10, 0, 25);
    static orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    orient_quat q = orient_quat_from_axis_angle(v3(0.3, -0.2, 1), (orient_real)1.0);
    double worst = 0;
    const double dt = 0.01;
    sim_rng_ = 4242u;
    for (int i = 0; i < 12000; i++) { /* 120 s */
        double t = i * dt, tm = t - 35;
        orient_vec3 w = tm > 0 ? v3(0.8 * sin(0.37 * tm), 0.6 * sin(0.23 * tm + 1), 1.0 * sin(0.11 * tm + 0.5))
                               : v3(0, 0, 0);
        magnet_step(&e, &q, i, dt, w, t >= 30, hard);
        if (t >= 30) {
            double err = world_heading_err_deg(orient_ahrs_quat(&e), q);
            if (err > worst) worst = err;
        }
    }
    orient_vec3 d = orient_vec3_sub(e.hi.b, hard);
    CHECK_MSG(orient_vec3_norm(d) < ORIENT_R(1.0), "hard iron estimate (%g, %g, %g), true (-10, 0, 25)",
              (double)e.hi.b.x, (double)e.hi.b.y, (double)e.hi.b.z);
    CHECK_MSG(worst < 1.5, "heading after a magnet was put on: up to %g deg", worst);
}

/* a magnet fixed to the sensor (as in test_magnet_attached_at_rest) taken off at 80 s while it turns: the field as
 * corrected fails while the raw one fits the reference, and the estimate is dropped (with a 200 s memory, learning
 * the new hard iron of zero would take minutes, while the heading follows the wrongly corrected field) */
static void test_magnet_taken_off(void)
{
    const orient_vec3 hard = v3(-10, 0, 25);
    static orient_ahrs e;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    orient_quat q = orient_quat_from_axis_angle(v3(0.3, -0.2, 1), (orient_real)1.0);
    double worst = 0;
    const double dt = 0.01;
    sim_rng_ = 4242u;
    for (int i = 0; i < 14000; i++) { /* 140 s */
        double t = i * dt;
        orient_vec3 w = v3(0.8 * sin(0.37 * t), 0.6 * sin(0.23 * t + 1), 1.0 * sin(0.11 * t + 0.5));
        magnet_step(&e, &q, i, dt, w, t < 80, hard);
        if (t >= 85) {
            double err = world_heading_err_deg(orient_ahrs_quat(&e), q);
            if (err > worst) worst = err;
        }
        if (i == 7999) {
            orient_vec3 d = orient_vec3_sub(e.hi.b, hard);
            CHECK_MSG(orient_vec3_norm(d) < ORIENT_R(1.0), "hard iron estimate before it is taken off (%g, %g, %g)",
                      (double)e.hi.b.x, (double)e.hi.b.y, (double)e.hi.b.z);
        }
    }
    CHECK_MSG(orient_vec3_norm(e.hi.b) < ORIENT_R(1.0), "hard iron estimate 60 s after it was taken off (%g, %g, %g)",
              (double)e.hi.b.x, (double)e.hi.b.y, (double)e.hi.b.z);
    CHECK_MSG(worst < 2.0, "heading after the magnet was taken off: up to %g deg", worst);
}

/* the field's north turns by 36 deg at 1.2 deg/s (from 20 s to 50 s; walking into a building whose steel turns
 * it), then stays: the heading follows it, lagging. A lag is a heading error (the innovations' mean), not noise
 * of the field: the covariance matching of the field's floor (e2) takes the innovations about their mean, or it
 * would count the lag as measurement noise and then follow the new north all the more slowly (5.96 deg RMS after
 * 50 s, e2 (4.5 deg)^2, where 2.3 deg) */
static void test_turning_north_followed(void)
{
    static orient_ahrs e;
    const double rate = 1.2 * DEG;
    orient_ahrs_init(&e, NULL, ORIENT_MODE_9D);
    orient_quat q = orient_quat_from_axis_angle(v3(0.3, -0.2, 1), (orient_real)1.0);
    sim_rng_ = 99u;
    double se = 0;
    long n = 0;
    for (int i = 0; i < 9000; i++) { /* 90 s */
        double t = i * 0.01;
        orient_vec3 w = wander_rate(t, 0.7);
        if (i > 0) q = orient_quat_integrate(q, w, (orient_real)0.01);
        double ang = t < 20 ? 0 : (t < 50 ? (t - 20) * rate : 30 * rate);
        orient_quat rz = orient_quat_from_axis_angle(v3(0, 0, 1), (orient_real)ang);
        orient_vec3 acc = orient_vec3_add(to_body(q, G_WORLD), sim_noise3(0.03));
        orient_vec3 mag = orient_vec3_add(to_body(q, orient_quat_rotate(rz, M_WORLD)), sim_noise3(0.3));
        orient_ahrs_update(&e, t, orient_vec3_add(w, sim_noise3(0.002)), &acc, (i % 2) ? NULL : &mag);
        if (t > 50) {
            /* against the truth referenced to the turned north */
            double d = world_heading_err_deg(orient_ahrs_quat(&e), orient_quat_mul(orient_quat_conj(rz), q));
            se += d * d;
            n++;
        }
    }
    double rms = sqrt(se / (double)n);
    CHECK_MSG(rms < 4.0, "heading RMS after the field's north turned: %g deg", rms);
}

int main(void)
{
    test_moving_start();
    test_vertical_bias_learned();
    test_disturbance_rejected();
    test_new_field_accepted();
    test_std_covers_error();
    test_std_covers_large_turn_on_bias();
    test_level_phone_vertical_bias();
    test_magnet_attached_at_rest();
    test_magnet_taken_off();
    test_turning_north_followed();
    return check_report("test_ahrs_heading");
}
