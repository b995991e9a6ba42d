/* SPDX-License-Identifier: MIT */
/*
 * ahrs.c - the Orient attitude estimator: exponential-map strapdown integration and 6D/9D fusion.
 *
 * Structure (see orient/ahrs_state.h): q = h (x) a (x) g. The ideas are VQF's (Laidig & Seel 2023,
 * doi:10.1016/j.inffus.2022.10.014): accelerometer low-pass filtered in an almost-inertial frame, rest
 * detection for bias estimation, in-motion bias estimation from the inclination corrections, magnetic
 * disturbance detection on field norm and dip. The formulation is leaner: first-order filter stages (gain
 * dt / (tau + dt), valid for any dt, so jitter and changed rates need no recomputed coefficients), the in-motion
 * bias Kalman filter run at a decimated rate with a 2-row measurement (a 2x2 inverse), and a heading correction
 * kept as a quaternion. Added: online hard-iron estimation from gyro-aided sample pairs (a magnet fixed to the
 * sensor), in-motion estimation of the gyro's scale-factor and cross-axis errors in the same loop as the bias,
 * and an optional output prediction over the sensor's delay (settings.latency, off by default).
 */
#include <math.h>
#include <stddef.h>

#include "orient/ahrs.h"
#include "orient/quat.h"
#include "orient/vec3.h"

/*
 * Defaults: one set for all sensors, rates and trials. Time constants and thresholds were tuned on the BROAD
 * benchmark (bench/bench_broad.py) with all twelve trials together (coordinate search on the mean scores);
 * latency stays 0 because it is a property of a sensor, not of the filter. The noise figures are those of typical MEMS
 * consumer IMUs (gyro noise density ~0.01 deg/s/sqrt(Hz); the BMI160 datasheet gives 0.007).
 */
const orient_ahrs_settings orient_ahrs_default_settings = {
    .integrator = ORIENT_INTEGRATOR_EXP,
    .max_gap = 0.1,
    .tau_acc = ORIENT_R(2.5),
    .tau_acc_rest = ORIENT_R(10.0),
    .tau_mag = ORIENT_R(25.0),
    .acc_reject = ORIENT_R(100.0), /* effectively off: averaging in frame I needs the accelerations to cancel */
    .gravity = ORIENT_R(9.81),
    .bias_clip = ORIENT_R(0.06), /* 3.4 deg/s */
    .tau_bias_rest = ORIENT_R(10.0),
    /* In-motion bias Kalman filter: while the bias is unknown its gain is limited only by the low-pass the
     * measurement comes through; it settles at a 4 s time constant. With VQF's values (0.5 deg/s, 0.1 deg/s,
     * 100 s) BROAD 6D is 0.584 deg and simulated 6D 1.83 deg; with these 0.519 and 1.24 (a scalar LMS step with
     * a 2 s time constant before: 0.521 and 1.40; bench/bench_broad.py, bench/bench_sim_accuracy.py). */
    .bias_sigma_init = ORIENT_R(0.005),     /* 0.29 deg/s */
    .bias_sigma_motion = ORIENT_R(0.0002), /* 0.011 deg/s */
    .tau_bias_motion = ORIENT_R(4.0),
    .bias_decim = 5, /* 4 costs 4 % more per update for the same scores */
    .bias_motion_noise = ORIENT_R(0.01),
    /* 0 -> 0.1: simulated 9D total 3.52 -> 2.23 deg (hand-held 11.1 -> 3.3), 6D 1.07 -> 1.24; BROAD 9D 1.57 -> 1.59 */
    .bias_vertical_factor = ORIENT_R(0.1),
    .tau_bias_var = ORIENT_R(1.0),
    .tau_bias_mag = ORIENT_R(0.0),
    /* MEMS gyros' sensitivity is specified to +-1..3% and their cross-axis sensitivity to +-1..2% (MPU-9250 datasheet
     * PS-MPU-9250A-01 table 1: +-3% and +-2%); at BROAD's fast rotations (rms 7-9 rad/s) 0.3% drifts 1.5 deg/s */
    .tau_scale = ORIENT_R(0.4),
    .scale_clip = ORIENT_R(0.03),
    .cross_clip = ORIENT_R(0.02),
    .scale_min_rate = ORIENT_R(2.6),
    .rest_tau = ORIENT_R(0.1),
    .rest_th_gyr = ORIENT_R(0.08),
    .rest_th_acc = ORIENT_R(0.8),
    .rest_min_t = ORIENT_R(0.5),
    .rest_th_tilt = ORIENT_R(0.01), /* 0.6 deg; the long run (test_longrun) needs it: 0.005 .. 0.01 */
    .mag_norm_th = ORIENT_R(0.15),
    .mag_dip_th = ORIENT_R(0.17), /* in sin(dip): ~10 deg */
    .mag_min_undisturbed_t = ORIENT_R(0.5),
    .mag_max_reject_t = ORIENT_R(60.0),
    .mag_reject_factor = ORIENT_R(2.0),
    .mag_new_t = ORIENT_R(20.0),
    .mag_new_first_t = ORIENT_R(5.0),
    .mag_new_min_gyr = ORIENT_R(0.35), /* 20 deg/s */
    .tau_mag_ref = ORIENT_R(20.0),
    .mag_period = ORIENT_R(0.02), /* use the magnetometer at 50 Hz at most */
    .tau_hi = ORIENT_R(200.0),
    .hi_pair_t = ORIENT_R(0.05),
    .hi_min_info = ORIENT_R(0.3),
    .hi_max = ORIENT_R(100.0),
    .hi_min = ORIENT_R(3.0),
    .hi_restart = ORIENT_R(15.0),
    .mag_delay_comp = false,
    .latency = ORIENT_R(0.0),
    .gyr_noise = ORIENT_R(0.00017), /* 0.01 deg/s/sqrt(Hz) */
    .acc_dir_noise = ORIENT_R(0.005),
    .mag_dir_noise = ORIENT_R(0.02),
};

static orient_real gain(orient_real dt, orient_real tau)
{
    return tau > ORIENT_R(0.0) ? dt / (tau + dt) : ORIENT_R(1.0);
}

static orient_real clampr(orient_real x, orient_real lim)
{
    return x > lim ? lim : (x < -lim ? -lim : x);
}

static bool finite3(const orient_vec3 *v)
{
    return isfinite(v->x) && isfinite(v->y) && isfinite(v->z);
}

static void bias_p_reset(orient_ahrs *e)
{
    orient_real p0 = e->s.bias_sigma_init * e->s.bias_sigma_init;
    for (int i = 0; i < 6; i++) {
        e->bias_p[i] = 0;
    }
    e->bias_p[0] = e->bias_p[3] = e->bias_p[5] = p0;
}

