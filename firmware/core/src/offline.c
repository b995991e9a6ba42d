/* SPDX-License-Identifier: MIT */
/* offline.c - the offline (forward-backward) estimate of a whole recording (see orient/offline.h). */
#include "orient/offline.h"

#include <math.h>

#include "orient/batch.h"
#include "orient/error.h"
#include "orient/interp.h"
#include "orient/quat.h"
#include "orient/select.h"

#define PI_D 3.14159265358979323846
#define ZP_WORK 16 /* doubles per sample for the zero-phase stage: frame I 4, filtered accelerometer 3, the drift's
                    * regressor B 9 (>= the 6 of the 9D heading fit's scratch, which reuses them) */

/* The state flags that describe the estimate (joined over both passes), as opposed to the input row. */
#define STATE_FLAGS                                                                                                 \
    (ORIENT_AHRS_INITIALIZED | ORIENT_AHRS_REST | ORIENT_AHRS_ACC_REJECTED | ORIENT_AHRS_MAG_REJECTED |           \
     ORIENT_AHRS_MAG_USED)

/* Row i of an (n, 3) array as a vector; NULL when the array is absent or the row holds a NaN (not measured).
 * sign -1 negates it (the backward pass's gyro). */
static const orient_vec3 *row3(const double *a, size_t i, double sign, orient_vec3 *out)
{
    if (!a) return NULL;
    const double *p = a + 3 * i;
    if (isnan(p[0]) || isnan(p[1]) || isnan(p[2])) return NULL;
    out->x = (orient_real)(sign * p[0]);
    out->y = (orient_real)(sign * p[1]);
    out->z = (orient_real)(sign * p[2]);
    return out;
}

/* Sample k of the recording in pass order: forward (dir = +1) at t[k] + shift with its own rate; backward (dir = -1)
 * at t[n-1] - t[k] + shift with the negated rate of sample k+1 (which carries k+1's orientation back to k's; the
 * first backward sample, k = n-1, has no later rate and takes its own: it is not integrated anyway). */
static orient_batch_row step(orient_batch *b, int dir, size_t n, size_t k, double shift, const double *t,
                             const double *gyr, const double *acc, const double *mag)
{
    orient_vec3 g, a, m;
    const orient_vec3 *pg, *pa = row3(acc, k, 1.0, &a), *pm = row3(mag, k, 1.0, &m);
    double tk;
    if (dir > 0) {
        pg = row3(gyr, k, 1.0, &g);
        tk = t[k] + shift;
    } else {
        pg = row3(gyr, k + 1 < n ? k + 1 : k, -1.0, &g);
        tk = (t[n - 1] - t[k]) + shift;
    }
    return orient_batch_step(b, tk, pg, pa, pm, NULL);
}

/* Twist of a world-frame rotation d about the vertical (heading part), and the swing with d = twist (x) swing. */
static void twist_swing(orient_quat d, orient_quat *twist, orient_quat *swing)
{
    double w = (double)d.w, z = (double)d.z, nn = sqrt(w * w + z * z);
    if (!(nn > 1e-12)) {
        *twist = orient_quat_identity(); /* a half-turn about a horizontal axis: no defined heading part */
    } else {
        *twist = orient_quat_make((orient_real)(w / nn), 0, 0, (orient_real)(z / nn));
    }
    *swing = orient_quat_mul(orient_quat_conj(*twist), d);
}

/* Twist angle (rad, in (-pi, pi]) of a world-frame rotation d about the vertical. */
static double twist_angle(orient_quat d)
{
    double w = (double)d.w, z = (double)d.z;
    if (w < 0) {
        w = -w;
        z = -z;
    }
    return 2.0 * atan2(z, w);
}

static double var_of(double sd)
{
    if (!(sd >= 0)) return PI_D * PI_D; /* NaN: as uncertain as can be */
    return sd > PI_D ? PI_D * PI_D : sd * sd;
}

/* ---- the 9D heading in hindsight (double precision throughout) ---- */

typedef struct {
    double w, x, y, z;
} dq;

static dq dq_load(const double *p)
{
    dq q = {p[0], p[1], p[2], p[3]};
    return q;
}

static dq dq_mul(dq a, dq b)
{
    dq r = {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
            a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
    return r;
}

static dq dq_conj(dq a)
{
    dq r = {a.w, -a.x, -a.y, -a.z};
    return r;
}

/* q (x) (0, v) (x) q* for unit q */
static void dq_rotate(dq q, const double v[3], double out[3])
{
    double tx = 2.0 * (q.y * v[2] - q.z * v[1]), ty = 2.0 * (q.z * v[0] - q.x * v[2]),
           tz = 2.0 * (q.x * v[1] - q.y * v[0]);
    out[0] = v[0] + q.w * tx + (q.y * tz - q.z * ty);
    out[1] = v[1] + q.w * ty + (q.z * tx - q.x * tz);
    out[2] = v[2] + q.w * tz + (q.x * ty - q.y * tx);
}

/* Rotation about the world vertical by angle a (rad), applied on the world side. */
static dq dq_rz(double a)
{
    dq r = {cos(a / 2), 0.0, 0.0, sin(a / 2)};
    return r;
}

/* The twist of a world-frame rotation d about the vertical (identity where it has none). */
static dq twist_of(dq d)
{
    double nn = sqrt(d.w * d.w + d.z * d.z);
    dq tw = {1.0, 0.0, 0.0, 0.0};
    if (nn > 1e-12) {
        tw.w = d.w / nn;
        tw.z = d.z / nn;
    }
    return tw;
}

/* The carrier: the forward pass's heading on the joined inclination, q_c = twist_z(q_f (x) q_j^-1) (x) q_j. */
static dq carrier(const double *qf, const double *qj)
{
    dq j = dq_load(qj);
    return dq_mul(twist_of(dq_mul(dq_load(qf), dq_conj(j))), j);
}

/* A field sample at the estimator's precision (orient_real), as every pass sees it: so a caller with doubles
 * (the Python API) and one whose reader stores orient_real (orientd --replay) get the same result. */
static void mag_row(const double *in, const double hi[3], double out[3])
{
    for (size_t j = 0; j < 3; j++) out[j] = (double)(orient_real)in[j] - hi[j];
}

static double wrap_pi(double a)
{
    while (a > PI_D) a -= 2.0 * PI_D;
    while (a <= -PI_D) a += 2.0 * PI_D;
    return a;
}

static void sift_down(double *a, size_t i, size_t m)
{
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= m) return;
        if (c + 1 < m && a[c + 1] > a[c]) c++;
        if (!(a[c] > a[i])) return;
        double tmp = a[i];
        a[i] = a[c];
        a[c] = tmp;
        i = c;
    }
}

