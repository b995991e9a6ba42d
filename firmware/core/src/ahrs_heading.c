/* SPDX-License-Identifier: MIT */
/*
 * ahrs_heading.c - heading and the world-vertical gyro bias: a Kalman filter over x = [heading correction d,
 * vertical bias correction v] (the horizontal bias stays with the inclination, ahrs_bias.c). A vertical bias
 * error v turns the heading at -v, so the heading measurements from the tilt-compensated magnetometer teach it
 * (applied to the body-frame bias along the world vertical seen in the body, r_z).
 *   predict over dt:  d' = d - dt v           P_dd += -2 dt P_dv + dt^2 P_vv,  P_dv -= dt P_vv,
 *                     P_vv += bias random walk (bias_sigma_motion^2 / AHRS_TAU_BIAS_MOTION per s), up to
 *                     bias_sigma_init^2
 *                     (and N^2 dt, the gyro's white noise, every sample in ahrs.c)
 *   measure:          y = the heading of the field's horizontal part in the current 9D frame (should be north),
 *                     variance R = (mag_noise / cos(dip))^2 + tan(dip)^2 var_incl + mag_floor^2 + (turn within
 *                     half a magnetometer interval)^2 per sample, counted as one independent measurement per
 *                     mag_corr_t (the errors of a real field are correlated over that long: the filter must not
 *                     average them down as white noise)
 * Disturbances are found from innovation statistics instead of fixed thresholds: the field's norm and dip are
 * compared with a reference that carries its own variance, against the clean field's scatter learned from the
 * samples that pass (so a sensor on a running body, whose dip scatters with its tilt errors, is not judged
 * disturbed all the time); a failing field is down-weighted by what its deviation implies for the heading. The
 * heading innovation has a chi-square gate on its predicted variance (an inconsistent one is down-weighted to the
 * gate). A field that fails for long while it stays homogeneous (stable during rotation) becomes the new
 * reference, and a heading innovation that stays inconsistent while the field passes widens P_dd until it is
 * accepted (a new homogeneous field, indoors vs outdoors), both without a human.
 */
#include "ahrs_internal.h"
#include "orient/quat.h"
#include "orient/vec3.h"

/* Fixed model constants (physics or statistics, not fitted to a dataset). */
#define GATE2 ORIENT_R(9.0)        /* chi-square gate: 3 sigma */
#define FIELD_SIGMA ORIENT_R(0.015) /* relative; norm and sin(dip) variation of a clean field (noise and the
                                     * field's own inhomogeneity over a room) */
#define REF_VAR0 ORIENT_R(0.09)    /* relative^2; variance of a reference taken from a single sample */
#define P_DD0 ORIENT_R(9.87)       /* rad^2: heading unknown (pi^2) */
#define LLR_GATE ORIENT_R(5.91)    /* ln(370): a sequential test's false alarm rate 0.27 % (3 sigma) */

void ahrs_heading_init(orient_ahrs *e)
{
    orient_ahrs_heading_state *hd = &e->head;
    hd->ref_norm = 0;
    hd->ref_dip = 0;
    hd->ref_var = REF_VAR0;
    hd->cand_norm = -1;
    hd->cand_dip = 0;
    hd->cand_t = 0;
    hd->incons_t = 0;
    hd->e2 = 0;
    hd->em = 0;
    hd->llr = 0;
    hd->vt = 0;
    hd->res = hd->jump = hd->jump_t = hd->ds2 = hd->dist_t = 0;
    hd->sn2 = hd->sd2 = FIELD_SIGMA * FIELD_SIGMA;
    hd->dist = true;
    hd->have_ref = false;
    hd->since = 0;
    ahrs_heading_reset(e);
}

void ahrs_heading_reset(orient_ahrs *e)
{
    orient_ahrs_heading_state *hd = &e->head;
    hd->h = orient_quat_identity();
    ahrs_heading_restart(e);
}