/* Mean variance of the bias components (uncertainty output). */
static orient_real bias_var_mean(const orient_ahrs *e)
{
    return (e->bias_p[0] + e->bias_p[3] + e->bias_p[5]) / 3;
}

static void reset_orientation(orient_ahrs *e)
{
    e->g = orient_quat_identity();
    e->a = orient_quat_identity();
    e->h = orient_quat_identity();
    e->prev_dtheta = orient_vec3_make(0, 0, 0);
    e->acc_lp = orient_vec3_make(0, 0, 0);
    e->acc_lp1 = orient_vec3_make(0, 0, 0);
    e->bm_init = false;
    e->bm_var = 0;
    e->bm_count = 0;
    e->bm_dt = 0;
    e->bm_c[0] = e->bm_c[1] = 0;
    e->acc_n = 0;
    e->mag_n = 0;
    e->mag_warm_done = false;
    e->initialized = false;
    e->var_incl = ORIENT_R(1.0);
    e->var_head = ORIENT_R(4.0);
}

void orient_ahrs_init(orient_ahrs *ahrs, const orient_ahrs_settings *settings, orient_mode mode)
{
    orient_ahrs *e = ahrs;
    e->s = settings ? *settings : orient_ahrs_default_settings;
    e->mode = (int)mode;
    e->flags = 0;
    e->t_last = 0.0;
    e->have_t = false;
    e->last_w = orient_vec3_make(0, 0, 0);
    reset_orientation(e);
    e->rest_gyr_lp = orient_vec3_make(0, 0, 0);
    e->rest_acc_lp = orient_vec3_make(0, 0, 0);
    e->rest_t = 0;
    for (int i = 0; i < ORIENT_AHRS_REST_SNAPS; i++) {
        e->rest_snap[i] = orient_vec3_make(0, 0, 0);
    }
    e->rest_snap_t = 0;
    e->rest_acc_ref = orient_vec3_make(0, 0, 0);
    e->rest_init = false;
    e->rest = false;
    e->bias = orient_vec3_make(0, 0, 0);
    for (int i = 0; i < 9; i++) {
        e->gm[i] = 0;
    }
    bias_p_reset(e);
    e->mag_ref_norm = 0;
    e->mag_ref_dip = 0;
    e->mag_cand_norm = -1;
    e->mag_cand_dip = 0;
    e->mag_cand_t = 0;
    e->mag_undisturbed_t = 0;
    e->mag_reject_t = e->s.mag_max_reject_t;
    e->mag_dist = true;
    e->mag_have_ref = false;
    e->mag_t_last = 0.0;
    e->hi = orient_vec3_make(0, 0, 0);
    for (int i = 0; i < 10; i++) {
        e->hi_A[i] = 0;
    }
    for (int i = 0; i < 4; i++) {
        e->hi_y[i] = 0;
    }
    e->hi_ref_u = orient_vec3_make(0, 0, 0);
    e->hi_delay = 0;
    e->hi_ref_p = orient_vec3_make(0, 0, 0);
    e->hi_ref_g = orient_quat_identity();
    e->hi_ref_t = 0.0;
    e->hi_have_ref = false;
}

void orient_ahrs_reset(orient_ahrs *ahrs)
{
    reset_orientation(ahrs);
}

void orient_ahrs_set_quat(orient_ahrs *ahrs, orient_quat q)
{
    ahrs->g = orient_quat_normalize(q);
    ahrs->a = orient_quat_identity();
    ahrs->h = orient_quat_identity();
    ahrs->initialized = true;
    ahrs->acc_n = 0; /* the acc filter state (frame I) no longer matches g */
    ahrs->mag_n = 0;
    ahrs->mag_warm_done = false;
}

void orient_ahrs_zero_heading(orient_ahrs *ahrs)
{
    /* Heading of the body x axis in the world: psi = atan2(R21, R11); rotate the world by -psi about z. */
    orient_quat q = orient_ahrs_quat(ahrs);
    orient_vec3 xw = orient_quat_rotate(q, orient_vec3_make(1, 0, 0));
    orient_real psi = orient_atan2(xw.y, xw.x);
    orient_quat rz = orient_quat_make(orient_cos(-psi / 2), 0, 0, orient_sin(-psi / 2));
    ahrs->h = orient_quat_normalize(orient_quat_mul(rz, ahrs->h));
}

void orient_ahrs_set_mode(orient_ahrs *ahrs, orient_mode mode)
{
    if ((int)mode == ORIENT_MODE_9D && ahrs->mode != ORIENT_MODE_9D) {
        ahrs->mag_n = 0; /* take the heading from the next magnetometer samples quickly */
        ahrs->mag_warm_done = false;
    }
    ahrs->mode = (int)mode;
}

/* Gyro bias loop: a correction c (rotation vector, world frame, applied as q <- exp(c) (x) q) means the gyro
 * integrated by -q^-1 c too much; feed that back into the bias (bias -= c_body / tau). */
static void bias_feedback(orient_ahrs *e, orient_quat q, orient_vec3 c_world, orient_real dt, orient_real tau)
{
    orient_vec3 cb = orient_quat_rotate(orient_quat_conj(q), c_world);
    orient_real lim = e->s.bias_clip * dt; /* clip the implied rate disagreement to bias_clip */
    orient_real k = ORIENT_R(1.0) / tau;
    e->bias.x = clampr(e->bias.x - k * clampr(cb.x, lim), e->s.bias_clip);
    e->bias.y = clampr(e->bias.y - k * clampr(cb.y, lim), e->s.bias_clip);
    e->bias.z = clampr(e->bias.z - k * clampr(cb.z, lim), e->s.bias_clip);
}