/* The centre of the densest quarter of a[0..m) (the midpoint of the shortest interval holding a quarter of the
 * values, a mode estimate after Rousseeuw's LMS location): a reference that holds while most of the recording is
 * disturbed, as long as the clean values agree with each other, where a median drifts towards the disturbed values
 * (an Inria phone trial disturbed most of the time: 9D 47 -> 10 deg with a quarter instead of a half). Sorts a
 * (heapsort: in place, O(m log m)). */
static double shorth(double *a, size_t m)
{
    size_t i;
    if (m == 0) return 0.0;
    for (i = m / 2; i-- > 0;) sift_down(a, i, m);
    for (i = m; i-- > 1;) {
        double tmp = a[0];
        a[0] = a[i];
        a[i] = tmp;
        sift_down(a, 0, i);
    }
    size_t h = m / 4 + 1, best = 0;
    if (h > m) h = m;
    for (i = 0; i + h <= m; i++)
        if (a[i + h - 1] - a[i] < a[best + h - 1] - a[best]) best = i;
    return 0.5 * (a[best] + a[best + h - 1]);
}

/* Solve the 4x4 system A x = b (A symmetric positive definite after the prior); Gaussian elimination with partial
 * pivoting. Returns 0, or -1 when singular (x untouched). */
static int solve4(double A[4][4], double b[4], double x[4])
{
    int r, c, k;
    for (c = 0; c < 4; c++) {
        int p = c;
        for (r = c + 1; r < 4; r++)
            if (fabs(A[r][c]) > fabs(A[p][c])) p = r;
        if (!(fabs(A[p][c]) > 1e-300)) return -1;
        if (p != c) {
            for (k = 0; k < 4; k++) {
                double tmp = A[c][k];
                A[c][k] = A[p][k];
                A[p][k] = tmp;
            }
            double tb = b[c];
            b[c] = b[p];
            b[p] = tb;
        }
        for (r = c + 1; r < 4; r++) {
            double f = A[r][c] / A[c][c];
            for (k = c; k < 4; k++) A[r][k] -= f * A[c][k];
            b[r] -= f * b[c];
        }
    }
    for (r = 3; r >= 0; r--) {
        double s = b[r];
        for (k = r + 1; k < 4; k++) s -= A[r][k] * x[k];
        x[r] = s / A[r][r];
    }
    return 0;
}

/* Settings of the hindsight heading (fixed: properties of the method, not of a data set). */
#define HF_NORM_GATE 0.06       /* a field sample counts as clean within 6 % of the recording's reference norm */
#define HF_DIP_GATE (4.0 * PI_D / 180.0) /* ... and 4 deg of its reference dip */
#define HF_MIN_CLEAN 20         /* fewer clean samples than this: the gates are widened (x2, up to 3 times) */
#define HF_BIAS_PRIOR 0.1       /* rad/s: prior std of the residual gyro bias the heading fit solves for */
#define HF_TAU 5.0              /* s: time constant of the zero-phase smoothing of the fit's residuals */
#define HF_ITER 5               /* iteratively reweighted least-squares rounds */
#define HF_TUKEY 4.685          /* Tukey biweight cut-off, in robust standard deviations */
#define HF_MIN_SCALE (0.5 * PI_D / 180.0)

/* The norms of the field samples with the offset hi taken out, into ws; returns their count. */
static size_t field_norms(size_t n, const double *mag, const double hi[3], double *ws)
{
    size_t m = 0;
    for (size_t k = 0; k < n; k++) {
        double p[3];
        mag_row(mag + 3 * k, hi, p);
        if (isnan(p[0]) || isnan(p[1]) || isnan(p[2])) continue;
        ws[m++] = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    }
    return m;
}

/* The robust spread (median absolute deviation) of the field's norm with the offset hi taken out. */
static double norm_mad(size_t n, const double *mag, const double hi[3], double *ws)
{
    size_t k, m = field_norms(n, mag, hi, ws);
    double med = orient_median(ws, m);
    for (k = 0; k < m; k++) ws[k] = fabs(ws[k] - med);
    return orient_median(ws, m);
}

/* A field offset fixed to the body (a magnet on the board: hard iron) in hindsight: the sphere |m - h| = R fitted to
 * every field sample (linear least squares |m|^2 = 2 m . h + c, then Tukey-reweighted on |m - h| - R). Used only
 * where it clearly explains the recording: |h| at least 5 % of R and the robust spread of |m - h| below half that
 * of |m| (a calibrated magnetometer gives h ~ 0, a field disturbed from outside no such collapse); else h = 0. */
static void hard_iron_in_hindsight(size_t n, const double *mag, double *ws, double hi[3])
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    double h[4] = {0, 0, 0, 0}, R = 0.0, scale = 0.0;
    size_t k, m;
    for (int it = 0; it < 4; it++) {
        double A[4][4] = {{0}}, bv[4] = {0};
        size_t used = 0;
        for (k = 0; k < n; k++) {
            double p[3];
            mag_row(mag + 3 * k, zero, p);
            if (isnan(p[0]) || isnan(p[1]) || isnan(p[2])) continue;
            double w = 1.0;
            if (it > 0) {
                double d[3] = {p[0] - h[0], p[1] - h[1], p[2] - h[2]};
                double u = (sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - R) / (HF_TUKEY * scale);
                w = fabs(u) < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
            }
            if (!(w > 0.0)) continue;
            double phi[4] = {2 * p[0], 2 * p[1], 2 * p[2], 1.0}, y = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
            for (int i = 0; i < 4; i++) {
                for (int j = 0; j < 4; j++) A[i][j] += w * phi[i] * phi[j];
                bv[i] += w * phi[i] * y;
            }
            used++;
        }
        if (used < 20 || solve4(A, bv, h) != 0) return;
        double r2 = h[3] + h[0] * h[0] + h[1] * h[1] + h[2] * h[2];
        if (!(r2 > 0)) return;
        R = sqrt(r2);
        m = 0;
        for (k = 0; k < n; k++) {
            double p[3];
            mag_row(mag + 3 * k, zero, p);
            if (isnan(p[0]) || isnan(p[1]) || isnan(p[2])) continue;
            double d[3] = {p[0] - h[0], p[1] - h[1], p[2] - h[2]};
            ws[m++] = fabs(sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - R);
        }
        scale = fmax(1.4826 * orient_median(ws, m), 1e-3 * R);
    }
    /* the spread of |m| without the offset, for the comparison */
    double spread0 = 1.4826 * norm_mad(n, mag, zero, ws), hn = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    if (hn >= 0.05 * R && scale < 0.5 * spread0) {
        hi[0] = h[0];
        hi[1] = h[1];
        hi[2] = h[2];
    }
}

