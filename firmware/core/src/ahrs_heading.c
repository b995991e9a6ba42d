/* SPDX-License-Identifier: MIT */
/*
 * ahrs_heading.c - heading: the rotation h about +z that turns the tilt-compensated magnetometer's horizontal
 * part to north, and magnetic disturbance detection on the field's norm and dip against a slowly adapted
 * reference (VQF, Laidig & Seel 2023, section 3.4), with a new homogeneous field accepted after a while.
 */
#include "ahrs_internal.h"
#include "orient/quat.h"
#include "orient/vec3.h"

void ahrs_heading_init(orient_ahrs *e)
{
    orient_ahrs_heading_state *hd = &e->head;
    hd->ref_norm = 0;
    hd->ref_dip = 0;
    hd->cand_norm = -1;
    hd->cand_dip = 0;
    hd->cand_t = 0;
    hd->undisturbed_t = 0;
    hd->reject_t = e->s.mag_max_reject_t;
    hd->dist = true;
    hd->have_ref = false;
    hd->since = 0;
    ahrs_heading_reset(e);
}

void ahrs_heading_reset(orient_ahrs *e)
{
    orient_ahrs_heading_state *hd = &e->head;
    hd->h = orient_quat_identity();
    hd->n = 0;
    hd->warm_done = false;
    hd->var = ORIENT_R(4.0);
}

void ahrs_heading_forget_ref(orient_ahrs *e)
{
    e->head.have_ref = false;
    e->head.cand_t = 0;
    e->head.cand_norm = -1;
}

void ahrs_heading_restart(orient_ahrs *e)
{
    e->head.n = 0;
    e->head.warm_done = false;
}

void ahrs_heading_update(orient_ahrs *e, orient_vec3 mag, orient_real dt_gyr)
{
    const orient_ahrs_settings *s = &e->s;
    orient_ahrs_heading_state *hd = &e->head;
    if (hd->n > 0 && hd->since < s->mag_period) {
        /* decimated: the heading filter (tau_mag of tens of seconds) gains nothing from more samples */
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
    if (s->tau_hi > ORIENT_R(0.0)) {
        ahrs_hardiron_update(e, mag);
        /* undo the estimated delay (m(t) = m_meas - delay w x m) where it is plausible, then the hard iron */
        orient_real dl = e->hi.delay;
        if (s->mag_delay_comp && dl > ORIENT_R(0.0) && dl < ORIENT_R(0.05)) {
            mag = orient_vec3_add(mag, orient_vec3_scale(orient_vec3_cross(e->sd.last_w, mag), dl));
        }
        mag = orient_vec3_sub(mag, e->hi.b);
    }
    orient_quat q6 = orient_quat_mul(e->incl.a, e->sd.g);
    orient_vec3 me = orient_quat_rotate(q6, mag);
    orient_real norm = orient_vec3_norm(me);
    if (!(norm > ORIENT_R(0.0))) {
        e->flags |= ORIENT_AHRS_MAG_REJECTED;
        return;
    }
    orient_real dip = me.z / norm; /* sine of the (upward) dip angle */

    /* disturbance detection: norm and dip against a slowly adapted reference (VQF section 3.4) */
    orient_real kref = ahrs_gain(dt, s->tau_mag_ref);
    if (hd->have_ref && orient_fabs(norm - hd->ref_norm) < s->mag_norm_th * hd->ref_norm &&
        orient_fabs(dip - hd->ref_dip) < s->mag_dip_th) {
        hd->undisturbed_t += dt;
        if (hd->undisturbed_t >= s->mag_min_undisturbed_t) {
            hd->dist = false;
            hd->ref_norm += kref * (norm - hd->ref_norm);
            hd->ref_dip += kref * (dip - hd->ref_dip);
        }
    } else {
        hd->undisturbed_t = 0;
        hd->dist = true;
    }
    /* a new homogeneous field, stable for a while during rotation, becomes the reference */
    if (orient_fabs(norm - hd->cand_norm) < s->mag_norm_th * hd->cand_norm &&
        orient_fabs(dip - hd->cand_dip) < s->mag_dip_th) {
        /* a new field must be seen while turning (so that it is not a local disturbance merely held still);
         * the very first one is also accepted at rest, or a resting sensor would never get a reference */
        if (!hd->have_ref || orient_vec3_norm(e->rest.gyr_lp) >= s->mag_new_min_gyr) {
            hd->cand_t += dt;
        }
        hd->cand_norm += kref * (norm - hd->cand_norm);
        hd->cand_dip += kref * (dip - hd->cand_dip);
        if (hd->dist && (hd->cand_t >= s->mag_new_t || (!hd->have_ref && hd->cand_t >= s->mag_new_first_t))) {
            hd->ref_norm = hd->cand_norm;
            hd->ref_dip = hd->cand_dip;
            hd->have_ref = true;
            hd->dist = false;
            hd->undisturbed_t = s->mag_min_undisturbed_t;
        }
    } else {
        hd->cand_t = 0;
        hd->cand_norm = norm;
        hd->cand_dip = dip;
    }

    /* heading disagreement in the current 9D frame: the horizontal field should point to +y */
    orient_vec3 m9 = orient_quat_rotate(hd->h, me);
    orient_real err = orient_atan2(m9.x, m9.y);
    orient_real k = ahrs_gain(dt, s->tau_mag);
    if (hd->dist) {
        if (hd->reject_t <= s->mag_max_reject_t) {
            hd->reject_t += dt;
            k = 0;
        } else {
            k /= s->mag_reject_factor;
        }
    } else {
        hd->reject_t -= s->mag_reject_factor * dt;
        if (hd->reject_t < 0) {
            hd->reject_t = 0;
        }
    }
    /* fast start: average the first tau_mag worth of headings (1/n gain), disturbed or not while there is no
     * reference field yet (nothing better to go by); once there is one, a disturbed sample is left out of the
     * average too (a magnet brought near in the first tau_mag seconds turned the heading by degrees) */
    bool skip_warm = !hd->warm_done && hd->dist && hd->have_ref && hd->n > 0;
    if (hd->n < ORIENT_R(1e6) && !skip_warm) {
        hd->n += ORIENT_R(1.0);
    }
    if (!hd->warm_done && !skip_warm) {
        orient_real kn = ahrs_gain(dt, s->tau_mag);
        if (ORIENT_R(1.0) / hd->n > kn) {
            if (k < ORIENT_R(1.0) / hd->n) {
                k = ORIENT_R(1.0) / hd->n;
            }
        } else {
            hd->warm_done = true;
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
        hd->h = orient_quat_normalize(orient_quat_mul(rz, hd->h));
        if (s->tau_bias_mag > ORIENT_R(0.0) && hd->warm_done) {
            ahrs_bias_feedback(e, orient_quat_mul(hd->h, q6), orient_vec3_make(0, 0, ang), dt, s->tau_bias_mag);
        }
        hd->var += k * (s->mag_dir_noise * s->mag_dir_noise - hd->var);
    }
    if (hd->dist) {
        e->flags |= ORIENT_AHRS_MAG_REJECTED;
    }
    if (!e->initialized && e->incl.n > 0) {
        e->initialized = true;
    }
}