static void rest_update(orient_ahrs *e, orient_vec3 gyr, const orient_vec3 *acc, orient_real dt)
{
    const orient_ahrs_settings *s = &e->s;
    orient_real k = gain(dt, s->rest_tau);
    bool still;
    if (!e->rest_init) {
        e->rest_gyr_lp = gyr;
        e->rest_acc_lp = acc ? *acc : orient_vec3_make(0, 0, 0);
        e->rest_init = acc != NULL;
        return;
    }
    e->rest_gyr_lp = orient_vec3_add(e->rest_gyr_lp, orient_vec3_scale(orient_vec3_sub(gyr, e->rest_gyr_lp), k));
    orient_vec3 dg = orient_vec3_sub(gyr, e->rest_gyr_lp);
    still = orient_vec3_dot(dg, dg) < s->rest_th_gyr * s->rest_th_gyr &&
            orient_fabs(e->rest_gyr_lp.x) <= s->bias_clip && orient_fabs(e->rest_gyr_lp.y) <= s->bias_clip &&
            orient_fabs(e->rest_gyr_lp.z) <= s->bias_clip;
    if (acc) {
        e->rest_acc_lp =
            orient_vec3_add(e->rest_acc_lp, orient_vec3_scale(orient_vec3_sub(*acc, e->rest_acc_lp), k));
        orient_vec3 da = orient_vec3_sub(*acc, e->rest_acc_lp);
        still = still && orient_vec3_dot(da, da) < s->rest_th_acc * s->rest_th_acc;
        /* and gravity must stay where it was when the stillness began: a rotation that starts slowly keeps the
         * gyro and accelerometer deviations small, but it tilts the accelerometer */
        if (still && s->rest_th_tilt > ORIENT_R(0.0)) {
            if (e->rest_t <= ORIENT_R(0.0)) {
                e->rest_acc_ref = e->rest_acc_lp;
            } else {
                orient_real c = orient_vec3_dot(e->rest_acc_lp, e->rest_acc_ref);
                orient_real n2 = orient_vec3_dot(e->rest_acc_lp, e->rest_acc_lp) *
                                 orient_vec3_dot(e->rest_acc_ref, e->rest_acc_ref);
                /* cos^2 of the angle >= 1 - th^2 (about cos^2 th: 1 - th^2 + th^4 / 3, so a hair stricter) */
                still = c > ORIENT_R(0.0) && c * c >= (ORIENT_R(1.0) - s->rest_th_tilt * s->rest_th_tilt) * n2;
            }
        }
    }
    bool was_rest = e->rest;
    if (still) {
        e->rest_t += dt;
        e->rest = e->rest_t >= s->rest_min_t;
    } else {
        e->rest_t = 0;
        e->rest = false;
    }
    /* A rotation that starts slowly looks like rest until its rate leaves the thresholds (or, tilting, until
     * rest_th_tilt), and the rest filter learns it as bias meanwhile (the long run's ramps out of its still
     * periods: up to 0.025 rad/s of false bias, 8 deg of error). So the bias is snapshotted every rest_min_t while
     * at rest, and when rest ends it goes back to the oldest of ORIENT_AHRS_REST_SNAPS snapshots (taken that many
     * rest_min_t earlier, or at the start of a shorter rest). */
    if (e->rest && !was_rest) {
        for (int i = 0; i < ORIENT_AHRS_REST_SNAPS; i++) {
            e->rest_snap[i] = e->bias;
        }
        e->rest_snap_t = 0;
    } else if (e->rest) {
        e->rest_snap_t += dt;
        if (e->rest_snap_t >= s->rest_min_t) {
            for (int i = 0; i + 1 < ORIENT_AHRS_REST_SNAPS; i++) {
                e->rest_snap[i] = e->rest_snap[i + 1];
            }
            e->rest_snap[ORIENT_AHRS_REST_SNAPS - 1] = e->bias;
            e->rest_snap_t = 0;
        }
    } else if (was_rest) {
        e->bias = e->rest_snap[0];
        /* and the in-motion filter gets back at least its settled variance, so that what the snapshot still holds
         * of such a start is corrected at the settled rate, not at the rest filter's much smaller variance */
        orient_real pf = s->bias_sigma_motion * s->bias_sigma_motion;
        e->bias_p[0] = e->bias_p[0] > pf ? e->bias_p[0] : pf;
        e->bias_p[3] = e->bias_p[3] > pf ? e->bias_p[3] : pf;
        e->bias_p[5] = e->bias_p[5] > pf ? e->bias_p[5] : pf;
    }
    if (e->rest && dt > ORIENT_R(0.0)) {
        /* At rest the filtered gyro is the bias (ahrs.h: "estimate the bias at rest"). Kalman gain of a constant
         * seen through white noise of density N: one sample of the low-passed gyro counts as a measurement of
         * variance N^2 / dt, so a poorly known bias (start, after motion) is averaged in within a fraction of
         * a second rather than tau_bias_rest; the gain never drops below dt / tau_bias_rest (a bias that drifts). */
        orient_real rm = s->gyr_noise * s->gyr_noise / dt, kmin = gain(dt, s->tau_bias_rest);
        /* floor: the variance of a tau-average of white noise, N^2 / (2 tau) */
        orient_real vmin = s->gyr_noise * s->gyr_noise / (2 * s->tau_bias_rest);
        orient_real *P = e->bias_p; /* packed: 00 01 02 11 12 22 */
        orient_real kx = P[0] / (P[0] + rm), ky = P[3] / (P[3] + rm), kz = P[5] / (P[5] + rm);
        kx = kx > kmin ? kx : kmin;
        ky = ky > kmin ? ky : kmin;
        kz = kz > kmin ? kz : kmin;
        e->bias.x += kx * clampr(e->rest_gyr_lp.x - e->bias.x, s->bias_clip);
        e->bias.y += ky * clampr(e->rest_gyr_lp.y - e->bias.y, s->bias_clip);
        e->bias.z += kz * clampr(e->rest_gyr_lp.z - e->bias.z, s->bias_clip);
        /* covariance: (I - K) P (I - K) + K R K with K diagonal (exact on the diagonal) */
        orient_real cx = ORIENT_R(1.0) - kx, cy = ORIENT_R(1.0) - ky, cz = ORIENT_R(1.0) - kz;
        P[0] *= cx;
        P[3] *= cy;
        P[5] *= cz;
        P[1] *= cx * cy;
        P[2] *= cx * cz;
        P[4] *= cy * cz;
        P[0] = P[0] > vmin ? P[0] : vmin;
        P[3] = P[3] > vmin ? P[3] : vmin;
        P[5] = P[5] > vmin ? P[5] : vmin;
    }
}

/* The rate the estimator integrates: bias removed, scale-factor and cross-axis errors corrected (u + M u). */
static orient_vec3 corrected_rate(const orient_ahrs *e, orient_vec3 gyr)
{
    orient_vec3 u = orient_vec3_sub(gyr, e->bias);
    const orient_real *m = e->gm;
    return orient_vec3_make(u.x + m[0] * u.x + m[1] * u.y + m[2] * u.z, u.y + m[3] * u.x + m[4] * u.y + m[5] * u.z,
                            u.z + m[6] * u.x + m[7] * u.y + m[8] * u.z);
}