/* The fit's outcome over a stretch: the clean samples' count and the sum of their squared robust scale (rad^2). */
typedef struct {
    double clean, ss;
} fit_score;

static fit_score heading_segment(size_t n, const double *t, const double *mag, double *quat, double *bias,
                                 double *stdv, uint32_t *flags, const double *wq, const double *wU, const double *wV,
                                 double *ws, double ref_norm, double ref_dip, const double hi[3], int dry);

/* The heading fit with the offset hi: reference norm and dip of the recording, then one fit per stretch between
 * gaps (the rotation lost in a gap turns the carrier's heading by an unknown angle). dry: only score the fit
 * (outputs untouched). Returns the score summed over the stretches; clean 0 where the field is unusable. */
static fit_score heading_with(size_t n, const double *t, const double *mag, double *quat, double *bias,
                              double *stdv, uint32_t *flags, const double *wq, const double *wU, const double *wV,
                              double *ws, const double hi[3], int dry)
{
    fit_score tot = {0.0, 0.0};
    size_t k;
    /* reference norm and dip: the densest quarter of the recording's values */
    size_t m = field_norms(n, mag, hi, ws);
    if (m < 3) return tot;
    double ref_norm = shorth(ws, m);
    if (!(ref_norm > 0)) return tot;
    m = 0;
    for (k = 0; k < n; k++) {
        double p[3];
        mag_row(mag + 3 * k, hi, p);
        if (isnan(p[0]) || isnan(p[1]) || isnan(p[2])) continue;
        double mw[3], nm = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        if (!(nm > 0)) continue;
        dq_rotate(dq_load(quat + 4 * k), p, mw);
        ws[m++] = asin(fmax(-1.0, fmin(1.0, -mw[2] / nm)));
    }
    double ref_dip = shorth(ws, m);
    size_t s0 = 0;
    for (k = 1; k <= n; k++) {
        if (k < n && !(flags[k] & ORIENT_AHRS_GAP)) continue;
        fit_score f = heading_segment(k - s0, t + s0, mag + 3 * s0, quat + 4 * s0, bias + 3 * s0, stdv + 2 * s0,
                                      flags + s0, wq + 4 * s0, wU + 3 * s0, wV + s0, ws, ref_norm, ref_dip, hi, dry);
        tot.clean += f.clean;
        tot.ss += f.ss;
        s0 = k;
    }
    return tot;
}

/* Heading from every clean magnetometer sample, in hindsight, on top of the joined 6D estimate in quat[] (and its
 * forward pass in wq[]). The carrier (the forward heading on the joined inclination) drifts in heading by
 * u . (b - b_hat) (u: the body's up, b_hat: the forward pass's bias estimate, b: the true bias), so the heading
 * correction is d(t) = d0 - U(t) . b + V(t), U = integral of u, V = integral of u . b_hat. A robust weighted
 * least-squares fit of (d0, b) to the heading each clean field sample implies, with a zero-phase smoothing of its
 * residuals (what the constant-bias model misses), gives the correction at every row.
 * The field offset fixed to the body (hard iron): the sphere fit where it clearly explains the recording; else
 * the online estimator's hard iron at the end of a forward 9D pass (hi_online: gyro-aided, it needs no wide range
 * of orientations, which a sphere fit does) where it does not widen the field norm's spread (a magnet attached for
 * part of the recording is learned as an offset that does) and leaves the field's headings about as consistent
 * with the gyro (the fit's robust scale at most 1.25 times, over at least 3/4 as many clean samples); else none. */
static void heading_in_hindsight(const orient_ahrs_settings *settings, size_t n, const double *t, const double *gyr,
                                 const double *acc, const double *mag, double *quat, double *bias, double *stdv,
                                 uint32_t *flags, const double *wq, const double *wU, const double *wV, double *ws)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    if (!mag) return;
    double hi[3] = {0.0, 0.0, 0.0};
    hard_iron_in_hindsight(n, mag, ws, hi);
    int sphere = fabs(hi[0]) + fabs(hi[1]) + fabs(hi[2]) > 0.0;
    double hi_online[3] = {0.0, 0.0, 0.0};
    if (!sphere) { /* the online hard-iron estimate after the whole recording: a forward 9D pass */
        orient_batch b9;
        orient_batch_init(&b9, settings, ORIENT_MODE_9D);
        for (size_t k = 0; k < n; k++) (void)step(&b9, +1, n, k, 0.0, t, gyr, acc, mag);
        hi_online[0] = (double)b9.ahrs.hi.b.x;
        hi_online[1] = (double)b9.ahrs.hi.b.y;
        hi_online[2] = (double)b9.ahrs.hi.b.z;
    }
    if (!sphere && fabs(hi_online[0]) + fabs(hi_online[1]) + fabs(hi_online[2]) > 0.0 &&
        norm_mad(n, mag, hi_online, ws) <= norm_mad(n, mag, zero, ws)) {
        fit_score f0 = heading_with(n, t, mag, quat, bias, stdv, flags, wq, wU, wV, ws, zero, 1);
        fit_score f1 = heading_with(n, t, mag, quat, bias, stdv, flags, wq, wU, wV, ws, hi_online, 1);
        /* mean squared scale per clean sample; a quarter larger still passes: over a narrow range of orientations
         * an offset turns the headings by an almost constant angle the fit cannot see (scale within a few %),
         * where a wrong offset on a turning body scatters them (x2-6 on the Inria phones) */
        if (f1.clean >= 0.75 * f0.clean && f1.clean > 0 &&
            f1.ss / f1.clean <= 1.5625 * f0.ss / fmax(f0.clean, 1.0)) {
            hi[0] = hi_online[0];
            hi[1] = hi_online[1];
            hi[2] = hi_online[2];
        }
    }
    (void)heading_with(n, t, mag, quat, bias, stdv, flags, wq, wU, wV, ws, hi, 0);
}

