/* SPDX-License-Identifier: MIT */
/*
 * ahrs.c - the Orient attitude estimator: public API, the per-sample sequence and the outputs. The parts live in
 * ahrs_strapdown.c, ahrs_rest.c, ahrs_incl.c, ahrs_bias.c, ahrs_heading.c and ahrs_hardiron.c (ahrs_internal.h).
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

#include "ahrs_internal.h"
#include "orient/quat.h"
#include "orient/vec3.h"

/*
 * Defaults: one set for all sensors, rates and trials. The time constants were tuned on the BROAD benchmark
 * (bench/bench_broad.py) with all twelve trials together (coordinate search on the mean scores); latency stays 0
 * because it is a property of a sensor, not of the filter. The sensor figures are those of typical MEMS consumer
 * IMUs (gyro noise density ~0.01 deg/s/sqrt(Hz); the BMI160 datasheet gives 0.007). The model's fixed constants
 * (former settings) are in ahrs_internal.h.
 */
const orient_ahrs_settings orient_ahrs_default_settings = {
    .integrator = ORIENT_INTEGRATOR_EXP,
    .tau_acc = ORIENT_R(2.5),
    .tau_scale = ORIENT_R(0.4),
    .tau_hi = ORIENT_R(200.0),
    .mag_delay_comp = false,
    .latency = ORIENT_R(0.0),
    .gyr_max = ORIENT_R(139.6), /* 8000 deg/s: twice the range of a 4000 deg/s part */
    .gyr_noise = ORIENT_R(0.00017), /* 0.01 deg/s/sqrt(Hz) */
    .bias_sigma_init = ORIENT_R(0.01),      /* 0.57 deg/s */
    .bias_sigma_motion = ORIENT_R(0.0002), /* 0.011 deg/s */
    .scale_clip = ORIENT_R(0.03),
    .cross_clip = ORIENT_R(0.02),
    .acc_dir_noise = ORIENT_R(0.005),
    .mag_noise = ORIENT_R(0.01),
    .mag_floor = ORIENT_R(0.05),
    .mag_corr_t = ORIENT_R(1.0),
};

static void reset_orientation(orient_ahrs *e)
{
    ahrs_strapdown_reset(e);
    ahrs_incl_reset(e);
    ahrs_heading_reset(e);
    ahrs_bias_reset_motion(e);
    e->initialized = false;
}

void orient_ahrs_init(orient_ahrs *ahrs, const orient_ahrs_settings *settings, orient_mode mode)
{
    orient_ahrs *e = ahrs;
    e->s = settings ? *settings : orient_ahrs_default_settings;
    e->mode = (int)mode;
    e->flags = 0;
    e->t_last = 0.0;
    e->have_t = false;
    e->dt_nom = 0;
    e->gap_th = AHRS_MAX_GAP;
    e->sd.last_w = orient_vec3_make(0, 0, 0);
    ahrs_bias_init(e);
    ahrs_rest_init(e);
    ahrs_heading_init(e);
    ahrs_hardiron_init(e);
    reset_orientation(e);
}

void orient_ahrs_reset(orient_ahrs *ahrs)
{
    reset_orientation(ahrs);
}

void orient_ahrs_set_quat(orient_ahrs *ahrs, orient_quat q)
{
    ahrs->sd.g = orient_quat_normalize(q);
    ahrs->incl.a = orient_quat_identity();
    ahrs->head.h = orient_quat_identity();
    ahrs->initialized = true;
    ahrs->incl.n = 0; /* the acc filter state (frame I) no longer matches g */
    ahrs_heading_restart(ahrs);
}

void orient_ahrs_zero_heading(orient_ahrs *ahrs)
{
    /* Heading of the body x axis in the world: psi = atan2(R21, R11); rotate the world by -psi about z. */
    orient_quat q = orient_ahrs_quat(ahrs);
    orient_vec3 xw = orient_quat_rotate(q, orient_vec3_make(1, 0, 0));
    orient_real psi = orient_atan2(xw.y, xw.x);
    orient_quat rz = orient_quat_make(orient_cos(-psi / 2), 0, 0, orient_sin(-psi / 2));
    ahrs->head.h = orient_quat_normalize(orient_quat_mul(rz, ahrs->head.h));
}

void orient_ahrs_set_mode(orient_ahrs *ahrs, orient_mode mode)
{
    if ((int)mode == ORIENT_MODE_9D && ahrs->mode != ORIENT_MODE_9D) {
        ahrs_heading_restart(ahrs); /* take the heading from the next magnetometer samples quickly */
    }
    ahrs->mode = (int)mode;
}

/* Plausibility limits of the accelerometer and magnetometer, beyond any part's range (the gyro's is a setting,
 * gyr_max): a reading beyond them is a fault, flagged ORIENT_AHRS_BAD_INPUT and not used. */
#define AHRS_ACC_MAX ORIENT_R(1000.0) /* m/s^2, about 100 g */
#define AHRS_MAG_MAX ORIENT_R(10000.0) /* uT (the earth's field is 25-65 uT; magnetometers saturate below 5000) */
/* A step longer than this many nominal steps (and than AHRS_MAX_GAP) is a gap. */
#define AHRS_GAP_STEPS ORIENT_R(5.0)