static void integrate(orient_ahrs *e, orient_vec3 w, orient_real dt)
{
    orient_vec3 th = orient_vec3_scale(w, dt);
    switch (e->s.integrator) {
    case ORIENT_INTEGRATOR_EULER: {
        orient_quat d = orient_quat_mul(e->g, orient_quat_make(0, th.x, th.y, th.z));
        e->g = orient_quat_normalize(orient_quat_make(e->g.w + d.w / 2, e->g.x + d.x / 2, e->g.y + d.y / 2,
                                                      e->g.z + d.z / 2));
        break;
    }
    case ORIENT_INTEGRATOR_EXP_CONING: {
        /* Two-sample coning correction for interval-average rates (Savage 1998, "Strapdown inertial navigation
         * integration algorithm design part 1", J. Guid. Control Dyn. 21(1), eq. 49 with the previous interval):
         * phi = dtheta + (1/12) dtheta_prev x dtheta. */
        orient_vec3 phi = orient_vec3_add(th, orient_vec3_scale(orient_vec3_cross(e->prev_dtheta, th), ORIENT_R(1.0) / 12));
        e->g = orient_quat_normalize(orient_quat_mul(e->g, orient_quat_exp(phi)));
        break;
    }
    case ORIENT_INTEGRATOR_EXP:
    default:
        e->g = orient_quat_integrate(e->g, w, dt);
        break;
    }
    e->prev_dtheta = th;
}

/*
 * In-motion gyro bias estimation from the inclination corrections (VQF's idea, Laidig & Seel 2023, section 3.3:
 * a 3-state Kalman filter; its vertical pseudo-measurement here only shapes the covariance). A bias error d
 * drifts the 6D frame at R d (R: body -> earth); the correction that the accelerometer keeps applying is that
 * drift seen through the same low-pass as the accelerometer: c/T = -LP(R (b - b_est)). So y = -c/T + LP(R b_est)
 * = LP(R) b, a linear measurement of b in its horizontal (x, y) rows. Run every bias_decim samples on the summed
 * corrections (the low-pass spans seconds; this keeps the cost per sample low).
 * Scale-factor and cross-axis errors drift the frame the same way: with the rate used w = u + M u, an error dM of
 * the correction matrix drifts it at -R dM u, so the same innovation also measures M through the regressor
 * LP(R (x) u) (the low-passed products R_ia u_b) - a normalized LMS step (Haykin, "Adaptive Filter Theory", ch. 6)
 * with its own time constant tau_scale. Without rotation the regressor vanishes and M stays where it is.
 */