void ahrs_heading_forget_ref(orient_ahrs *e, orient_real change)
{
    orient_ahrs_heading_state *hd = &e->head;
    if (hd->have_ref && hd->ref_norm > ORIENT_R(0.0)) {
        /* a change c of the field turns the heading by up to c / (norm cos(dip)); sin^2(dip) of the reference.
         * That is the heading's error only where it was learned through the old correction: not while the field
         * is rejected (the heading holds on the gyro since, e.g. a magnet put on, whose hard iron is being
         * learned; widening it then would let the first, partial estimates re-take it from a field they
         * correct only partly: BROAD 35, a magnet at 4 cm, 1.96 -> 1.71 deg) */
        orient_real c2 = ORIENT_R(1.0) - hd->ref_dip * hd->ref_dip;
        c2 = c2 > ORIENT_R(0.01) ? c2 : ORIENT_R(0.01);
        orient_real rc2 = change * change / (hd->ref_norm * hd->ref_norm);
        if (!hd->dist) {
            hd->var += rc2 / c2;
        }
        /* the earth's field is the same: the reference, learned through the old correction, is off by at most
         * the change (relative, in norm and in sin(dip)); it stays, with that bound as its gate (3 sigma) added
         * to its variance (taking the next sample instead would take a disturbed one if the field is disturbed
         * now; the bound as 1 sigma lets one pass that is 60 % off and become the reference) */
        hd->ref_var += rc2 / GATE2;
    } else {
        e->head.have_ref = false;
    }
    e->head.jump = e->head.jump_t = 0;
    e->head.cand_t = 0;
    e->head.cand_norm = -1;
}

void ahrs_heading_restart(orient_ahrs *e)
{
    orient_ahrs_heading_state *hd = &e->head;
    hd->n = 0;
    hd->jump = hd->jump_t = 0;
    hd->var = P_DD0;
    hd->pdv = 0;
    hd->pvv = e->s.bias_sigma_init * e->s.bias_sigma_init;
}

/* rotate the heading by ang about +z (world side) */
static void turn_heading(orient_ahrs_heading_state *hd, orient_real ang)
{
    orient_quat rz;
    if (orient_fabs(ang) < ORIENT_R(0.1)) {
        rz = orient_quat_make(1, 0, 0, ang / 2); /* normalized below; angle error ang^3/24 */
    } else {
        rz = orient_quat_make(orient_cos(ang / 2), 0, 0, orient_sin(ang / 2));
    }
    hd->h = ahrs_quat_renorm(ahrs_qmul_z(&rz, &hd->h)); /* both about z: h.x = h.y = 0 exactly */
}

