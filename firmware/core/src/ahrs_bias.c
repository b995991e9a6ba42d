/* SPDX-License-Identifier: MIT */
/*
 * ahrs_bias.c - gyro bias: at rest (the low-passed gyro, Kalman gain from the noise density, snapshots that undo
 * a slowly starting motion) and in motion (a Kalman filter on the corrections the inclination keeps applying),
 * and the gyro's scale-factor/cross-axis correction matrix M learned in the same in-motion loop.
 * The covariance p is shared by both estimators.
 */
#include "ahrs_internal.h"
#include "orient/quat.h"
#include "orient/vec3.h"

static void bias_p_reset(orient_ahrs *e)
{
    orient_real p0 = e->s.bias_sigma_init * e->s.bias_sigma_init;
    for (int i = 0; i < 6; i++) {
        e->bias.p[i] = 0;
    }
    e->bias.p[0] = e->bias.p[3] = e->bias.p[5] = p0;
}

void ahrs_bias_init(orient_ahrs *e)
{
    orient_ahrs_bias_state *bs = &e->bias;
    bs->b = orient_vec3_make(0, 0, 0);
    for (int i = 0; i < 9; i++) {
        bs->gm[i] = 0;
    }
    bias_p_reset(e);
    for (int i = 0; i < ORIENT_AHRS_REST_SNAPS; i++) {
        bs->snap[i] = orient_vec3_make(0, 0, 0);
    }
    bs->snap_t = 0;
    for (int i = 0; i < 28; i++) {
        bs->lp1[i] = bs->lp[i] = 0;
    }
    ahrs_bias_reset_motion(e);
}

void ahrs_bias_reset_motion(orient_ahrs *e)
{
    orient_ahrs_bias_state *bs = &e->bias;
    bs->init = false;
    bs->var = 0;
    bs->count = 0;
    bs->dt = 0;
    bs->c[0] = bs->c[1] = 0;
}


/* Gyro bias loop: a correction c (rotation vector, world frame, applied as q <- exp(c) (x) q) means the gyro
 * integrated by -q^-1 c too much; feed that back into the bias (bias -= c_body / tau). */
void ahrs_bias_feedback(orient_ahrs *e, orient_quat q, orient_vec3 c_world, orient_real dt, orient_real tau)
{
    orient_ahrs_bias_state *bs = &e->bias;
    orient_vec3 cb = orient_quat_rotate(orient_quat_conj(q), c_world);
    orient_real lim = AHRS_BIAS_CLIP * dt; /* clip the implied rate disagreement to AHRS_BIAS_CLIP */
    orient_real k = ORIENT_R(1.0) / tau;
    bs->b.x = ahrs_clamp(bs->b.x - k * ahrs_clamp(cb.x, lim), AHRS_BIAS_CLIP);
    bs->b.y = ahrs_clamp(bs->b.y - k * ahrs_clamp(cb.y, lim), AHRS_BIAS_CLIP);
    bs->b.z = ahrs_clamp(bs->b.z - k * ahrs_clamp(cb.z, lim), AHRS_BIAS_CLIP);
}

/* A rotation that starts slowly looks like rest until its rate leaves the thresholds (or, tilting, until
 * AHRS_REST_TH_TILT), and the rest filter learns it as bias meanwhile (the long run's ramps out of its still
 * periods: up to 0.025 rad/s of false bias, 8 deg of error). So the bias is snapshotted every rest_min_t while
 * at rest, and when rest ends it goes back to the oldest of ORIENT_AHRS_REST_SNAPS snapshots (taken that many
 * rest_min_t earlier, or at the start of a shorter rest). */
void ahrs_bias_rest_begin(orient_ahrs *e)
{
    orient_ahrs_bias_state *bs = &e->bias;
    for (int i = 0; i < ORIENT_AHRS_REST_SNAPS; i++) {
        bs->snap[i] = bs->b;
    }
    bs->snap_t = 0;
}