static void motion_bias_update(orient_ahrs *e, orient_quat c, orient_real dt)
{
    const orient_ahrs_settings *s = &e->s;
    e->bm_c[0] += 2 * c.x;
    e->bm_c[1] += 2 * c.y;
    e->bm_dt += dt;
    if (++e->bm_count < s->bias_decim) {
        return;
    }
    orient_real T = e->bm_dt, cx = e->bm_c[0], cy = e->bm_c[1];
    e->bm_count = 0;
    e->bm_dt = 0;
    e->bm_c[0] = e->bm_c[1] = 0;
    if (!(T > ORIENT_R(0.0))) {
        return;
    }
    orient_quat q = orient_quat_mul(e->a, e->g);
    orient_real r[28]; /* rows x and y of R, then R b_est (x, y); scale loop: R (x) w (2 x 9), R M w (x, y) */
    orient_real xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    r[0] = 1 - 2 * (yy + zz);
    r[1] = 2 * (q.x * q.y - q.w * q.z);
    r[2] = 2 * (q.x * q.z + q.w * q.y);
    r[3] = 2 * (q.x * q.y + q.w * q.z);
    r[4] = 1 - 2 * (xx + zz);
    r[5] = 2 * (q.y * q.z - q.w * q.x);
    orient_vec3 b = e->bias;
    r[6] = r[0] * b.x + r[1] * b.y + r[2] * b.z;
    r[7] = r[3] * b.x + r[4] * b.y + r[5] * b.z;
    int nr = 8;
    if (s->tau_scale > ORIENT_R(0.0)) {
        /* the latest corrected rate stands for the interval (the low-pass spans seconds, the interval ~10 ms) */
        const orient_real wv[3] = {e->last_w.x, e->last_w.y, e->last_w.z};
        for (int j = 0; j < 2; j++) {
            orient_real rm = 0;
            for (int i = 0; i < 3; i++) {
                for (int l = 0; l < 3; l++) {
                    orient_real v = r[3 * j + i] * wv[l];
                    r[8 + 9 * j + 3 * i + l] = v;
                    rm += v * e->gm[3 * i + l];
                }
            }
            r[26 + j] = rm;
        }
        nr = 28;
    }
    orient_real k = gain(T, s->tau_acc);
    if (!e->bm_init) {
        for (int i = 0; i < 28; i++) {
            e->bm_lp1[i] = e->bm_lp[i] = i < nr ? r[i] : ORIENT_R(0.0);
        }
        e->bm_init = true;
    }
    for (int i = 0; i < nr; i++) { /* the accelerometer's cascade, so that both sides see the same lag */
        e->bm_lp1[i] += k * (r[i] - e->bm_lp1[i]);
        e->bm_lp[i] += k * (e->bm_lp1[i] - e->bm_lp[i]);
    }
    /* Kalman prediction: the bias is a random walk that raises the variance by sigma_motion^2 per forgetting time
     * (VQF's choice), up to the prior */
    orient_real sm2 = s->bias_sigma_motion * s->bias_sigma_motion, p0 = s->bias_sigma_init * s->bias_sigma_init;
    orient_real tf = s->tau_bias_motion;
    orient_real *P = e->bias_p; /* packed: 00 01 02 11 12 22 */
    orient_real v = sm2 * T / tf;
    P[0] += P[0] < p0 ? v : ORIENT_R(0.0);
    P[3] += P[3] < p0 ? v : ORIENT_R(0.0);
    P[5] += P[5] < p0 ? v : ORIENT_R(0.0);
    if (e->rest) {
        return; /* the rest estimator is better while still */
    }
    const orient_real *L = e->bm_lp;
    orient_real lim = s->bias_clip;
    orient_real ex = -cx / T + L[6] - (L[0] * b.x + L[1] * b.y + L[2] * b.z);
    orient_real ey = -cy / T + L[7] - (L[3] * b.x + L[4] * b.y + L[5] * b.z);
    if (nr == 28) { /* remove what the current M explains: - LP(R M w) + LP(R (x) w) M */
        orient_real sx = 0, sy = 0;
        for (int i = 0; i < 9; i++) {
            sx += L[8 + i] * e->gm[i];
            sy += L[17 + i] * e->gm[i];
        }
        ex += sx - L[26];
        ey += sy - L[27];
    }
    ex = clampr(ex, lim);
    ey = clampr(ey, lim);
    /* measurement noise raised while the disagreement is large and erratic (translation: the corrections follow
     * the low-passed linear acceleration, not the gyro). Its base value makes the settled variance sigma_motion^2
     * and the settled gain T / tau_bias_motion (VQF's construction, Laidig & Seel 2023 section 3.3). */
    orient_real e2 = (ex * ex + ey * ey) / 2;
    e->bm_var += gain(T, s->tau_bias_var) * (e2 - e->bm_var);
    orient_real n0 = s->bias_motion_noise * s->bias_motion_noise;
    orient_real w = (sm2 * tf / T + sm2) * (ORIENT_R(1.0) + e->bm_var / n0);
    /* K = P H^T (H P H^T + W)^-1 with H the two low-passed rows of R (2 x 3) */
    const orient_real *h0 = &L[0], *h1 = &L[3];
    const orient_real ph0[3] = {P[0] * h0[0] + P[1] * h0[1] + P[2] * h0[2], P[1] * h0[0] + P[3] * h0[1] + P[4] * h0[2],
                                P[2] * h0[0] + P[4] * h0[1] + P[5] * h0[2]};
    const orient_real ph1[3] = {P[0] * h1[0] + P[1] * h1[1] + P[2] * h1[2], P[1] * h1[0] + P[3] * h1[1] + P[4] * h1[2],
                                P[2] * h1[0] + P[4] * h1[1] + P[5] * h1[2]};
    orient_real s00 = h0[0] * ph0[0] + h0[1] * ph0[1] + h0[2] * ph0[2];
    orient_real s01 = h0[0] * ph1[0] + h0[1] * ph1[1] + h0[2] * ph1[2];
    orient_real s11 = h1[0] * ph1[0] + h1[1] * ph1[1] + h1[2] * ph1[2];
    orient_real vh = (s00 + s11) / 2; /* what the bias uncertainty adds to the innovation (for the scale loop) */
    s00 += w;
    s11 += w;
    orient_real det = s00 * s11 - s01 * s01;
    if (!(det > ORIENT_R(0.0))) {
        return;
    }
    orient_real i00 = s11 / det, i01 = -s01 / det, i11 = s00 / det;
    orient_real k0[3], k1[3];
    for (int i = 0; i < 3; i++) {
        k0[i] = ph0[i] * i00 + ph1[i] * i01;
        k1[i] = ph0[i] * i01 + ph1[i] * i11;
    }
    e->bias.x = clampr(b.x + k0[0] * ex + k1[0] * ey, lim);
    e->bias.y = clampr(b.y + k0[1] * ex + k1[1] * ey, lim);
    e->bias.z = clampr(b.z + k0[2] * ex + k1[2] * ey, lim);
    /* P -= K H P = K0 (P h0)^T + K1 (P h1)^T (symmetric) */
    P[0] -= k0[0] * ph0[0] + k1[0] * ph1[0];
    P[1] -= k0[0] * ph0[1] + k1[0] * ph1[1];
    P[2] -= k0[0] * ph0[2] + k1[0] * ph1[2];
    P[3] -= k0[1] * ph0[1] + k1[1] * ph1[1];
    P[4] -= k0[1] * ph0[2] + k1[1] * ph1[2];
    P[5] -= k0[2] * ph0[2] + k1[2] * ph1[2];
    /* rounding must never leave a negative variance (it would turn the rest filter's gain negative) */
    P[0] = P[0] > ORIENT_R(0.0) ? P[0] : ORIENT_R(0.0);
    P[3] = P[3] > ORIENT_R(0.0) ? P[3] : ORIENT_R(0.0);
    P[5] = P[5] > ORIENT_R(0.0) ? P[5] : ORIENT_R(0.0);
    if (s->bias_vertical_factor > ORIENT_R(0.0)) {
        /* the world-vertical component of the bias is seen only through tilts of the body, where non-gravity
         * accelerations leak in most: a pseudo-measurement "unchanged" with variance w / factor keeps its gain
         * down (VQF's vertical forgetting, in covariance form): P -= P h2 h2^T P / (h2^T P h2 + w / factor),
         * h2 the vertical row of R (not low-passed: it only shapes the covariance) */
        const orient_real h2[3] = {2 * (q.x * q.z - q.w * q.y), 2 * (q.y * q.z + q.w * q.x), 1 - 2 * (xx + yy)};
        const orient_real ph2[3] = {P[0] * h2[0] + P[1] * h2[1] + P[2] * h2[2],
                                    P[1] * h2[0] + P[3] * h2[1] + P[4] * h2[2],
                                    P[2] * h2[0] + P[4] * h2[1] + P[5] * h2[2]};
        orient_real s2 = h2[0] * ph2[0] + h2[1] * ph2[1] + h2[2] * ph2[2] + w / s->bias_vertical_factor;
        if (s2 > ORIENT_R(0.0)) {
            orient_real is2 = ORIENT_R(1.0) / s2;
            P[0] -= ph2[0] * ph2[0] * is2;
            P[1] -= ph2[0] * ph2[1] * is2;
            P[2] -= ph2[0] * ph2[2] * is2;
            P[3] -= ph2[1] * ph2[1] * is2;
            P[4] -= ph2[1] * ph2[2] * is2;
            P[5] -= ph2[2] * ph2[2] * is2;
        }
    }
    if (nr == 28) {
        orient_real pw = 0; /* power of one row's regressor: |R_j|^2 |w|^2 = |w|^2 (averaged over the two rows) */
        for (int i = 8; i < 26; i++) {
            pw += L[i] * L[i];
        }
        pw /= 2;
        /* ... and held back while the bias itself is still poorly known (a bias error would be taken for a scale
         * error): weighted by sigma_motion^2 / (sigma_motion^2 + vh), 1/2 once the bias has settled */
        orient_real ms = T / s->tau_scale * n0 / (n0 + e->bm_var) / (pw + s->scale_min_rate * s->scale_min_rate) *
                         sm2 / (sm2 + vh);
        for (int i = 0; i < 9; i++) {
            e->gm[i] = clampr(e->gm[i] - ms * (L[8 + i] * ex + L[17 + i] * ey), i % 4 ? s->cross_clip : s->scale_clip);
        }
    }
}