static bool finite_below(const orient_vec3 *v, orient_real lim)
{
    /* false for NaN too */
    return orient_fabs(v->x) <= lim && orient_fabs(v->y) <= lim && orient_fabs(v->z) <= lim;
}

/* Track the nominal sample step (for the gap threshold): follows a faster rate within a few samples, a slower one
 * within tens (10 % per sample), so dropped samples and jitter move it little. */
static void track_step(orient_ahrs *e, orient_real dt)
{
    if (!(e->dt_nom > ORIENT_R(0.0))) {
        e->dt_nom = dt;
    } else if (dt < e->dt_nom) {
        e->dt_nom += ORIENT_R(0.5) * (dt - e->dt_nom);
    } else {
        orient_real up = e->dt_nom * ORIENT_R(1.1);
        e->dt_nom = dt < up ? dt : up;
    }
    orient_real th = AHRS_GAP_STEPS * e->dt_nom;
    orient_real floor = AHRS_MAX_GAP;
    e->gap_th = th > floor ? th : floor;
}

static void clamp_var(orient_real *v)
{
    const orient_real lim = ORIENT_PI * ORIENT_PI;
    *v = *v < lim ? *v : lim; /* also replaces NaN */
}

/* The one per-sample path of both entry points: dt is the step since the previous sample (ignored when first). */
static uint32_t step(orient_ahrs *e, bool first, orient_real dt, orient_vec3 gyr, const orient_vec3 *acc,
                     const orient_vec3 *mag)
{
    const orient_ahrs_settings *s = &e->s;
    e->flags = 0;
    /* an implausible accelerometer or magnetometer reading is left out (the rest of the sample is still used) */
    if (acc && !finite_below(acc, AHRS_ACC_MAX)) {
        acc = NULL;
        e->flags |= ORIENT_AHRS_BAD_INPUT;
    }
    if (mag && !finite_below(mag, AHRS_MAG_MAX)) {
        mag = NULL;
        e->flags |= ORIENT_AHRS_BAD_INPUT;
    }
    bool gap = false;
    if (!first) {
        if (e->dt_nom > ORIENT_R(0.0) && dt > e->gap_th) {
            gap = true;
            e->flags |= ORIENT_AHRS_GAP;
            e->sd.prev_dtheta = orient_vec3_make(0, 0, 0);
            /* what the sensor turned meanwhile is unknown: widen the uncertainty by the latest rate and a bias-clip
             * drift over the gap, and where that is more than a few degrees let the filters start afresh */
            orient_real drift = (orient_vec3_norm(e->sd.last_w) + AHRS_BIAS_CLIP) * dt;
            orient_real v = drift * drift;
            e->incl.var += v;
            e->head.var += v;
            if (drift > ORIENT_R(0.05)) {
                e->incl.n = 0;
                ahrs_bias_reset_motion(e);
                ahrs_heading_restart(e);
            }
            dt = e->gap_th; /* filters treat the gap as one long step */
        } else {
            track_step(e, dt);
        }
        e->head.since += dt;
        e->hi.since += dt;
    }

    e->sd.last_w = ahrs_strapdown_rate(e, gyr);
    if (e->mode == ORIENT_MODE_GYRO) {
        if (!first && !gap) {
            ahrs_strapdown_integrate(e, e->sd.last_w, dt);
        }
        if (!e->initialized) {
            e->initialized = true; /* identity, or what set_quat gave */
        }
        e->flags |= ORIENT_AHRS_INITIALIZED;
        return e->flags;
    }

    if (!first) {
        ahrs_rest_update(e, gyr, acc, dt);
        if (!gap) {
            ahrs_strapdown_integrate(e, e->sd.last_w, dt);
            orient_real qn = s->gyr_noise * s->gyr_noise * dt;
            orient_real q = qn + ahrs_bias_var_mean(e) * dt * dt;
            e->incl.var += q;
            /* in 9D the heading filter predicts what the bias adds (ahrs_heading.c) */
            e->head.var += e->mode == ORIENT_MODE_9D ? qn : q;
        }
    } else {
        ahrs_rest_update(e, gyr, acc, 0);
    }
    orient_real dt_eff = first ? ORIENT_R(0.0) : dt;
    if (acc) {
        ahrs_incl_update(e, *acc, dt_eff);
    }
    if (mag && e->mode == ORIENT_MODE_9D) {
        ahrs_heading_update(e, *mag, dt_eff);
    }
    clamp_var(&e->incl.var);
    clamp_var(&e->head.var);
    if (e->mode == ORIENT_MODE_9D && e->head.n > 0) {
        e->flags |= ORIENT_AHRS_MAG_USED; /* the heading has been referenced to the magnetometer */
    }
    if (e->rest.rest) {
        e->flags |= ORIENT_AHRS_REST;
    }
    if (e->initialized) {
        e->flags |= ORIENT_AHRS_INITIALIZED;
    }
    return e->flags;
}

