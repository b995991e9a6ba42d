/* SPDX-License-Identifier: MIT */
/*
 * replay.c - `orientd --replay TRACE|- [--mode gyro|6d|9d] [--integrator euler|exp|exp-coning]
 *            [--latency S] [--set NAME=VALUE]... [--offline]` (--set: any estimator setting by name, see ahrs_params.h;
 *            --offline: the forward-backward estimate of the whole trace, orient/offline.h, same output format)
 *
 * Runs the estimator over a trace (../shared/CONVENTIONS.md, "Replay contract") and writes CSV to stdout:
 *   t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags
 * exactly one row per input sample, in input order; q is body->world ENU, scalar first; b the gyro bias
 * estimate (rad/s); the standard deviations are in rad; flags are the ORIENT_AHRS_* bits of that sample.
 * A bad trace gives one line on stderr and exit status 1; bad arguments exit status 2.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "orient/ahrs.h"
#include "orient/batch.h"
#include "orient/error.h"
#include "orient/offline.h"
#include "ahrs_params.h"
#include "replay.h"
#include "trace.h"

static int usage(const char *why)
{
    fprintf(stderr,
            "orientd: %s\nusage: orientd --replay TRACE|- [--mode gyro|6d|9d] [--integrator euler|exp|exp-coning] "
            "[--latency S] [--set NAME=VALUE]... [--offline]\n",
            why);
    return 2;
}

/* Fixed-point decimal writer: printf's %g dominated the run time (57,000 rows x 10 numbers). Writes x with
 * `dec` decimals; non-finite values (never produced for finite input) are written as nan. */
static char *put_fixed(char *p, double x, int dec)
{
    static const double pow10[] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12};
    if (!(x == x) || x > 1e15 || x < -1e15) { /* NaN or too large for the fixed path */
        return p + sprintf(p, "%.17g", x);
    }
    if (x < 0) {
        *p++ = '-';
        x = -x;
    }
    double scaled = x * pow10[dec] + 0.5;
    unsigned long long v = (unsigned long long)scaled;
    unsigned long long ip = v / (unsigned long long)pow10[dec];
    unsigned long long fp = v % (unsigned long long)pow10[dec];
    char tmp[24];
    int n = 0;
    do {
        tmp[n++] = (char)('0' + (int)(ip % 10));
        ip /= 10;
    } while (ip);
    while (n) {
        *p++ = tmp[--n];
    }
    if (dec > 0) {
        *p++ = '.';
        for (int i = dec - 1; i >= 0; i--) {
            p[i] = (char)('0' + (int)(fp % 10));
            fp /= 10;
        }
        p += dec;
    }
    return p;
}

/* t as written: 16 significant digits below 1e10 s (at least 6 decimals, so a Unix-epoch timestamp keeps better
 * than microsecond resolution; typical values stay short: 0.0035, not 0.0035000000000000001), 17 above. */
static char *put_time(char *p, double t)
{
    return p + snprintf(p, 40, fabs(t) < 1e10 ? "%.16g" : "%.17g", t);
}

/* One output row: t, then the estimate after that sample: v = q (w, x, y, z), bias (3), incl_std, heading_std. */
static void put_row(double t, const double v[9], uint32_t flags)
{
    char line[320], *p = line;
    p = put_time(p, t);
    for (int i = 0; i < 9; i++) {
        *p++ = ',';
        p = put_fixed(p, v[i], i < 4 ? 9 : 7);
    }
    p += snprintf(p, 16, ",%u\n", (unsigned)flags);
    fwrite(line, 1, (size_t)(p - line), stdout);
}

/* --offline: the whole trace into memory (10 doubles per sample, NaN rows where not measured), the forward-backward
 * estimate (orient_offline_run), then the rows. Returns the exit status. */