static void acc_update(orient_ahrs *e, orient_vec3 acc, orient_real dt)
{
    const orient_ahrs_settings *s = &e->s;
    orient_real n = orient_vec3_norm(acc);
    if (!(n > ORIENT_R(0.0)) || (e->acc_n > 0 && orient_fabs(n - s->gravity) > s->acc_reject)) {
        e->flags |= ORIENT_AHRS_ACC_REJECTED;
        return;
    }
    /* low-pass in frame I; 1/n gain until tau_acc worth of samples have been averaged (fast start) */
    orient_vec3 ai = orient_quat_rotate(e->g, acc);
    /* At rest a body-fixed accelerometer offset tilts the average by itself, while in motion frame I turns it
     * around and the average cancels it; the gyro at rest (bias from the rest estimator) hardly drifts. So at rest
     * the tilt found in motion is kept longer (velocity is zero at rest, so switching the time constant there does
     * not spoil the cancellation of translation). BROAD 6D mean, with tau_bias_motion 4: 0.522 -> 0.520 deg (also
     * with the output shifted over the dataset's lag: 0.389 -> 0.384); a shorter time constant at rest is worse. */
    orient_real tau = e->rest && s->tau_acc_rest > s->tau_acc ? s->tau_acc_rest : s->tau_acc;
    orient_real k = gain(dt, tau);
    e->acc_n += ORIENT_R(1.0);
    bool warm = k >= ORIENT_R(1.0) / e->acc_n;
    if (!warm) {
        k = ORIENT_R(1.0) / e->acc_n;
    } else {
        e->acc_n = ORIENT_R(1.0) / k; /* cap: the warm-up is over */
    }
    /* two cascaded first-order stages (critically damped second order): a single stage passes v/tau of the
     * velocity change straight through, the cascade's impulse response starts at zero so translation cancels */
    e->acc_lp1 = orient_vec3_add(e->acc_lp1, orient_vec3_scale(orient_vec3_sub(ai, e->acc_lp1), k));
    e->acc_lp = orient_vec3_add(e->acc_lp, orient_vec3_scale(orient_vec3_sub(e->acc_lp1, e->acc_lp), k));

    /* rotate a so that the filtered gravity points up: shortest rotation v -> (0, 0, 1) */
    orient_vec3 v = orient_vec3_normalize(orient_quat_rotate(e->a, e->acc_lp));
    orient_quat c;
    orient_real cw2 = (v.z + ORIENT_R(1.0)) / 2;
    if (cw2 > ORIENT_EPSILON) {
        orient_real cw = orient_sqrt(cw2);
        orient_real f = ORIENT_R(0.5) / cw;
        c = orient_quat_make(cw, v.y * f, -v.x * f, 0);
    } else {
        c = orient_quat_make(0, 1, 0, 0); /* upside down: any horizontal axis */
    }
    e->a = orient_quat_normalize(orient_quat_mul(c, e->a));

    if (s->tau_bias_motion > ORIENT_R(0.0) && warm) {
        motion_bias_update(e, c, dt);
    }
    /* inclination variance: the filtered direction's noise plus what the gyro adds meanwhile */
    e->var_incl += k * (s->acc_dir_noise * s->acc_dir_noise - e->var_incl);
    if (!e->initialized && e->mode == ORIENT_MODE_6D) {
        e->initialized = true;
    }
}

static void quat_to_mat(orient_quat q, orient_real m[9])
{
    orient_real xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z, xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    orient_real wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    m[0] = 1 - 2 * (yy + zz); m[1] = 2 * (xy - wz); m[2] = 2 * (xz + wy);
    m[3] = 2 * (xy + wz); m[4] = 1 - 2 * (xx + zz); m[5] = 2 * (yz - wx);
    m[6] = 2 * (xz - wy); m[7] = 2 * (yz + wx); m[8] = 1 - 2 * (xx + yy);
}

/*
 * Online hard-iron estimation aided by the gyroscope. With m = R^T m_w + b (b fixed in the body) and g the
 * gyro-only rotation into the almost-inertial frame I, p = g m = c + R_g b with c constant, so two samples give
 * p2 - p1 = (R2 - R1) b: three linear equations in b that need no knowledge of heading, and in which any
 * homogeneous field (even a disturbed one that stays put) cancels. The normal equations are accumulated with
 * exponential forgetting, one pair every hi_pair_t, and solved when the rotation has excited all axes.
 * (Same principle as Troni & Whitcomb 2019, "Field sensor bias calibration with angular-rate sensors",
 * doi:10.1109/TCST.2018.2810811, in a windowed least-squares form.)
 */
static void hard_iron_update(orient_ahrs *e, orient_vec3 mag, double t)
{
    const orient_ahrs_settings *s = &e->s;
    orient_vec3 p = orient_quat_rotate(e->g, mag);
    /* u: what a delay of the magnetometer against the gyro adds to p per second of delay; m(t - tau) ~
     * m + tau w x m, so the delay joins b as a fourth unknown and cannot masquerade as a hard iron */
    orient_vec3 u = orient_quat_rotate(e->g, orient_vec3_cross(e->last_w, mag));
    if (!e->hi_have_ref) {
        e->hi_ref_p = p;
        e->hi_ref_u = u;
        e->hi_ref_g = e->g;
        e->hi_ref_t = t;
        e->hi_have_ref = true;
        return;
    }
    orient_real span = (orient_real)(t - e->hi_ref_t);
    if (span < s->hi_pair_t) {
        return;
    }
    orient_real r1[9], d[9];
    quat_to_mat(e->hi_ref_g, r1);
    quat_to_mat(e->g, d);
    for (int i = 0; i < 9; i++) {
        d[i] -= r1[i];
    }
    orient_vec3 dp = orient_vec3_sub(p, e->hi_ref_p), du = orient_vec3_sub(u, e->hi_ref_u);
    e->hi_ref_p = p;
    e->hi_ref_u = u;
    e->hi_ref_g = e->g;
    e->hi_ref_t = t;
    if (span > ORIENT_R(4.0) * s->hi_pair_t) {
        return; /* too long apart (gap, missing magnetometer): frame I may have drifted */
    }
    orient_real lam = ORIENT_R(1.0) - gain(span, s->tau_hi);
    /* unknowns x = (delay, bx, by, bz); row j of the model: dp_j = du_j delay + D_j b */
    const orient_real dpv[3] = {dp.x, dp.y, dp.z}, duv[3] = {du.x, du.y, du.z};
    orient_real *A = e->hi_A; /* packed symmetric 4x4, row-major upper triangle: 00 01 02 03 11 12 13 22 23 33 */
    orient_real *y = e->hi_y;
    for (int i = 0; i < 10; i++) {
        A[i] *= lam;
    }
    for (int i = 0; i < 4; i++) {
        y[i] *= lam;
    }
    for (int j = 0; j < 3; j++) {
        const orient_real r[4] = {duv[j], d[3 * j], d[3 * j + 1], d[3 * j + 2]};
        int k = 0;
        for (int m = 0; m < 4; m++) {
            for (int n = m; n < 4; n++) {
                A[k++] += r[m] * r[n];
            }
            y[m] += r[m] * dpv[j];
        }
    }
    /* Cholesky solve; each b pivot must show enough rotation about every axis (excitation) */
    orient_real L[4][4], z[4];
    int k = 0;
    for (int m = 0; m < 4; m++) {
        for (int n = m; n < 4; n++) {
            L[n][m] = A[k++];
        }
    }
    for (int m = 0; m < 4; m++) {
        for (int q = 0; q < m; q++) {
            L[m][m] -= L[m][q] * L[m][q];
        }
        if (!(L[m][m] > (m == 0 ? ORIENT_EPSILON : s->hi_min_info))) {
            return;
        }
        L[m][m] = orient_sqrt(L[m][m]);
        for (int n = m + 1; n < 4; n++) {
            for (int q = 0; q < m; q++) {
                L[n][m] -= L[n][q] * L[m][q];
            }
            L[n][m] /= L[m][m];
        }
    }
    for (int m = 0; m < 4; m++) {
        z[m] = y[m];
        for (int q = 0; q < m; q++) {
            z[m] -= L[m][q] * z[q];
        }
        z[m] /= L[m][m];
    }
    for (int m = 3; m >= 0; m--) {
        for (int q = m + 1; q < 4; q++) {
            z[m] -= L[q][m] * z[q];
        }
        z[m] /= L[m][m];
    }
    orient_vec3 bb = orient_vec3_make(z[1], z[2], z[3]);
    orient_real nb = orient_vec3_norm(bb);
    if (nb <= s->hi_max) {
        orient_vec3 applied = nb >= s->hi_min ? bb : orient_vec3_make(0, 0, 0);
        if (orient_vec3_norm(orient_vec3_sub(applied, e->hi)) > s->hi_min) {
            /* the corrected field's norm and dip change: learn the reference again (from the next stable field) */
            e->mag_have_ref = false;
            e->mag_cand_t = 0;
            e->mag_cand_norm = -1;
            /* and the heading, which was referenced to the uncorrected field: average it afresh (fast start)
             * when the change is large enough to have turned it by degrees */
            if (orient_vec3_norm(orient_vec3_sub(applied, e->hi)) > s->hi_restart) {
                e->mag_n = 0;
                e->mag_warm_done = false;
            }
        }
        e->hi = applied;
        e->hi_delay = z[0];
    }
}

