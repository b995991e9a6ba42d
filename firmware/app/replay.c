/* SPDX-License-Identifier: MIT */
/*
 * replay.c - `orientd --replay TRACE|- [--mode gyro|6d|9d] [--integrator euler|exp|exp-coning] [--max-gap S]
 *            [--latency S] [--set NAME=VALUE]...` (--set: any estimator setting by name, see ahrs_params.h)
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
#include "ahrs_params.h"
#include "replay.h"
#include "trace.h"

static int usage(const char *why)
{
    fprintf(stderr,
            "orientd: %s\nusage: orientd --replay TRACE|- [--mode gyro|6d|9d] [--integrator euler|exp|exp-coning] "
            "[--max-gap S] [--latency S] [--set NAME=VALUE]...\n",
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

int orientd_replay_main(int argc, char **argv)
{
    const char *path = NULL;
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
        } else if (strcmp(a, "--max-gap") == 0) {
            if (i + 1 >= argc) return usage("--max-gap needs a time in seconds");
            char *end = NULL;
            errno = 0;
            double g = strtod(argv[++i], &end);
            if (errno || end == argv[i] || *end != '\0' || !(g > 0) || g > 1e9) {
                return usage("--max-gap must be a positive number of seconds");
            }
            settings.max_gap = g;
        } else if (strcmp(a, "--latency") == 0) {
            if (i + 1 >= argc) return usage("--latency needs a time in seconds");
            char *end = NULL;
            errno = 0;
            double l = strtod(argv[++i], &end);
            if (errno || end == argv[i] || *end != '\0' || !(l >= 0) || l > 1.0) {
                return usage("--latency must be a number of seconds in [0, 1]");
            }
            settings.latency = (orient_real)l;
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

    static orient_trace tr;
    if (orient_trace_open(&tr, path) != 0) {
        fprintf(stderr, "orientd: %s\n", orient_trace_error(&tr));
        orient_trace_close(&tr);
        return 1;
    }
    static char outbuf[1 << 16];
    setvbuf(stdout, outbuf, _IOFBF, sizeof outbuf);
    fputs("t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags\n", stdout);

    static orient_batch run; /* the per-sample rule shared with the Python API (orient/batch.h) */
    orient_batch_init(&run, &settings, mode);
    orient_trace_sample s;
    int rc;
    while ((rc = orient_trace_next(&tr, &s)) == 1) {
        orient_batch_row r = orient_batch_step(&run, s.t, s.has_gyr ? &s.gyr : NULL, s.has_acc ? &s.acc : NULL,
                                               s.has_mag ? &s.mag : NULL, s.has_truth ? &s.truth : NULL);
        char line[320], *p = line;
        p = put_time(p, s.t);
        const double v[8] = {(double)r.q.w, (double)r.q.x, (double)r.q.y, (double)r.q.z,
                             (double)r.bias.x, (double)r.bias.y, (double)r.bias.z, (double)r.incl_std};
        for (int i = 0; i < 8; i++) {
            *p++ = ',';
            p = put_fixed(p, v[i], i < 4 ? 9 : 7);
        }
        *p++ = ',';
        p = put_fixed(p, (double)r.heading_std, 7);
        p += snprintf(p, 16, ",%u\n", (unsigned)r.flags);
        fwrite(line, 1, (size_t)(p - line), stdout);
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