static fit_score heading_segment(size_t n, const double *t, const double *mag, double *quat, double *bias,
                                 double *stdv, uint32_t *flags, const double *wq, const double *wU, const double *wV,
                                 double *ws, double ref_norm, double ref_dip, const double hi[3], int dry)
{
    fit_score score = {0.0, 0.0};
    size_t k;
    /* clean samples: within the gates (widened while too few pass); ws[k] = 1 for a clean row, 0 else */
    double gn = HF_NORM_GATE, gd = HF_DIP_GATE;
    size_t clean = 0;
    for (int widen = 0; widen < 4; widen++, gn *= 2, gd *= 2) {
        clean = 0;
        for (k = 0; k < n; k++) {
            double p[3];
        mag_row(mag + 3 * k, hi, p);
            ws[k] = 0.0;
            if (isnan(p[0]) || isnan(p[1]) || isnan(p[2])) continue;
            double mw[3], nm = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            if (!(nm > 0) || fabs(nm / ref_norm - 1.0) > gn) continue;
            dq_rotate(dq_load(quat + 4 * k), p, mw);
            if (fabs(asin(fmax(-1.0, fmin(1.0, -mw[2] / nm))) - ref_dip) > gd) continue;
            if (mw[0] * mw[0] + mw[1] * mw[1] < 1e-6 * nm * nm) continue; /* vertical field: no heading */
            ws[k] = 1.0;
            clean++;
        }
        if (clean >= HF_MIN_CLEAN) break;
    }
    if (clean < 3) return score; /* no usable field: the 6D estimate stands (flags say the magnetometer was not used) */

    /* heading corrections the clean samples imply, unwrapped along time: ws[n + k] */
    double *y = ws + n, *wt = ws + 2 * n, prev = 0.0;
    int have_prev = 0;
    for (k = 0; k < n; k++) {
        y[k] = 0.0;
        wt[k] = ws[k];
        if (!(ws[k] > 0.0)) continue;
        double mw[3];
        dq c = carrier(wq + 4 * k, quat + 4 * k);
        double p[3];
        mag_row(mag + 3 * k, hi, p);
        dq_rotate(c, p, mw);
        double d = atan2(mw[0], mw[1]);
        if (have_prev) d = prev + wrap_pi(d - prev);
        y[k] = d;
        prev = d;
        have_prev = 1;
    }

    /* robust fit of (d0, b); the prior of b is the 6D passes' mean bias over the stretch (the fit moves it only
     * along the directions the body's up swept) */
    double bbar[3] = {0, 0, 0};
    for (k = 0; k < n; k++)
        for (size_t j = 0; j < 3; j++) bbar[j] += bias[3 * k + j] / (double)n;
    double par[4] = {0, bbar[0], bbar[1], bbar[2]}, scale = 10.0 * PI_D / 180.0;
    for (int it = 0; it < HF_ITER; it++) {
        double A[4][4] = {{0}}, bv[4] = {0}, sw = 0.0;
        if (it > 0) { /* unwrap each implied heading next to the model instead of its predecessor */
            for (k = 0; k < n; k++) {
                if (!(ws[k] > 0.0)) continue;
                double pred = par[0] - par[1] * wU[3 * k] - par[2] * wU[3 * k + 1] - par[3] * wU[3 * k + 2] + wV[k];
                y[k] = pred + wrap_pi(y[k] - pred);
            }
        }
        for (k = 0; k < n; k++) {
            if (!(wt[k] > 0.0)) continue;
            double phi[4] = {1.0, -wU[3 * k], -wU[3 * k + 1], -wU[3 * k + 2]};
            double obs = y[k] - wV[k];
            for (int i = 0; i < 4; i++) {
                for (int j = 0; j < 4; j++) A[i][j] += wt[k] * phi[i] * phi[j];
                bv[i] += wt[k] * phi[i] * obs;
            }
            sw += wt[k];
        }
        double lam = scale * scale / (HF_BIAS_PRIOR * HF_BIAS_PRIOR);
        for (int i = 1; i < 4; i++) {
            A[i][i] += lam;
            bv[i] += lam * bbar[i - 1];
        }
        A[0][0] += 1e-12 * (sw + 1.0);
        if (solve4(A, bv, par) != 0) break;
        /* residuals' robust scale (MAD over the clean samples), then Tukey weights */
        size_t mm = 0;
        double *absr = ws + 3 * n; /* scratch beyond the three arrays above: the caller gives 4 n */
        for (k = 0; k < n; k++) {
            if (!(ws[k] > 0.0)) continue;
            double r = y[k] - (par[0] - par[1] * wU[3 * k] - par[2] * wU[3 * k + 1] - par[3] * wU[3 * k + 2] + wV[k]);
            absr[mm++] = fabs(r);
        }
        scale = fmax(1.4826 * orient_median(absr, mm), HF_MIN_SCALE);
        for (k = 0; k < n; k++) {
            if (!(ws[k] > 0.0)) continue;
            double r = y[k] - (par[0] - par[1] * wU[3 * k] - par[2] * wU[3 * k + 1] - par[3] * wU[3 * k + 2] + wV[k]);
            double u = r / (HF_TUKEY * scale);
            wt[k] = fabs(u) < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
        }
    }

    score.clean = (double)clean;
    score.ss = (double)clean * scale * scale;
    if (dry) return score;

    /* zero-phase smoothing of the weighted residuals: forward sums in ws[3n..] (S_wr, S_w, S_wrr) then backward */
    double *fs = ws + 3 * n; /* 3 per row: the caller gives 6 n in all */
    double s_r = 0.0, s_w = 0.0, s_rr = 0.0;
    for (k = 0; k < n; k++) {
        double a = k ? exp(-fmax(t[k] - t[k - 1], 0.0) / HF_TAU) : 0.0;
        if (!(a >= 0)) a = 0.0;
        s_r *= a;
        s_w *= a;
        s_rr *= a;
        if (wt[k] > 0) {
            double r = y[k] - (par[0] - par[1] * wU[3 * k] - par[2] * wU[3 * k + 1] - par[3] * wU[3 * k + 2] + wV[k]);
            s_r += wt[k] * r;
            s_w += wt[k];
            s_rr += wt[k] * r * r;
        }
        fs[3 * k] = s_r;
        fs[3 * k + 1] = s_w;
        fs[3 * k + 2] = s_rr;
    }
    double b_r = 0.0, b_w = 0.0, b_rr = 0.0, sw_all = 0.0;
    for (k = 0; k < n; k++) sw_all += wt[k];
    double var_fit = scale * scale / fmax(sw_all, 1.0);
    for (k = n; k-- > 0;) {
        double a = k + 1 < n ? exp(-fmax(t[k + 1] - t[k], 0.0) / HF_TAU) : 0.0;
        if (!(a >= 0)) a = 0.0;
        b_r *= a;
        b_w *= a;
        b_rr *= a;
        double own_r = 0.0, own_w = 0.0, own_rr = 0.0;
        if (wt[k] > 0) {
            double r = y[k] - (par[0] - par[1] * wU[3 * k] - par[2] * wU[3 * k + 1] - par[3] * wU[3 * k + 2] + wV[k]);
            own_r = wt[k] * r;
            own_w = wt[k];
            own_rr = wt[k] * r * r;
        }
        b_r += own_r;
        b_w += own_w;
        b_rr += own_rr;
        double W = fs[3 * k + 1] + b_w - own_w, S = fs[3 * k] + b_r - own_r, SS = fs[3 * k + 2] + b_rr - own_rr;
        double corr = W > 1e-9 ? S / (W + 1.0) : 0.0; /* shrunk towards the model where the field is sparse */
        double d = par[0] - par[1] * wU[3 * k] - par[2] * wU[3 * k + 1] - par[3] * wU[3 * k + 2] + wV[k] + corr;
        dq q = dq_mul(dq_rz(d), carrier(wq + 4 * k, quat + 4 * k));
        double nq = sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
        quat[4 * k + 0] = q.w / nq;
        quat[4 * k + 1] = q.x / nq;
        quat[4 * k + 2] = q.y / nq;
        quat[4 * k + 3] = q.z / nq;
        /* heading std: the spread of the field's headings about the smoothed curve near the row (errors of nearby
         * field samples are correlated: field direction, inclination; so not divided by their count), with the
         * global robust scale as one pseudo-sample where the field is sparse, plus the fit's own uncertainty */
        double spread = W > 1e-9 ? fmax(SS - S * S / W, 0.0) : 0.0;
        double sd = sqrt((spread + scale * scale) / (W + 1.0) + var_fit);
        stdv[2 * k + 1] = sd > PI_D ? PI_D : sd;
        flags[k] |= ORIENT_AHRS_MAG_USED;
        if (!(wt[k] > 0.0) && !isnan(mag[3 * k])) flags[k] |= ORIENT_AHRS_MAG_REJECTED;
    }
    return score;
}

