/* SPDX-License-Identifier: MIT */
/*
 * tests/mcu/trace_9d.c - the 9D estimator over a recorded trace: the same program built for the host and for the
 * Cortex-M4F (run under qemu-system-arm, files through semihosting), so scripts/cross.sh m4f can compare the two.
 *
 *   trace_9d TRACE OUT     reads TRACE (../shared/CONVENTIONS.md trace format, firmware/app/trace.c), writes OUT:
 *                          t,qw,qx,qy,qz,flags - one row per sample, quaternions with 9 significant digits (every
 *                          float exactly), flags the ORIENT_AHRS_* bits of that sample.
 * The samples go through orient_ahrs_update_dt, the float-dt entry point an MCU uses (no double arithmetic in the
 * core); dt is the difference of the trace's timestamps. A sample without a gyroscope reading is not given to the
 * estimator: its row repeats the estimate, flagged ORIENT_AHRS_BAD_INPUT (the replay rule, orient/batch.h).
 * Exit status: 0 done, 1 a bad trace or an output error (one line on stderr), 2 usage.
 */
#include <stdio.h>

#include "orient/ahrs.h"
#include "trace.h"

int main(int argc, char **argv)
{
    static orient_ahrs ahrs; /* static: the state is a few KiB; the MCU's stack need not hold it */
    static orient_trace tr;
    orient_trace_sample s;
    FILE *out;
    double t_prev = 0.0;
    long n = 0, n_mag = 0;
    int r;
    uint32_t flags;
    orient_quat q = {1, 0, 0, 0};
    if (argc != 3) {
        fprintf(stderr, "usage: trace_9d TRACE OUT\n");
        return 2;
    }
    if (orient_trace_open(&tr, argv[1]) != 0) {
        fprintf(stderr, "trace_9d: %s\n", orient_trace_error(&tr));
        return 1;
    }
    out = fopen(argv[2], "w");
    if (!out) {
        fprintf(stderr, "trace_9d: cannot write %s\n", argv[2]);
        orient_trace_close(&tr);
        return 1;
    }
    orient_ahrs_init(&ahrs, &orient_ahrs_default_settings, ORIENT_MODE_9D);
    fputs("t,qw,qx,qy,qz,flags\n", out);
    while ((r = orient_trace_next(&tr, &s)) == 1) {
        if (s.has_gyr) {
            orient_real dt = n == 0 ? (orient_real)0 : (orient_real)(s.t - t_prev);
            flags = orient_ahrs_update_dt(&ahrs, dt, s.gyr, s.has_acc ? &s.acc : NULL, s.has_mag ? &s.mag : NULL);
            q = orient_ahrs_quat(&ahrs);
            t_prev = s.t;
            n++;
            n_mag += s.has_mag;
        } else {
            flags = orient_ahrs_flags(&ahrs) | ORIENT_AHRS_BAD_INPUT;
        }
        fprintf(out, "%.17g,%.9g,%.9g,%.9g,%.9g,%lu\n", s.t, (double)q.w, (double)q.x, (double)q.y, (double)q.z,
                (unsigned long)flags);
    }
    if (r < 0) {
        fprintf(stderr, "trace_9d: %s\n", orient_trace_error(&tr));
        fclose(out);
        orient_trace_close(&tr);
        return 1;
    }
    orient_trace_close(&tr);
    if (fclose(out) != 0) {
        fprintf(stderr, "trace_9d: error writing %s\n", argv[2]);
        return 1;
    }
    printf("trace_9d: %ld samples (%ld with magnetometer), final q = (%.6f, %.6f, %.6f, %.6f)\n", n, n_mag,
           (double)q.w, (double)q.x, (double)q.y, (double)q.z);
    return 0;
}