static void mag_update(orient_ahrs *e, orient_vec3 mag, double t, orient_real dt_gyr)
{
    const orient_ahrs_settings *s = &e->s;
    if (e->mag_n > 0 && t - e->mag_t_last < (double)s->mag_period) {
        /* decimated: the heading filter (tau_mag of tens of seconds) gains nothing from more samples */
        if (e->mag_dist) {
            e->flags |= ORIENT_AHRS_MAG_REJECTED;
        }
        return;
    }
    orient_real dt = e->mag_n > 0 ? (orient_real)(t - e->mag_t_last) : dt_gyr;
    if (dt > (orient_real)s->max_gap || !(dt > 0)) {
        dt = dt_gyr;
    }
    e->mag_t_last = t;
    if (s->tau_hi > ORIENT_R(0.0)) {
        hard_iron_update(e, mag, t);
        /* undo the estimated delay (m(t) = m_meas - delay w x m) where it is plausible, then the hard iron */
        orient_real dl = e->hi_delay;
        if (s->mag_delay_comp && dl > ORIENT_R(0.0) && dl < ORIENT_R(0.05)) {
            mag = orient_vec3_add(mag, orient_vec3_scale(orient_vec3_cross(e->last_w, mag), dl));
        }
        mag = orient_vec3_sub(mag, e->hi);
    }
    orient_quat q6 = orient_quat_mul(e->a, e->g);
    orient_vec3 me = orient_quat_rotate(q6, mag);
    orient_real norm = orient_vec3_norm(me);
    if (!(norm > ORIENT_R(0.0))) {
        e->flags |= ORIENT_AHRS_MAG_REJECTED;
        return;
    }
    orient_real dip = me.z / norm; /* sine of the (upward) dip angle */

    /* disturbance detection: norm and dip against a slowly adapted reference (VQF section 3.4) */
    orient_real kref = gain(dt, s->tau_mag_ref);
    if (e->mag_have_ref && orient_fabs(norm - e->mag_ref_norm) < s->mag_norm_th * e->mag_ref_norm &&
        orient_fabs(dip - e->mag_ref_dip) < s->mag_dip_th) {
        e->mag_undisturbed_t += dt;
        if (e->mag_undisturbed_t >= s->mag_min_undisturbed_t) {
            e->mag_dist = false;
            e->mag_ref_norm += kref * (norm - e->mag_ref_norm);
            e->mag_ref_dip += kref * (dip - e->mag_ref_dip);
        }
    } else {
        e->mag_undisturbed_t = 0;
        e->mag_dist = true;
    }
    /* a new homogeneous field, stable for a while during rotation, becomes the reference */
    if (orient_fabs(norm - e->mag_cand_norm) < s->mag_norm_th * e->mag_cand_norm &&
        orient_fabs(dip - e->mag_cand_dip) < s->mag_dip_th) {
        /* a new field must be seen while turning (so that it is not a local disturbance merely held still);
         * the very first one is also accepted at rest, or a resting sensor would never get a reference */
        if (!e->mag_have_ref || orient_vec3_norm(e->rest_gyr_lp) >= s->mag_new_min_gyr) {
            e->mag_cand_t += dt;
        }
        e->mag_cand_norm += kref * (norm - e->mag_cand_norm);
        e->mag_cand_dip += kref * (dip - e->mag_cand_dip);
        if (e->mag_dist && (e->mag_cand_t >= s->mag_new_t || (!e->mag_have_ref && e->mag_cand_t >= s->mag_new_first_t))) {
            e->mag_ref_norm = e->mag_cand_norm;
            e->mag_ref_dip = e->mag_cand_dip;
            e->mag_have_ref = true;
            e->mag_dist = false;
            e->mag_undisturbed_t = s->mag_min_undisturbed_t;
        }
    } else {
        e->mag_cand_t = 0;
        e->mag_cand_norm = norm;
        e->mag_cand_dip = dip;
    }

    /* heading disagreement in the current 9D frame: the horizontal field should point to +y */
    orient_vec3 m9 = orient_quat_rotate(e->h, me);
    orient_real err = orient_atan2(m9.x, m9.y);
    orient_real k = gain(dt, s->tau_mag);
    if (e->mag_dist) {
        if (e->mag_reject_t <= s->mag_max_reject_t) {
            e->mag_reject_t += dt;
            k = 0;
        } else {
            k /= s->mag_reject_factor;
        }
    } else {
        e->mag_reject_t -= s->mag_reject_factor * dt;
        if (e->mag_reject_t < 0) {
            e->mag_reject_t = 0;
        }
    }
    /* fast start: average the first tau_mag worth of headings (1/n gain), disturbed or not while there is no
     * reference field yet (nothing better to go by); once there is one, a disturbed sample is left out of the
     * average too (a magnet brought near in the first tau_mag seconds turned the heading by degrees) */
    bool skip_warm = !e->mag_warm_done && e->mag_dist && e->mag_have_ref && e->mag_n > 0;
    if (e->mag_n < ORIENT_R(1e6) && !skip_warm) {
        e->mag_n += ORIENT_R(1.0);
    }
    if (!e->mag_warm_done && !skip_warm) {
        orient_real kn = gain(dt, s->tau_mag);
        if (ORIENT_R(1.0) / e->mag_n > kn) {
            if (k < ORIENT_R(1.0) / e->mag_n) {
                k = ORIENT_R(1.0) / e->mag_n;
            }
        } else {
            e->mag_warm_done = true;
        }
    }
    if (k > ORIENT_R(0.0)) {
        orient_real ang = k * err;
        orient_quat rz;
        if (orient_fabs(ang) < ORIENT_R(0.1)) {
            rz = orient_quat_make(1, 0, 0, ang / 2); /* normalized below; angle error ang^3/24 */
        } else {
            rz = orient_quat_make(orient_cos(ang / 2), 0, 0, orient_sin(ang / 2));
        }
        e->h = orient_quat_normalize(orient_quat_mul(rz, e->h));
        if (s->tau_bias_mag > ORIENT_R(0.0) && e->mag_warm_done) {
            bias_feedback(e, orient_quat_mul(e->h, q6), orient_vec3_make(0, 0, ang), dt, s->tau_bias_mag);
        }
        e->var_head += k * (s->mag_dir_noise * s->mag_dir_noise - e->var_head);
    }
    if (e->mag_dist) {
        e->flags |= ORIENT_AHRS_MAG_REJECTED;
    }
    if (!e->initialized && e->acc_n > 0) {
        e->initialized = true;
    }
}