/* ---- the 6D inclination in hindsight: a zero-phase low-pass of the accelerometer in a gyro frame ---- */

#define ZP_TAU 3.0        /* s: time constant of the zero-phase low-pass (VQF's tau_acc) */
#define ZP_FIT_MAX 40     /* Gauss-Newton rounds of the bias correction at most */
#define ZP_FIT_TOL 1e-4   /* rad/s (0.006 deg/s): a round that moves it less ends the fit */

/* Inverse of a symmetric 3x3 matrix packed 00 01 02 11 12 22; 0 on success. */
static int sym3_inv(const double p[6], double out[6])
{
    double c00 = p[3] * p[5] - p[4] * p[4], c01 = p[2] * p[4] - p[1] * p[5], c02 = p[1] * p[4] - p[2] * p[3];
    double det = p[0] * c00 + p[1] * c01 + p[2] * c02;
    if (!(fabs(det) > 1e-300) || !isfinite(det)) return -1;
    out[0] = c00 / det;
    out[1] = c01 / det;
    out[2] = c02 / det;
    out[3] = (p[0] * p[5] - p[2] * p[2]) / det;
    out[4] = (p[1] * p[2] - p[0] * p[4]) / det;
    out[5] = (p[0] * p[3] - p[1] * p[1]) / det;
    return 0;
}

/* Second-order Butterworth low-pass (cut-off sqrt(2) / (2 pi tau), as VQF's), direct form II transposed. */
typedef struct {
    double b0, b1, b2, a1, a2;
} bw2;

static bw2 bw2_make(double tau, double ts)
{
    bw2 f;
    double fc = sqrt(2.0) / (2.0 * PI_D * tau), c = tan(PI_D * fc * ts), d = c * c + sqrt(2.0) * c + 1.0;
    f.b0 = c * c / d;
    f.b1 = 2.0 * f.b0;
    f.b2 = f.b0;
    f.a1 = 2.0 * (c * c - 1.0) / d;
    f.a2 = (1.0 - sqrt(2.0) * c + c * c) / d;
    return f;
}

/* Filters the rows s..e-1 of x (3 per row) in place, forward (dir +1) or backward, from the steady state of x0. */
static void bw2_run(const bw2 *f, double *x, size_t s, size_t e, int dir, const double x0[3])
{
    double z0[3], z1[3];
    for (size_t j = 0; j < 3; j++) {
        z1[j] = (f->b2 - f->a2) * x0[j];
        z0[j] = (f->b1 - f->a1) * x0[j] + z1[j];
    }
    for (size_t i = 0; i < e - s; i++) {
        size_t k = dir > 0 ? s + i : e - 1 - i;
        for (size_t j = 0; j < 3; j++) {
            double in = x[3 * k + j], y = f->b0 * in + z0[j];
            z0[j] = f->b1 * in - f->a1 * y + z1[j];
            z1[j] = f->b2 * in - f->a2 * y;
            x[3 * k + j] = y;
        }
    }
}

/* Zero-phase low-pass (ZP_TAU, at the rows' mean step) of the rows s..e-1 of x (3 per row), in place: forward from
 * the steady state of x0, then backward from that of the last row. 0 (x untouched) where the step is not a positive
 * finite number. */
static int zp_filtfilt(double *x, size_t s, size_t e, const double *t, const double x0[3])
{
    double ts = e - s > 1 ? (t[e - 1] - t[s]) / (double)(e - 1 - s) : 0.01;
    if (!(ts > 0) || !isfinite(ts)) return 0;
    bw2 f = bw2_make(ZP_TAU, ts);
    bw2_run(&f, x, s, e, +1, x0);
    double x1[3] = {x[3 * (e - 1)], x[3 * (e - 1) + 1], x[3 * (e - 1) + 2]};
    bw2_run(&f, x, s, e, -1, x1);
    return 1;
}

/* Frame I over the rows s..e-1: the gyro less the bias (the joined estimate b plus the constant correction db)
 * integrated from q (zq, 4 per row); the accelerometer rotated into it (za, 3 per row; a row without a sample
 * holds the last one, rows before the first take the first), low-passed zero-phase. 0 when there is no
 * accelerometer sample. */