static int replay_offline(orient_trace *tr, const orient_ahrs_settings *settings, orient_mode mode)
{
    size_t n = 0, cap = 0;
    double *in = NULL; /* per sample: t, gyr 3, acc 3, mag 3 */
    orient_trace_sample s;
    int rc;
    while ((rc = orient_trace_next(tr, &s)) == 1) {
        if (n == cap) {
            size_t nc = cap ? 2 * cap : 4096;
            double *ni = realloc(in, nc * 10 * sizeof(double));
            if (!ni) {
                free(in);
                fprintf(stderr, "orientd: --offline: out of memory at sample %zu of the trace\n", n + 1);
                return 1;
            }
            in = ni;
            cap = nc;
        }
        double *row = in + 10 * n;
        row[0] = s.t;
        const orient_vec3 *v[3] = {s.has_gyr ? &s.gyr : NULL, s.has_acc ? &s.acc : NULL, s.has_mag ? &s.mag : NULL};
        for (int j = 0; j < 3; j++) {
            row[1 + 3 * j] = v[j] ? (double)v[j]->x : (double)NAN;
            row[2 + 3 * j] = v[j] ? (double)v[j]->y : (double)NAN;
            row[3 + 3 * j] = v[j] ? (double)v[j]->z : (double)NAN;
        }
        n++;
    }
    if (rc < 0) {
        free(in);
        fprintf(stderr, "orientd: %s\n", orient_trace_error(tr));
        return 1;
    }
    if (n == 0) {
        free(in);
        return 0; /* a header with no rows: no rows out */
    }
    /* the core takes separate arrays: t[n], gyr/acc/mag[3n], outputs quat[4n], bias[3n], std[2n], flags[n] */
    size_t ws = orient_offline_work_size(n, mode);
    double *t = malloc(n * sizeof(double)), *g = malloc(3 * n * sizeof(double)), *a = malloc(3 * n * sizeof(double)),
           *m = malloc(3 * n * sizeof(double)), *q = malloc(4 * n * sizeof(double)),
           *b = malloc(3 * n * sizeof(double)), *sd = malloc(2 * n * sizeof(double));
    uint32_t *f = malloc(n * sizeof(uint32_t));
    void *w = ws ? malloc(ws) : NULL;
    int status = 0;
    if (!t || !g || !a || !m || !q || !b || !sd || !f || (ws && !w)) {
        fprintf(stderr, "orientd: --offline: out of memory for %zu samples\n", n);
        status = 1;
    } else {
        for (size_t k = 0; k < n; k++) {
            t[k] = in[10 * k];
            for (size_t j = 0; j < 3; j++) {
                g[3 * k + j] = in[10 * k + 1 + j];
                a[3 * k + j] = in[10 * k + 4 + j];
                m[3 * k + j] = in[10 * k + 7 + j];
            }
        }
        if (orient_offline_run(settings, mode, n, t, g, a, m, q, b, sd, f, w, ws) != ORIENT_OK) {
            fprintf(stderr, "orientd: --offline: the estimate failed for %zu samples\n", n);
            status = 1;
        } else {
            for (size_t k = 0; k < n; k++) {
                const double v[9] = {q[4 * k],     q[4 * k + 1], q[4 * k + 2], q[4 * k + 3], b[3 * k],
                                     b[3 * k + 1], b[3 * k + 2], sd[2 * k],    sd[2 * k + 1]};
                put_row(t[k], v, f[k]);
            }
        }
    }
    free(in);
    free(t);
    free(g);
    free(a);
    free(m);
    free(q);
    free(b);
    free(sd);
    free(f);
    free(w);
    return status;
}