uint32_t orient_ahrs_update(orient_ahrs *ahrs, double t, orient_vec3 gyr, const orient_vec3 *acc,
                            const orient_vec3 *mag)
{
    orient_ahrs *e = ahrs;
    const orient_ahrs_settings *s = &e->s;
    if (!isfinite(t) || !finite3(&gyr) || (acc && !finite3(acc)) || (mag && !finite3(mag)) ||
        (e->have_t && !(t > e->t_last))) {
        /* ignored entirely: the state is untouched */
        return (e->flags & ~(uint32_t)(ORIENT_AHRS_GAP)) | ORIENT_AHRS_BAD_INPUT;
    }
    e->flags = 0;
    orient_real dt = 0;
    bool gap = false;
    if (e->have_t) {
        double ddt = t - e->t_last;
        if (ddt > s->max_gap) {
            gap = true;
            e->flags |= ORIENT_AHRS_GAP;
            e->prev_dtheta = orient_vec3_make(0, 0, 0);
            /* what the gyro would have added meanwhile is unknown: widen the uncertainty by a bias-clip drift */
            orient_real drift = s->bias_clip * (orient_real)ddt;
            e->var_incl += drift * drift;
            e->var_head += drift * drift;
            dt = (orient_real)s->max_gap; /* filters treat the gap as one long step */
        } else {
            dt = (orient_real)ddt;
        }
    }
    e->t_last = t;
    bool first = !e->have_t;
    e->have_t = true;

    e->last_w = corrected_rate(e, gyr);
    if (e->mode == ORIENT_MODE_GYRO) {
        if (!first && !gap) {
            integrate(e, e->last_w, dt);
        }
        if (!e->initialized) {
            e->initialized = true; /* identity, or what set_quat gave */
        }
        e->flags |= ORIENT_AHRS_INITIALIZED;
        return e->flags;
    }

    if (!first) {
        rest_update(e, gyr, acc, dt);
        if (!gap) {
            integrate(e, e->last_w, dt);
            orient_real q = s->gyr_noise * s->gyr_noise * dt + bias_var_mean(e) * dt * dt;
            e->var_incl += q;
            e->var_head += q;
        }
    } else {
        rest_update(e, gyr, acc, 0);
    }
    orient_real dt_eff = first ? ORIENT_R(0.0) : dt;
    if (acc) {
        acc_update(e, *acc, dt_eff);
    }
    if (mag && e->mode == ORIENT_MODE_9D) {
        mag_update(e, *mag, t, dt_eff);
    }
    if (e->mode == ORIENT_MODE_9D && e->mag_n > 0) {
        e->flags |= ORIENT_AHRS_MAG_USED; /* the heading has been referenced to the magnetometer */
    }
    if (e->rest) {
        e->flags |= ORIENT_AHRS_REST;
    }
    if (e->initialized) {
        e->flags |= ORIENT_AHRS_INITIALIZED;
    }
    return e->flags;
}

orient_quat orient_ahrs_quat(const orient_ahrs *ahrs)
{
    orient_quat q = orient_quat_mul(ahrs->a, ahrs->g);
    if (ahrs->mode == ORIENT_MODE_9D) {
        q = orient_quat_mul(ahrs->h, q);
    }
    if (ahrs->s.latency > ORIENT_R(0.0)) {
        /* predict the output over the sensor's delay with the latest rate (the state itself is not changed) */
        q = orient_quat_mul(q, orient_quat_exp(orient_vec3_scale(ahrs->last_w, ahrs->s.latency)));
    }
    return orient_quat_normalize(q);
}

orient_vec3 orient_ahrs_bias(const orient_ahrs *ahrs)
{
    return ahrs->bias;
}

void orient_ahrs_gyro_correction(const orient_ahrs *ahrs, orient_real m[9])
{
    for (int i = 0; i < 9; i++) {
        m[i] = ahrs->gm[i];
    }
}

void orient_ahrs_uncertainty(const orient_ahrs *ahrs, orient_real *incl_std, orient_real *heading_std)
{
    if (incl_std) {
        *incl_std = orient_sqrt(ahrs->var_incl);
    }
    if (heading_std) {
        /* without a magnetometer the heading is only relative to the start; report what has accumulated */
        orient_real v = ahrs->var_head;
        *heading_std = orient_sqrt(v > ORIENT_PI * ORIENT_PI ? ORIENT_PI * ORIENT_PI : v);
    }
}

uint32_t orient_ahrs_flags(const orient_ahrs *ahrs)
{
    return ahrs->flags;
}