static int zp_frame(size_t s, size_t e, const double *t, const double *gyr, const double *acc, const double *b,
                    const double db[3], dq q, double *zq, double *za)
{
    double last[3] = {(double)NAN, (double)NAN, (double)NAN}, sum[3] = {0, 0, 0};
    size_t cnt = 0, k, first = e;
    for (k = s; k < e; k++) {
        /* the samples at the estimator's precision, as the passes see them (see mag_row) */
        double g[3], a[3];
        for (size_t j = 0; j < 3; j++) {
            g[j] = (double)(orient_real)gyr[3 * k + j];
            a[j] = (double)(orient_real)acc[3 * k + j];
        }
        double dt = k > s ? t[k] - t[k - 1] : 0.0;
        if (k > s && !isnan(g[0]) && !isnan(g[1]) && !isnan(g[2]) && dt > 0 && isfinite(dt)) {
            double w[3] = {g[0] - b[3 * k] - db[0], g[1] - b[3 * k + 1] - db[1], g[2] - b[3 * k + 2] - db[2]};
            double nw = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
            if (nw > 1e-300) {
                double sn = sin(nw * dt / 2) / nw;
                dq st = {cos(nw * dt / 2), sn * w[0], sn * w[1], sn * w[2]};
                q = dq_mul(q, st);
                double nq = sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
                q.w /= nq;
                q.x /= nq;
                q.y /= nq;
                q.z /= nq;
            }
        }
        zq[4 * k] = q.w;
        zq[4 * k + 1] = q.x;
        zq[4 * k + 2] = q.y;
        zq[4 * k + 3] = q.z;
        if (!isnan(a[0]) && !isnan(a[1]) && !isnan(a[2])) {
            dq_rotate(q, a, last);
            if (first == e) first = k;
            if (t[k] - t[first] <= ZP_TAU) { /* the forward filter starts from the mean of the first tau */
                for (size_t j = 0; j < 3; j++) sum[j] += last[j];
                cnt++;
            }
        }
        for (size_t j = 0; j < 3; j++) za[3 * k + j] = last[j];
    }
    if (cnt == 0) return 0;
    for (k = s; k < first; k++)
        for (size_t j = 0; j < 3; j++) za[3 * k + j] = za[3 * first + j];
    double x0[3] = {sum[0] / (double)cnt, sum[1] / (double)cnt, sum[2] / (double)cnt};
    return zp_filtfilt(za, s, e, t, x0);
}

/* One Gauss-Newton step of the constant bias correction that keeps the filtered gravity direction in frame I
 * steadiest. A bias error e (rate integrated too large by e) turns frame I by theta(t) = B(t) e, B the integral
 * of the body->I rotation matrix, so the unit filtered vector is v(t) = c - [c]x B(t) e to first order: least
 * squares over the rows with c eliminated (J and v centred), each row weighted dt / tau (about one independent
 * value per time constant) against the filtered direction's noise (acc_dir_noise), with the prior e ~ N(0,
 * bias_sigma_init^2) for the directions the motion leaves unobserved. Returns e in de; 0 on success. */
static int zp_fit(size_t n, size_t s, size_t e, const double *t, const double *zq, const double *za, double *wb,
                  double sig_v, double sig_b, double de[3], double *spread)
{
    double ss = 0.0, cbar[3] = {0, 0, 0}, sw = 0.0, sv[3] = {0, 0, 0}, sJ[9] = {0}, A[9] = {0}, rhs[3] = {0, 0, 0};
    size_t k;
    for (k = s; k < e; k++) {
        const double *v = za + 3 * k;
        double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (nv > 0)
            for (size_t j = 0; j < 3; j++) cbar[j] += v[j] / nv;
    }
    double nc = sqrt(cbar[0] * cbar[0] + cbar[1] * cbar[1] + cbar[2] * cbar[2]);
    if (!(nc > 0)) return -1;
    for (size_t j = 0; j < 3; j++) cbar[j] /= nc;
    /* B(t), then low-passed like the accelerometer (the filtered vector follows the filtered drift): column j of B
     * in wb[3 n j + 3 k ..] */
    {
        double B[9] = {0};
        for (k = s; k < e; k++) {
            double dt = k > s ? t[k] - t[k - 1] : 0.0;
            if (!(dt > 0) || !isfinite(dt)) dt = 0.0;
            dq q = dq_load(zq + 4 * k);
            for (size_t j = 0; j < 3; j++) { /* column j of the body->I rotation matrix */
                double ej[3] = {0, 0, 0}, c[3];
                ej[j] = 1.0;
                dq_rotate(q, ej, c);
                for (size_t i = 0; i < 3; i++) {
                    B[3 * i + j] += c[i] * dt;
                    wb[3 * n * j + 3 * k + i] = B[3 * i + j];
                }
            }
        }
        for (size_t j = 0; j < 3; j++) {
            double *col = wb + 3 * n * j;
            double x0[3] = {col[3 * s], col[3 * s + 1], col[3 * s + 2]};
            if (!zp_filtfilt(col, s, e, t, x0)) return -1;
        }
    }
    /* two sweeps: the weighted means of v and J, then the centred normal equations */
    for (int sweep = 0; sweep < 2; sweep++) {
        double mv[3], mJ[9];
        for (size_t j = 0; j < 3; j++) mv[j] = sw > 0 ? sv[j] / sw : 0.0;
        for (size_t j = 0; j < 9; j++) mJ[j] = sw > 0 ? sJ[j] / sw : 0.0;
        for (k = s; k < e; k++) {
            double dt = k > s ? t[k] - t[k - 1] : 0.0, B[9];
            for (size_t j = 0; j < 3; j++)
                for (size_t i = 0; i < 3; i++) B[3 * i + j] = wb[3 * n * j + 3 * k + i];
            const double *v = za + 3 * k;
            double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            if (!(nv > 0) || !(dt > 0)) continue;
            double u[3] = {v[0] / nv, v[1] / nv, v[2] / nv}, J[9], wk = dt / ZP_TAU;
            for (size_t j = 0; j < 3; j++) { /* J = -[c]x B, column by column */
                J[j] = -(cbar[1] * B[6 + j] - cbar[2] * B[3 + j]);
                J[3 + j] = -(cbar[2] * B[j] - cbar[0] * B[6 + j]);
                J[6 + j] = -(cbar[0] * B[3 + j] - cbar[1] * B[j]);
            }
            if (sweep == 0) {
                for (size_t j = 0; j < 3; j++) sv[j] += wk * u[j];
                for (size_t j = 0; j < 9; j++) sJ[j] += wk * J[j];
                sw += wk;
                continue;
            }
            double r[3], Jc[9];
            for (size_t j = 0; j < 3; j++) r[j] = u[j] - mv[j];
            for (size_t j = 0; j < 9; j++) Jc[j] = J[j] - mJ[j];
            for (size_t i = 0; i < 3; i++) {
                for (size_t j = 0; j < 3; j++)
                    A[3 * i + j] += wk * (Jc[i] * Jc[j] + Jc[3 + i] * Jc[3 + j] + Jc[6 + i] * Jc[6 + j]);
                rhs[i] += wk * (Jc[i] * r[0] + Jc[3 + i] * r[1] + Jc[6 + i] * r[2]);
            }
            ss += wk * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        }
    }
    *spread = ss;
    double lam = (sig_v * sig_v) / (sig_b * sig_b);
    double Ap[6] = {A[0] + lam, A[1], A[2], A[4] + lam, A[5], A[8] + lam}, inv[6];
    if (sym3_inv(Ap, inv) != 0) return -1;
    de[0] = inv[0] * rhs[0] + inv[1] * rhs[1] + inv[2] * rhs[2];
    de[1] = inv[1] * rhs[0] + inv[3] * rhs[1] + inv[4] * rhs[2];
    de[2] = inv[2] * rhs[0] + inv[4] * rhs[1] + inv[5] * rhs[2];
    return isfinite(de[0]) && isfinite(de[1]) && isfinite(de[2]) ? 0 : -1;
}