int orientd_replay_main(int argc, char **argv)
{
    const char *path = NULL;
    int offline = 0;
    orient_mode mode = ORIENT_MODE_9D;
    orient_ahrs_settings settings = orient_ahrs_default_settings;

    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--replay") == 0) {
            if (i + 1 >= argc) return usage("--replay needs a trace path or -");
            path = argv[++i];
        } else if (strcmp(a, "--mode") == 0) {
            if (i + 1 >= argc) return usage("--mode needs gyro, 6d or 9d");
            const char *m = argv[++i];
            if (strcmp(m, "gyro") == 0) mode = ORIENT_MODE_GYRO;
            else if (strcmp(m, "6d") == 0) mode = ORIENT_MODE_6D;
            else if (strcmp(m, "9d") == 0) mode = ORIENT_MODE_9D;
            else return usage("--mode must be gyro, 6d or 9d");
        } else if (strcmp(a, "--integrator") == 0) {
            if (i + 1 >= argc) return usage("--integrator needs euler, exp or exp-coning");
            const char *m = argv[++i];
            if (strcmp(m, "euler") == 0) settings.integrator = ORIENT_INTEGRATOR_EULER;
            else if (strcmp(m, "exp") == 0) settings.integrator = ORIENT_INTEGRATOR_EXP;
            else if (strcmp(m, "exp-coning") == 0) settings.integrator = ORIENT_INTEGRATOR_EXP_CONING;
            else return usage("--integrator must be euler, exp or exp-coning");
        } else if (strcmp(a, "--latency") == 0) {
            if (i + 1 >= argc) return usage("--latency needs a time in seconds");
            char *end = NULL;
            errno = 0;
            double l = strtod(argv[++i], &end);
            if (errno || end == argv[i] || *end != '\0' || !(l >= 0) || l > 1.0) {
                return usage("--latency must be a number of seconds in [0, 1]");
            }
            settings.latency = (orient_real)l;
        } else if (strcmp(a, "--offline") == 0) {
            offline = 1;
        } else if (strcmp(a, "--set") == 0) {
            if (i + 1 >= argc) return usage("--set needs NAME=VALUE (an estimator setting)");
            char msg[1200];
            if (orientd_ahrs_param_set(&settings, argv[++i], msg, sizeof msg) != 0) return usage(msg);
        } else {
            char msg[160];
            snprintf(msg, sizeof msg, "unknown argument for --replay: %.100s", a);
            return usage(msg);
        }
    }
    if (!path) return usage("--replay needs a trace path or -");
    if (offline && mode == ORIENT_MODE_GYRO) return usage("--offline needs --mode 6d or 9d");

    static orient_trace tr;
    if (orient_trace_open(&tr, path) != 0) {
        fprintf(stderr, "orientd: %s\n", orient_trace_error(&tr));
        orient_trace_close(&tr);
        return 1;
    }
    static char outbuf[1 << 16];
    setvbuf(stdout, outbuf, _IOFBF, sizeof outbuf);
    fputs("t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags\n", stdout);

    if (offline) {
        int st = replay_offline(&tr, &settings, mode);
        orient_trace_close(&tr);
        if (fflush(stdout) != 0) {
            fprintf(stderr, "orientd: writing the output failed: %s\n", strerror(errno));
            return 1;
        }
        return st;
    }
    static orient_batch run; /* the per-sample rule shared with the Python API (orient/batch.h) */
    orient_batch_init(&run, &settings, mode);
    orient_trace_sample s;
    int rc;
    while ((rc = orient_trace_next(&tr, &s)) == 1) {
        orient_batch_row r = orient_batch_step(&run, s.t, s.has_gyr ? &s.gyr : NULL, s.has_acc ? &s.acc : NULL,
                                               s.has_mag ? &s.mag : NULL, s.has_truth ? &s.truth : NULL);
        const double v[9] = {(double)r.q.w,    (double)r.q.x,    (double)r.q.y,    (double)r.q.z,
                             (double)r.bias.x, (double)r.bias.y, (double)r.bias.z, (double)r.incl_std,
                             (double)r.heading_std};
        put_row(s.t, v, r.flags);
    }
    if (rc < 0) {
        fflush(stdout);
        fprintf(stderr, "orientd: %s\n", orient_trace_error(&tr));
        orient_trace_close(&tr);
        return 1;
    }
    orient_trace_close(&tr);
    if (fflush(stdout) != 0) {
        fprintf(stderr, "orientd: writing the output failed: %s\n", strerror(errno));
        return 1;
    }
    return 0;
}