void ahrs_bias_rest_tick(orient_ahrs *e, orient_real dt)
{
    orient_ahrs_bias_state *bs = &e->bias;
    bs->snap_t += dt;
    if (bs->snap_t >= AHRS_REST_MIN_T) {
        for (int i = 0; i + 1 < ORIENT_AHRS_REST_SNAPS; i++) {
            bs->snap[i] = bs->snap[i + 1];
        }
        bs->snap[ORIENT_AHRS_REST_SNAPS - 1] = bs->b;
        bs->snap_t = 0;
    }
}

void ahrs_bias_rest_end(orient_ahrs *e)
{
    orient_ahrs_bias_state *bs = &e->bias;
    const orient_ahrs_settings *s = &e->s;
    bs->b = bs->snap[0];
    /* and the in-motion filter gets back at least its settled variance, so that what the snapshot still holds
     * of such a start is corrected at the settled rate, not at the rest filter's much smaller variance */
    orient_real pf = s->bias_sigma_motion * s->bias_sigma_motion;
    bs->p[0] = bs->p[0] > pf ? bs->p[0] : pf;
    bs->p[3] = bs->p[3] > pf ? bs->p[3] : pf;
    bs->p[5] = bs->p[5] > pf ? bs->p[5] : pf;
}

void ahrs_bias_rest_update(orient_ahrs *e, orient_vec3 gyr_lp, orient_real dt)
{
    const orient_ahrs_settings *s = &e->s;
    orient_ahrs_bias_state *bs = &e->bias;
    /* At rest the filtered gyro is the bias. Kalman gain of a constant seen through white noise of density N: one
     * sample of the low-passed gyro counts as a measurement of variance N^2 / dt, so a poorly known bias (start,
     * after motion) is averaged in within a fraction of a second rather than tau_bias_rest; the gain never drops
     * below dt / tau_bias_rest (a bias that drifts). */
    orient_real rm = s->gyr_noise * s->gyr_noise / dt, kmin = ahrs_gain(dt, AHRS_TAU_BIAS_REST);
    /* floor: the variance of a tau-average of white noise, N^2 / (2 tau) */
    orient_real vmin = s->gyr_noise * s->gyr_noise / (2 * AHRS_TAU_BIAS_REST);
    orient_real *P = bs->p; /* packed: 00 01 02 11 12 22 */
    orient_real kx = P[0] / (P[0] + rm), ky = P[3] / (P[3] + rm), kz = P[5] / (P[5] + rm);
    kx = kx > kmin ? kx : kmin;
    ky = ky > kmin ? ky : kmin;
    kz = kz > kmin ? kz : kmin;
    bs->b.x += kx * ahrs_clamp(gyr_lp.x - bs->b.x, AHRS_BIAS_CLIP);
    bs->b.y += ky * ahrs_clamp(gyr_lp.y - bs->b.y, AHRS_BIAS_CLIP);
    bs->b.z += kz * ahrs_clamp(gyr_lp.z - bs->b.z, AHRS_BIAS_CLIP);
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
    /* the heading filter's vertical bias is known as well as this (its gain on the heading left at zero) */
    orient_real pv = (P[0] + P[3] + P[5]) / 3;
    if (e->head.pvv > pv) {
        e->head.pdv *= orient_sqrt(pv / e->head.pvv);
        e->head.pvv = pv;
    }
}

/*
 * In-motion gyro bias estimation from the inclination corrections (VQF's idea, Laidig & Seel 2023, section 3.3:
 * a 3-state Kalman filter; its vertical pseudo-measurement here only shapes the covariance). A bias error d
 * drifts the 6D frame at R d (R: body -> earth); the correction that the accelerometer keeps applying is that
 * drift seen through the same low-pass as the accelerometer: c/T = -LP(R (b - b_est)). So y = -c/T + LP(R b_est)
 * = LP(R) b, a linear measurement of b in its horizontal (x, y) rows. Run every AHRS_BIAS_DECIM samples on the summed
 * corrections (the low-pass spans seconds; this keeps the cost per sample low).
 * Scale-factor and cross-axis errors drift the frame the same way: with the rate used w = u + M u, an error dM of
 * the correction matrix drifts it at -R dM u, so the same innovation also measures M through the regressor
 * LP(R (x) u) (the low-passed products R_ia u_b) - a normalized LMS step (Haykin, "Adaptive Filter Theory", ch. 6)
 * with its own time constant tau_scale. Without rotation the regressor vanishes and M stays where it is.
 */