/* The rows s..e-1, a stretch without a gap: frame I from the joined orientation at s with the joined bias, the
 * bias corrected by zp_fit until it converges; each row's inclination is then the rotation that makes the
 * filtered vector vertical (the joined heading is kept), and the correction is added to the reported bias. */
static void zero_phase_segment(size_t n, size_t s, size_t e, const double *t, const double *gyr, const double *acc,
                               double *quat, double *bias, double *zq, double *za, double *wb, double sig_v,
                               double sig_b)
{
    dq q0 = dq_load(quat + 4 * s);
    double db[3] = {0, 0, 0}, prev[3] = {0, 0, 0}, prev_spread = HUGE_VAL;
    size_t k;
    for (int it = 0;; it++) {
        if (!zp_frame(s, e, t, gyr, acc, bias, db, q0, zq, za)) return; /* no accelerometer: the join stands */
        double de[3], spread;
        if (it == ZP_FIT_MAX || zp_fit(n, s, e, t, zq, za, wb, sig_v, sig_b, de, &spread) != 0) break;
        if (!(spread <= prev_spread)) { /* a round that made gravity less steady in frame I: undone, the fit ends */
            for (size_t j = 0; j < 3; j++) db[j] = prev[j];
            if (!zp_frame(s, e, t, gyr, acc, bias, db, q0, zq, za)) return;
            break;
        }
        prev_spread = spread;
        for (size_t j = 0; j < 3; j++) {
            prev[j] = db[j];
            db[j] += de[j];
        }
        if (sqrt(de[0] * de[0] + de[1] * de[1] + de[2] * de[2]) < ZP_FIT_TOL) {
            if (!zp_frame(s, e, t, gyr, acc, bias, db, q0, zq, za)) return;
            break;
        }
    }
    for (k = s; k < e; k++) {
        const double *v = za + 3 * k;
        double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (!(nv > 0)) continue;
        double vx = v[0] / nv, vy = v[1] / nv, vz = v[2] / nv, cw = sqrt(fmax((vz + 1.0) / 2.0, 0.0));
        dq corr = {0.0, 1.0, 0.0, 0.0}; /* the filtered vector pointing down: a half-turn */
        if (cw > 1e-6) {
            corr.w = cw;
            corr.x = 0.5 * vy / cw;
            corr.y = -0.5 * vx / cw;
            corr.z = 0.0;
        }
        dq qz = dq_mul(corr, dq_load(zq + 4 * k)), qj = dq_load(quat + 4 * k);
        dq r = dq_mul(twist_of(dq_mul(qj, dq_conj(qz))), qz); /* turned about the vertical onto the joined heading */
        double sg = r.w * qj.w + r.x * qj.x + r.y * qj.y + r.z * qj.z < 0 ? -1.0 : 1.0;
        quat[4 * k] = sg * r.w;
        quat[4 * k + 1] = sg * r.x;
        quat[4 * k + 2] = sg * r.y;
        quat[4 * k + 3] = sg * r.z;
        for (size_t j = 0; j < 3; j++) bias[3 * k + j] += db[j];
    }
}

/* The zero-phase inclination (zero_phase_segment) on each stretch between gaps (a gap loses an unknown
 * rotation). work: ZP_WORK doubles per row. */
static void zero_phase(const orient_ahrs_settings *settings, size_t n, const double *t, const double *gyr,
                       const double *acc, double *quat, double *bias, const uint32_t *flags, double *work)
{
    const orient_ahrs_settings *st = settings ? settings : &orient_ahrs_default_settings;
    double sig_v = (double)st->acc_dir_noise, sig_b = (double)st->bias_sigma_init;
    if (!(sig_v > 0)) sig_v = 0.005;
    if (!(sig_b > 0)) sig_b = 0.005;
    size_t s = 0;
    for (size_t k = 1; k <= n; k++) {
        if (k == n || (flags[k] & ORIENT_AHRS_GAP)) {
            zero_phase_segment(n, s, k, t, gyr, acc, quat, bias, work, work + 4 * n, work + 7 * n, sig_v, sig_b);
            s = k;
        }
    }
}

size_t orient_offline_work_size(size_t n, orient_mode mode)
{
    /* 9D: forward quaternion 4, U 3, V 1, then the zero-phase stage's, reused by the heading fit's 6 */
    return n * (mode == ORIENT_MODE_9D ? 8 + ZP_WORK : ZP_WORK) * sizeof(double);
}