void ahrs_heading_update(orient_ahrs *e, orient_vec3 mag, orient_real dt_gyr)
{
    const orient_ahrs_settings *s = &e->s;
    orient_ahrs_heading_state *hd = &e->head;
    if (hd->n > 0 && hd->since < AHRS_MAG_PERIOD) {
        /* decimated: a slow filter gains nothing from more samples */
        if (hd->dist) {
            e->flags |= ORIENT_AHRS_MAG_REJECTED;
        }
        return;
    }
    orient_real dt = hd->n > 0 ? hd->since : dt_gyr;
    if (dt > e->gap_th || !(dt > 0)) {
        dt = dt_gyr;
    }
    hd->since = 0;
    orient_vec3 mraw = mag;
    if (s->tau_hi > ORIENT_R(0.0)) {
        /* a field whose heading the gyro does not back (the last innovation gated or held out), or whose norm
         * or dip fails while a hard-iron estimate is applied (which explains the sensor's own magnet), would
         * teach a nearby magnet as hard iron: paused; one so for AHRS_MAG_NEW_T is either a new field or a hard iron
         * the estimate lacks: learned again. (Before any estimate, a failing norm or dip is what an unlearned
         * hard iron looks like.) */
        if (hd->dist_t <= ORIENT_R(0.0) || hd->dist_t >= AHRS_MAG_NEW_T) {
            ahrs_hardiron_update(e, mag);
        }
        /* undo the estimated delay (m(t) = m_meas - delay w x m) where it is plausible, then the hard iron */
        orient_real dl = e->hi.delay;
        if (s->mag_delay_comp && dl > ORIENT_R(0.0) && dl < ORIENT_R(0.05)) {
            mag = orient_vec3_add(mag, orient_vec3_scale(orient_vec3_cross(e->sd.last_w, mag), dl));
        }
        mraw = mag;
        mag = orient_vec3_sub(mag, e->hi.b);
    }
    orient_quat q6 = ahrs_qmul(&e->incl.a, &e->sd.g);
    orient_vec3 me = orient_quat_rotate(q6, mag);
    orient_real norm = orient_sqrt(orient_vec3_dot(me, me)); /* |components| <= 10100 uT: no overflow */
    orient_real bh2 = me.x * me.x + me.y * me.y;
    if (!(norm > ORIENT_R(0.0)) || !(bh2 > ORIENT_R(1e-4) * norm * norm)) {
        e->flags |= ORIENT_AHRS_MAG_REJECTED; /* no field, or one pointing straight up/down: no heading in it */
        return;
    }
    orient_real dip = me.z / norm; /* sine of the (upward) dip angle */
    orient_real cos2 = bh2 / (norm * norm), tan2 = (ORIENT_R(1.0) - cos2) / cos2;

    /* --- predict --- */
    orient_real pvv0 = s->bias_sigma_init * s->bias_sigma_init;
    /* the residual scale-factor/cross-axis error of the gyro (about scale_clip / 3 after the in-motion correction)
     * turns the heading in proportion to the rotation: a random walk of that std per radian turned */
    const orient_real rz[3] = {2 * (q6.x * q6.z - q6.w * q6.y), 2 * (q6.y * q6.z + q6.w * q6.x),
                               1 - 2 * (q6.x * q6.x + q6.y * q6.y)};
    orient_real wz = e->sd.last_w.x * rz[0] + e->sd.last_w.y * rz[1] + e->sd.last_w.z * rz[2];
    orient_real ss = s->scale_clip / 3;
    hd->var += dt * (dt * hd->pvv - 2 * hd->pdv) + ss * ss * orient_fabs(wz) * dt;
    hd->pdv -= dt * hd->pvv;
    if (hd->pvv < pvv0) {
        hd->pvv += s->bias_sigma_motion * s->bias_sigma_motion / AHRS_TAU_BIAS_MOTION * dt;
    }

    /* --- field tests: norm and dip against the reference, with the clean field's learned scatter --- */
    orient_real dn = hd->have_ref ? (norm - hd->ref_norm) / hd->ref_norm : ORIENT_R(0.0);
    orient_real dd = hd->have_ref ? dip - hd->ref_dip : ORIENT_R(0.0);
    bool field_ok = dn * dn < GATE2 * (hd->sn2 + hd->ref_var) && dd * dd < GATE2 * (hd->sd2 + hd->ref_var);
    orient_real kref = ahrs_gain(dt, AHRS_TAU_MAG_REF);
    orient_real vm = FIELD_SIGMA * FIELD_SIGMA + s->mag_noise * s->mag_noise;
    bool first_ref = !hd->have_ref;
    if (!hd->have_ref) {
        hd->ref_norm = norm;
        hd->ref_dip = dip;
        hd->ref_var = REF_VAR0;
        hd->have_ref = true;
    } else if (field_ok) {
        /* the reference follows a slowly changing field: Kalman gain of the reference's own variance (fast while
         * it is uncertain), at least dt / AHRS_TAU_MAG_REF; its variance falls to that of a AHRS_TAU_MAG_REF average */
        orient_real kr = hd->ref_var / (hd->ref_var + hd->sn2);
        kr = kr > kref ? kr : kref;
        hd->ref_norm += kr * (norm - hd->ref_norm);
        hd->ref_dip += kr * (dip - hd->ref_dip);
        hd->ref_var *= ORIENT_R(1.0) - kr;
        orient_real vmin = vm * kref;
        hd->ref_var = hd->ref_var > vmin ? hd->ref_var : vmin;
        /* the scatter of a clean field (noise, inhomogeneity, and in the dip the tilt errors), never below vm */
        hd->sn2 += kref * (dn * dn - hd->sn2);
        hd->sd2 += kref * (dd * dd - hd->sd2);
        hd->sn2 = hd->sn2 > vm ? hd->sn2 : vm;
        hd->sd2 = hd->sd2 > vm ? hd->sd2 : vm;
    }
    /* a hard iron that went away (a magnet taken off): while an estimate is applied and the field as corrected
     * fails the tests, a sequential test (CUSUM of the log-likelihood ratio, Gaussian deviations with the tests'
     * variances) of "no hard iron" against "the estimate", from the samples where the field without the estimate
     * passes (where both fail, a disturbance, it decides nothing), each squared deviation capped at the gate and
     * counted as one independent measurement per mag_corr_t; a field that passes as corrected ends it. Beyond
     * ln 370 (a false alarm rate of 0.27 %, 3 sigma) the estimate and its normal equations are dropped, to be
     * learned afresh (BROAD 35, a magnet taken off at 99 s: 1.71 -> 0.89 deg; 32: 1.75 -> 1.53) */
    bool have_hi = orient_fabs(e->hi.b.x) + orient_fabs(e->hi.b.y) + orient_fabs(e->hi.b.z) > ORIENT_R(0.0);
    if (have_hi && hd->have_ref && !first_ref) {
        orient_vec3 mr = orient_quat_rotate(q6, mraw);
        orient_real nr = orient_sqrt(orient_vec3_dot(mr, mr));
        if (nr > ORIENT_R(0.0)) {
            orient_real vn = hd->sn2 + hd->ref_var, vdd = hd->sd2 + hd->ref_var;
            orient_real dnr = (nr - hd->ref_norm) / hd->ref_norm, ddr = mr.z / nr - hd->ref_dip;
            orient_real c_n = dn * dn / vn, c_d = dd * dd / vdd, r_n = dnr * dnr / vn, r_d = ddr * ddr / vdd;
            c_n = c_n < GATE2 ? c_n : GATE2;
            c_d = c_d < GATE2 ? c_d : GATE2;
            r_n = r_n < GATE2 ? r_n : GATE2;
            r_d = r_d < GATE2 ? r_d : GATE2;
            orient_real w = dt < s->mag_corr_t ? dt / s->mag_corr_t : ORIENT_R(1.0);
            if (field_ok) {
                hd->llr = 0;
            } else if (r_n < GATE2 && r_d < GATE2) {
                hd->llr += ORIENT_R(0.5) * w * (c_n + c_d - r_n - r_d);
            }
            hd->llr = hd->llr > ORIENT_R(0.0) ? hd->llr : ORIENT_R(0.0);
            if (hd->llr > LLR_GATE) {
                hd->llr = 0;
                ahrs_hardiron_drop(e);
                have_hi = false;
            }
        }
    } else {
        hd->llr = 0;
    }
    /* a new homogeneous field: stable (norm and dip within the clean-field scatter of a candidate) for AHRS_MAG_NEW_T
     * while turning (a local disturbance held still is not a new field) becomes the reference */
    orient_real cn = (norm - hd->cand_norm) / hd->cand_norm, cd = dip - hd->cand_dip;
    if (!field_ok && hd->cand_norm > ORIENT_R(0.0) && cn * cn < GATE2 * hd->sn2 && cd * cd < GATE2 * hd->sd2) {
        if (orient_vec3_norm(e->rest.gyr_lp) >= AHRS_MAG_NEW_MIN_GYR) {
            hd->cand_t += dt;
        }
        hd->cand_norm += kref * (norm - hd->cand_norm);
        hd->cand_dip += kref * (dip - hd->cand_dip);
        if (hd->cand_t >= AHRS_MAG_NEW_T) {
            hd->ref_norm = hd->cand_norm;
            hd->ref_dip = hd->cand_dip;
            hd->ref_var = vm;
            hd->cand_t = 0;
            field_ok = true;
            /* the heading in the new field may differ (another declination, a building's steel): let the
             * innovation gate take whatever offset it has */
            hd->var = hd->var > ORIENT_R(0.25) ? hd->var : ORIENT_R(0.25);
        }
    } else if (!field_ok) {
        hd->cand_t = 0;
        hd->cand_norm = norm;
        hd->cand_dip = dip;
    } else {
        hd->cand_t = 0;
        hd->cand_norm = -1;
    }

    /* --- heading measurement --- */
    /* the horizontal part of me turned by h (about z: cos and sin of its angle from hw, hz) */
    orient_real hc = hd->h.w * hd->h.w - hd->h.z * hd->h.z, hs = 2 * hd->h.w * hd->h.z;
    orient_real m9x = hc * me.x - hs * me.y, m9y = hs * me.x + hc * me.y;
    orient_real err = ahrs_atan2(m9x, m9y); /* the correction that turns the field's horizontal part north */
    orient_real err_raw = err;
    /* per-sample variance: noise, tilt error coupled through the dip (the inclination variance as output, with what
     * the bias loop's innovations show, ahrs_internal.h: with the covariance's alone the phones' raw gyro biases
     * left tilt errors the filter took as heading; or what the dip's scatter implies if that is more) and the floor */
    orient_real vo = ahrs_incl_var_out(e), vi = vo, vd = (hd->sd2 - vm) / cos2;
    vi = vi > vd * ORIENT_R(0.25) ? vi : vd * ORIENT_R(0.25);
    orient_real r1 = s->mag_noise * s->mag_noise / cos2 + tan2 * vi;
    bool first = hd->n <= ORIENT_R(0.0);
    orient_real r1w = r1;
    hd->vt = tan2 * vo; /* the tilt error's share of the heading error (uncertainty output) */
    /* the correlated floor: mag_floor, or where larger the scatter the accepted innovations show beyond the
     * white noise (covariance matching: a field that wanders more than stated is weighted by what it shows) */
    r1 += hd->e2 > s->mag_floor * s->mag_floor ? hd->e2 : s->mag_floor * s->mag_floor;
    if (!field_ok) {
        /* a disturbed field still points roughly north: a perturbation of relative size eps turns the heading by
         * up to eps / cos(dip), and the norm and dip deviations bound eps from below; so its variance is added
         * (inflated, not thrown away: a slightly disturbed field keeps the heading from drifting; weighting it
         * down further, by the test's exceedance, held a 10 % magnet to 1.7 deg instead of 2.5 deg but cost the
         * phones 14.2 -> 16.2 deg) */
        r1 += (dn * dn + dd * dd) / cos2;
    }
    bool use = true;
    if (!first) {
        /* a step of the innovation: after an update the next innovation should be what the update left (res),
         * changed only by the white noise of both samples and the correlated floor's drift over dt (it is
         * correlated over mag_corr_t); a step beyond the gate of that is a field that changed at once (a magnet
         * came near, a door closed), which the gyro does not back: held out of the heading (subtracted) until
         * it steps back, the field passes as a new one, or AHRS_MAG_NEW_T has passed (then the gate below decides) */
        orient_real d = err - hd->res, fl2 = s->mag_floor * s->mag_floor;
        d = d > ORIENT_PI ? d - 2 * ORIENT_PI : (d < -ORIENT_PI ? d + 2 * ORIENT_PI : d);
        orient_real wl1 = orient_fabs(e->sd.last_w.x) + orient_fabs(e->sd.last_w.y) + orient_fabs(e->sd.last_w.z);
        /* the floor drifts with time (mag_corr_t) and, being mostly orientation-dependent (soft/hard-iron
         * residuals), with the angle turned (about a radian; |w| by its L1 norm, within sqrt 3) */
        orient_real vs = 2 * r1w + 2 * fl2 * dt * (ORIENT_R(1.0) / s->mag_corr_t + wl1) + hd->var;
        /* or the steps' own learned scatter where that is larger (a sensor whose field jitters more than its
         * stated noise: BROAD's has steps of 10 deg between samples) */
        orient_real ks = ORIENT_R(1.0) / (hd->n + ORIENT_R(1.0)); /* the samples' mean at first */
        hd->ds2 += (ks > kref ? ks : kref) * (d * d - hd->ds2);
        vs = vs > hd->ds2 ? vs : hd->ds2;
        if (d * d > GATE2 * vs) {
            hd->jump += d;
            hd->jump_t = 0;
            if (hd->jump * hd->jump <= GATE2 * vs) {
                hd->jump = 0; /* stepped back: the disturbance is gone */
            }
        }
        if (orient_fabs(hd->jump) > ORIENT_R(0.0)) {
            hd->jump_t += dt;
            orient_real eh = err - hd->jump;
            if (eh * eh > err * err || eh * eh > GATE2 * (hd->var + r1) || hd->jump_t >= AHRS_MAG_NEW_T) {
                /* the field without the step explains the innovation better (it stepped back, in one step or
                 * more), the step no longer explains it, or it is old: let the gate below judge it */
                hd->jump = hd->jump_t = 0;
            } else {
                /* the step was taken from one sample's difference (two samples' noise): while it is held, the
                 * held-out innovations' mean refines it (the step of a field that stays is constant; the heading
                 * moves little meanwhile) */
                hd->jump += eh * dt / hd->jump_t;
                err -= hd->jump;
            }
        }
    }
    if (!first) {
        /* chi-square gate on the innovation against its predicted variance (single-sample noise). An
         * inconsistent innovation (z > 1: beyond the gate) is not thrown away but its variance raised to z^2 times
         * the predicted one (a redescending weight: a pull the gyro does not back moves the heading only slowly,
         * and a wrong heading estimate can still be pulled back; meanwhile the predicted variance grows with the
         * bias and scale-factor uncertainty, so the gate opens by itself if the estimate was wrong) */
        orient_real s1 = hd->var + r1, z = err * err / (GATE2 * s1);
        if (z > ORIENT_R(1.0)) {
            use = false;
            r1 = s1 * z - hd->var; /* beyond the gate the innovation is held at the gate (Huber) */
            hd->incons_t += field_ok ? dt : ORIENT_R(0.0);
            if (hd->incons_t >= AHRS_MAG_NEW_T) {
                /* inconsistent for long while the field itself passes: a new homogeneous field with another
                 * heading; widen the heading variance so that it is taken */
                hd->var += err * err;
                hd->incons_t = 0;
            }
        } else {
            hd->incons_t = 0;
        }
    }
    if (use && field_ok && !first) {
        /* the heading error the accepted innovations show: their squared size beyond the white part of the
         * measurement noise, averaged over the reference's time (the floor of the measurement variance; rejected
         * ones do not move the heading and are left out), about their mean over that time: a persistent mean is the
         * heading's own error (a lag, a heading taken from tilt-corrupted fields), which the filter corrects,
         * not noise of the field (counted as noise it would slow the correction: the simulated phones 5.66 ->
         * 5.49 deg, Inria 9.03 -> 8.77) */
        hd->em += kref * (err - hd->em);
        orient_real ec = err - hd->em;
        hd->e2 += kref * (ec * ec - r1w - hd->e2);
    }
    orient_real r = r1;
    if (!first && dt < s->mag_corr_t) {
        r *= s->mag_corr_t / dt;
    }
    bool incons = !use || orient_fabs(hd->jump) > ORIENT_R(0.0);
    hd->dist = incons || !field_ok;
    hd->dist_t = incons || (!field_ok && have_hi) ? hd->dist_t + dt : ORIENT_R(0.0);
    orient_real is = ORIENT_R(1.0) / (hd->var + r);
    orient_real kd = first ? ORIENT_R(1.0) : hd->var * is; /* the first sample sets the heading */
    turn_heading(hd, kd * err);
    if (!first) {
        /* the vertical bias correction, applied along the world vertical in the body */
        orient_real kv = hd->pdv * is * err, lim = AHRS_BIAS_CLIP;
        e->bias.b.x = ahrs_clamp(e->bias.b.x + kv * rz[0], lim);
        e->bias.b.y = ahrs_clamp(e->bias.b.y + kv * rz[1], lim);
        e->bias.b.z = ahrs_clamp(e->bias.b.z + kv * rz[2], lim);
        hd->pvv -= hd->pdv * hd->pdv * is;
        orient_real pmin = ORIENT_R(1e-12);
        hd->pvv = hd->pvv > pmin ? hd->pvv : pmin;
    }
    orient_real f = ORIENT_R(1.0) - kd;
    hd->res = err_raw - kd * err;
    hd->pdv *= f;
    hd->var = first ? r1 : hd->var * f;
    if (hd->n < ORIENT_R(1e6)) {
        hd->n += ORIENT_R(1.0);
    }
    if (hd->dist) {
        e->flags |= ORIENT_AHRS_MAG_REJECTED;
    }
    if (!e->initialized && e->incl.n > 0) {
        e->initialized = true;
    }
}