void ahrs_bias_motion_update(orient_ahrs *e)
{
    const orient_ahrs_settings *s = &e->s;
    orient_ahrs_bias_state *bs = &e->bias;
    orient_real T = bs->dt, cx = bs->c[0], cy = bs->c[1];
    bs->count = 0;
    bs->dt = 0;
    bs->c[0] = bs->c[1] = 0;
    if (!(T > ORIENT_R(0.0))) {
        return;
    }
    orient_quat q = orient_quat_mul(e->incl.a, e->sd.g);
    orient_real r[28]; /* rows x and y of R, then R b_est (x, y); scale loop: R (x) w (2 x 9), R M w (x, y) */
    orient_real xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    r[0] = 1 - 2 * (yy + zz);
    r[1] = 2 * (q.x * q.y - q.w * q.z);
    r[2] = 2 * (q.x * q.z + q.w * q.y);
    r[3] = 2 * (q.x * q.y + q.w * q.z);
    r[4] = 1 - 2 * (xx + zz);
    r[5] = 2 * (q.y * q.z - q.w * q.x);
    orient_vec3 b = bs->b;
    r[6] = r[0] * b.x + r[1] * b.y + r[2] * b.z;
    r[7] = r[3] * b.x + r[4] * b.y + r[5] * b.z;
    int nr = 8;
    if (s->tau_scale > ORIENT_R(0.0)) {
        /* the latest corrected rate stands for the interval (the low-pass spans seconds, the interval ~10 ms) */
        const orient_real wv[3] = {e->sd.last_w.x, e->sd.last_w.y, e->sd.last_w.z};
        const orient_real *m = bs->gm;
        const orient_real mw[3] = {m[0] * wv[0] + m[1] * wv[1] + m[2] * wv[2],
                                   m[3] * wv[0] + m[4] * wv[1] + m[5] * wv[2],
                                   m[6] * wv[0] + m[7] * wv[1] + m[8] * wv[2]};
        for (int j = 0; j < 2; j++) {
            for (int i = 0; i < 3; i++) {
                for (int l = 0; l < 3; l++) {
                    r[8 + 9 * j + 3 * i + l] = r[3 * j + i] * wv[l];
                }
            }
            r[26 + j] = r[3 * j] * mw[0] + r[3 * j + 1] * mw[1] + r[3 * j + 2] * mw[2]; /* (R M w)_j */
        }
        nr = 28;
    }
    orient_real k = ahrs_gain(T, s->tau_acc);
    if (!bs->init) {
        for (int i = 0; i < 28; i++) {
            bs->lp1[i] = bs->lp[i] = i < nr ? r[i] : ORIENT_R(0.0);
        }
        bs->init = true;
    }
    if (nr < 28) {
        for (int i = nr; i < 28; i++) r[i] = ORIENT_R(0.0);
    }
    /* the accelerometer's cascade, so that both sides see the same lag (all 28 and stage by stage: a fixed trip
     * count of independent lanes, which the compiler vectorizes) */
    for (int i = 0; i < 28; i++) bs->lp1[i] += k * (r[i] - bs->lp1[i]);
    for (int i = 0; i < 28; i++) bs->lp[i] += k * (bs->lp1[i] - bs->lp[i]);
    /* Kalman prediction: the bias is a random walk that raises the variance by sigma_motion^2 per forgetting time
     * (VQF's choice), up to the prior */
    orient_real sm2 = s->bias_sigma_motion * s->bias_sigma_motion, p0 = s->bias_sigma_init * s->bias_sigma_init;
    orient_real tf = AHRS_TAU_BIAS_MOTION;
    orient_real *P = bs->p; /* packed: 00 01 02 11 12 22 */
    orient_real v = sm2 * T / tf;
    P[0] += P[0] < p0 ? v : ORIENT_R(0.0);
    P[3] += P[3] < p0 ? v : ORIENT_R(0.0);
    P[5] += P[5] < p0 ? v : ORIENT_R(0.0);
    if (e->rest.rest) {
        return; /* the rest estimator is better while still */
    }
    const orient_real *L = bs->lp;
    orient_real lim = AHRS_BIAS_CLIP;
    orient_real ex = -cx / T + L[6] - (L[0] * b.x + L[1] * b.y + L[2] * b.z);
    orient_real ey = -cy / T + L[7] - (L[3] * b.x + L[4] * b.y + L[5] * b.z);
    if (nr == 28) { /* remove what the current M explains: - LP(R M w) + LP(R (x) w) M */
        orient_real sx = 0, sy = 0;
        for (int i = 0; i < 9; i++) {
            sx += L[8 + i] * bs->gm[i];
            sy += L[17 + i] * bs->gm[i];
        }
        ex += sx - L[26];
        ey += sy - L[27];
    }
    ex = ahrs_clamp(ex, lim);
    ey = ahrs_clamp(ey, lim);
    /* measurement noise raised while the disagreement is large and erratic (translation: the corrections follow
     * the low-passed linear acceleration, not the gyro). Its base value makes the settled variance sigma_motion^2
     * and the settled gain T / AHRS_TAU_BIAS_MOTION (VQF's construction, Laidig & Seel 2023 section 3.3). */
    orient_real e2 = (ex * ex + ey * ey) / 2;
    bs->var += ahrs_gain(T, AHRS_TAU_BIAS_VAR) * (e2 - bs->var);
    orient_real n0 = AHRS_BIAS_MOTION_NOISE * AHRS_BIAS_MOTION_NOISE;
    orient_real w = (sm2 * tf / T + sm2) * (ORIENT_R(1.0) + bs->var / n0);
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
    bs->b.x = ahrs_clamp(b.x + k0[0] * ex + k1[0] * ey, lim);
    bs->b.y = ahrs_clamp(b.y + k0[1] * ex + k1[1] * ey, lim);
    bs->b.z = ahrs_clamp(b.z + k0[2] * ex + k1[2] * ey, lim);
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
    {
        /* the world-vertical component of the bias is seen only through tilts of the body, where non-gravity
         * accelerations leak in most: a pseudo-measurement "unchanged" with variance w / factor keeps its gain
         * down (VQF's vertical forgetting, in covariance form): P -= P h2 h2^T P / (h2^T P h2 + w / factor),
         * h2 the vertical row of R (not low-passed: it only shapes the covariance) */
        const orient_real h2[3] = {2 * (q.x * q.z - q.w * q.y), 2 * (q.y * q.z + q.w * q.x), 1 - 2 * (xx + yy)};
        const orient_real ph2[3] = {P[0] * h2[0] + P[1] * h2[1] + P[2] * h2[2],
                                    P[1] * h2[0] + P[3] * h2[1] + P[4] * h2[2],
                                    P[2] * h2[0] + P[4] * h2[1] + P[5] * h2[2]};
        orient_real s2 = h2[0] * ph2[0] + h2[1] * ph2[1] + h2[2] * ph2[2] + w / AHRS_BIAS_VERTICAL_FACTOR;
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
        orient_real ms = T / s->tau_scale * n0 / (n0 + bs->var) / (pw + AHRS_SCALE_MIN_RATE * AHRS_SCALE_MIN_RATE) *
                         sm2 / (sm2 + vh);
        orient_real *gm = bs->gm;
        for (int i = 0; i < 9; i++) gm[i] -= ms * (L[8 + i] * ex + L[17 + i] * ey);
        /* the diagonal (scale factors) within scale_clip, the rest (cross-axis) within cross_clip */
        const orient_real cc = s->cross_clip, sc = s->scale_clip;
        gm[0] = ahrs_clamp(gm[0], sc);
        gm[1] = ahrs_clamp(gm[1], cc);
        gm[2] = ahrs_clamp(gm[2], cc);
        gm[3] = ahrs_clamp(gm[3], cc);
        gm[4] = ahrs_clamp(gm[4], sc);
        gm[5] = ahrs_clamp(gm[5], cc);
        gm[6] = ahrs_clamp(gm[6], cc);
        gm[7] = ahrs_clamp(gm[7], cc);
        gm[8] = ahrs_clamp(gm[8], sc);
    }
}