int orient_offline_run(const orient_ahrs_settings *settings, orient_mode mode, size_t n, const double *t,
                       const double *gyr, const double *acc, const double *mag, double *quat, double *bias,
                       double *std, uint32_t *flags, void *work, size_t work_size)
{
    if (n == 0 || !t || !gyr || !quat || !bias || !std || !flags) return ORIENT_EINVAL;
    if (mode != ORIENT_MODE_6D && mode != ORIENT_MODE_9D) return ORIENT_EINVAL;
    if (work_size < orient_offline_work_size(n, mode) || (work_size && !work)) return ORIENT_EINVAL;
    const int nine = mode == ORIENT_MODE_9D;
    double *wq = nine ? (double *)work : NULL, *wU = nine ? wq + 4 * n : NULL, *wV = nine ? wq + 7 * n : NULL;
    double *ws = nine ? wq + 8 * n : NULL;
    /* The estimator passes run in 6D; in 9D the heading comes from the field in hindsight afterwards. */
    const orient_mode pass_mode = ORIENT_MODE_6D;
    /* The second pass of each direction continues the first one's clock one step after its end, so the estimator
     * sees one increasing stream; orient_ahrs_reset between them forgets the orientation and keeps the bias. */
    double span = t[n - 1] - t[0];
    double shift = span + (n > 1 ? t[1] - t[0] : 1.0);
    if (!isfinite(shift) || !(shift > 0)) shift = 1.0; /* bad times: the estimator flags those rows anyway */

    orient_batch fwd, bwd, bwd_start;
    size_t k;

    /* 1. forward: learn the bias over the whole recording, then the forward estimate with it */
    orient_batch_init(&fwd, settings, pass_mode);
    for (k = 0; k < n; k++) (void)step(&fwd, +1, n, k, 0.0, t, gyr, acc, mag);
    orient_ahrs_reset(&fwd.ahrs);
    double U[3] = {0, 0, 0}, V = 0.0;
    for (k = 0; k < n; k++) {
        orient_batch_row r = step(&fwd, +1, n, k, shift, t, gyr, acc, mag);
        quat[4 * k + 0] = (double)r.q.w;
        quat[4 * k + 1] = (double)r.q.x;
        quat[4 * k + 2] = (double)r.q.y;
        quat[4 * k + 3] = (double)r.q.z;
        bias[3 * k + 0] = (double)r.bias.x;
        bias[3 * k + 1] = (double)r.bias.y;
        bias[3 * k + 2] = (double)r.bias.z;
        std[2 * k + 0] = (double)r.incl_std;
        std[2 * k + 1] = (double)r.heading_std;
        flags[k] = r.flags;
        if (nine) {
            /* the heading drift's regressors: U = integral of the body's up, V = integral of up . bias estimate */
            double dt = (k > 0 && !(r.flags & (ORIENT_AHRS_GAP | ORIENT_AHRS_BAD_INPUT))) ? t[k] - t[k - 1] : 0.0;
            if (!(dt > 0) || !isfinite(dt)) dt = 0.0;
            dq qf = dq_load(quat + 4 * k), qc = dq_conj(qf);
            double u[3];
            static const double ez[3] = {0.0, 0.0, 1.0};
            dq_rotate(qc, ez, u);
            for (size_t j = 0; j < 3; j++) U[j] += u[j] * dt;
            V += (u[0] * bias[3 * k] + u[1] * bias[3 * k + 1] + u[2] * bias[3 * k + 2]) * dt;
            for (size_t j = 0; j < 4; j++) wq[4 * k + j] = quat[4 * k + j];
            for (size_t j = 0; j < 3; j++) wU[3 * k + j] = U[j];
            wV[k] = V;
        }
    }
    /* 2. backward: the same, time reversed (k = n-1 .. 0) */
    orient_batch_init(&bwd, settings, pass_mode);
    for (k = n; k-- > 0;) (void)step(&bwd, -1, n, k, 0.0, t, gyr, acc, mag);
    orient_ahrs_reset(&bwd.ahrs);
    bwd_start = bwd;

    /* 3. the backward heading's offset from the forward one (6D passes have no common heading reference): the
     * circular mean of their difference over the rows both are initialized, weighted by the heading variances */
    orient_quat align = orient_quat_identity();
    {
        double sc = 0.0, ss = 0.0;
        for (k = n; k-- > 0;) {
            orient_batch_row r = step(&bwd, -1, n, k, shift, t, gyr, acc, mag);
            if (!(r.flags & ORIENT_AHRS_INITIALIZED) || !(flags[k] & ORIENT_AHRS_INITIALIZED)) continue;
            orient_quat qf = orient_quat_make((orient_real)quat[4 * k], (orient_real)quat[4 * k + 1],
                                              (orient_real)quat[4 * k + 2], (orient_real)quat[4 * k + 3]);
            double a = twist_angle(orient_quat_mul(qf, orient_quat_conj(r.q)));
            double wgt = 1.0 / (var_of(std[2 * k + 1]) + var_of((double)r.heading_std));
            sc += wgt * cos(a);
            ss += wgt * sin(a);
        }
        if (sc * sc + ss * ss > 0) {
            double a = atan2(ss, sc);
            align = orient_quat_make((orient_real)cos(a / 2), 0, 0, (orient_real)sin(a / 2));
        }
        bwd = bwd_start;
    }

    /* 4. the join, row by row as the backward estimate arrives */
    for (k = n; k-- > 0;) {
        orient_batch_row r = step(&bwd, -1, n, k, shift, t, gyr, acc, mag);
        uint32_t ff = flags[k];
        int f_ok = (ff & ORIENT_AHRS_INITIALIZED) != 0, b_ok = (r.flags & ORIENT_AHRS_INITIALIZED) != 0;
        flags[k] = ff | (r.flags & STATE_FLAGS);
        if (!b_ok) continue; /* the forward row stands */
        orient_quat qb = orient_quat_normalize(orient_quat_mul(align, r.q));
        double vib = var_of((double)r.incl_std), vhb = var_of((double)r.heading_std);
        double bb[3] = {-(double)r.bias.x, -(double)r.bias.y, -(double)r.bias.z}; /* reversed time: -bias */
        if (!f_ok) {
            quat[4 * k + 0] = (double)qb.w;
            quat[4 * k + 1] = (double)qb.x;
            quat[4 * k + 2] = (double)qb.y;
            quat[4 * k + 3] = (double)qb.z;
            for (size_t j = 0; j < 3; j++) bias[3 * k + j] = bb[j];
            std[2 * k + 0] = sqrt(vib);
            std[2 * k + 1] = sqrt(vhb);
            continue;
        }
        orient_quat qf = orient_quat_make((orient_real)quat[4 * k], (orient_real)quat[4 * k + 1],
                                          (orient_real)quat[4 * k + 2], (orient_real)quat[4 * k + 3]);
        double vif = var_of(std[2 * k + 0]), vhf = var_of(std[2 * k + 1]);
        double wi = vif / (vif + vib), wh = vhf / (vhf + vhb); /* share of the backward estimate */
        orient_quat tw, sw;
        twist_swing(orient_quat_mul(qb, orient_quat_conj(qf)), &tw, &sw);
        orient_quat q = orient_quat_mul(orient_quat_pow(tw, (orient_real)wh),
                                        orient_quat_mul(orient_quat_pow(sw, (orient_real)wi), qf));
        q = orient_quat_normalize(q);
        if (orient_quat_dot(q, qf) < 0) q = orient_quat_make(-q.w, -q.x, -q.y, -q.z); /* the forward's sign */
        quat[4 * k + 0] = (double)q.w;
        quat[4 * k + 1] = (double)q.x;
        quat[4 * k + 2] = (double)q.y;
        quat[4 * k + 3] = (double)q.z;
        for (size_t j = 0; j < 3; j++) bias[3 * k + j] = (1.0 - wi) * bias[3 * k + j] + wi * bb[j];
        /* the two passes share every accelerometer sample, so their errors are not independent: the joined std is
         * the weighted sum of theirs (full correlation), not sqrt(var_f var_b / (var_f + var_b)) */
        std[2 * k + 0] = (1.0 - wi) * sqrt(vif) + wi * sqrt(vib);
        std[2 * k + 1] = (1.0 - wh) * sqrt(vhf) + wh * sqrt(vhb);
    }
    /* 5. the inclination in hindsight: zero-phase (see zero_phase) */
    if (acc) zero_phase(settings, n, t, gyr, acc, quat, bias, flags, (double *)work + (nine ? 8 * n : 0));
    if (nine) heading_in_hindsight(settings, n, t, gyr, acc, mag, quat, bias, std, flags, wq, wU, wV, ws);
    return ORIENT_OK;
}