/* A sample that cannot be used at all (time, gyro): the state is untouched, as if the sample had been dropped
 * (the next sample's step spans it). */
static uint32_t ignored(const orient_ahrs *e)
{
    return (e->flags & ~(uint32_t)(ORIENT_AHRS_GAP)) | ORIENT_AHRS_BAD_INPUT;
}

uint32_t orient_ahrs_update(orient_ahrs *ahrs, double t, orient_vec3 gyr, const orient_vec3 *acc,
                            const orient_vec3 *mag)
{
    orient_ahrs *e = ahrs;
    if (!isfinite(t) || (e->have_t && !(t > e->t_last)) || !finite_below(&gyr, e->s.gyr_max)) {
        return ignored(e);
    }
    bool first = !e->have_t;
    orient_real dt = first ? ORIENT_R(0.0) : (orient_real)(t - e->t_last);
    e->t_last = t;
    e->have_t = true;
    return step(e, first, dt, gyr, acc, mag);
}

uint32_t orient_ahrs_update_dt(orient_ahrs *ahrs, orient_real dt, orient_vec3 gyr, const orient_vec3 *acc,
                               const orient_vec3 *mag)
{
    orient_ahrs *e = ahrs;
    bool first = !e->have_t;
    if ((!first && !(dt > ORIENT_R(0.0) && dt < ORIENT_R(1e9))) || !finite_below(&gyr, e->s.gyr_max)) {
        return ignored(e);
    }
    e->have_t = true;
    return step(e, first, dt, gyr, acc, mag);
}

/* the estimate, h (x) a (x) g in 9D, a (x) g otherwise (not yet renormalized) */
static orient_quat estimate(const orient_ahrs *ahrs)
{
    if (ahrs->mode == ORIENT_MODE_9D) {
        orient_quat ha = ahrs_qmul_z(&ahrs->head.h, &ahrs->incl.a);
        return ahrs_qmul(&ha, &ahrs->sd.g);
    }
    return ahrs_qmul(&ahrs->incl.a, &ahrs->sd.g);
}

/* predict the output over the sensor's delay with the latest rate (the state itself is not changed); a function
 * of its own so that the usual path (latency 0) keeps its values in registers */
static orient_quat predicted(const orient_ahrs *ahrs)
{
    orient_quat q = orient_quat_mul(estimate(ahrs), orient_quat_exp(orient_vec3_scale(ahrs->sd.last_w, ahrs->s.latency)));
    return orient_quat_normalize(q);
}

orient_quat orient_ahrs_quat(const orient_ahrs *ahrs)
{
    if (ahrs->s.latency > ORIENT_R(0.0)) {
        return predicted(ahrs);
    }
    return ahrs_quat_renorm(estimate(ahrs));
}

orient_vec3 orient_ahrs_bias(const orient_ahrs *ahrs)
{
    return ahrs->bias.b;
}

void orient_ahrs_gyro_correction(const orient_ahrs *ahrs, orient_real m[9])
{
    for (int i = 0; i < 9; i++) {
        m[i] = ahrs->bias.gm[i];
    }
}

void orient_ahrs_uncertainty(const orient_ahrs *ahrs, orient_real *incl_std, orient_real *heading_std)
{
    const orient_real lim = ORIENT_PI * ORIENT_PI;
    if (incl_std) {
        orient_real vi = ahrs_incl_var_out(ahrs); /* ahrs_internal.h: with what the bias loop's innovations show */
        *incl_std = orient_sqrt(vi < lim ? vi : lim);
    }
    if (heading_std) {
        /* the filter's variance; in 9D also P_dd predicted to now (the filter predicts at magnetometer samples)
         * and the inclination error (as reported above, at the last field sample) seen through the dip (correlated
         * over the inclination filter's time, so not averaged away by the heading filter): of its two axes only
         * the tilt about the horizontal field's axis turns the field's vertical part into the heading (the other
         * changes the dip seen), tan^2(dip) var_incl / 2 (with all of var_incl, and without the innovations' share:
         * heading coverage 91 / 60 / 65 % on BROAD / phones / simulated; 93 / 73 / 74 % with the halving, the
         * innovations' share and the heading filter's tilt weight). Not the field's correlated floor e2 again: the
         * filter's measurement variance holds it (R = R1 mag_corr_t / dt), so P_dd already has what of it the
         * filter could not average away (adding it once more doubled it: 95 / 79 / 70 % before the halving).
         * Without a magnetometer the heading is only relative to the start: what has accumulated */
        const orient_ahrs_heading_state *hd = &ahrs->head;
        orient_real v = hd->var;
        if (ahrs->mode == ORIENT_MODE_9D && hd->n > 0) {
            orient_real t = hd->since;
            v += t * (t * hd->pvv - 2 * hd->pdv) + hd->vt / 2;
        }
        *heading_std = orient_sqrt(v < lim ? v : lim);
    }
}

uint32_t orient_ahrs_flags(const orient_ahrs *ahrs)
{
    return ahrs->flags;
}
