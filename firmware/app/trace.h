/*
 * trace.h - strict reader of Orient trace files (../shared/CONVENTIONS.md, "Trace files").
 *
 * Columns are found by name in any order; t, gx..gz, ax..az are required; mx..mz, qw..qz and moving are optional.
 * An empty field or "nan" means "not measured at this sample". A malformed file (missing required column, wrong
 * column count, text in a number, non-increasing t, infinite value) is an error naming the file, the line and the
 * problem: orient_trace_next returns -1 and orient_trace_error() gives the one-line message.
 */
#ifndef ORIENT_TRACE_H
#define ORIENT_TRACE_H

#include <stdbool.h>
#include <stdio.h>
#include "orient/types.h"

typedef struct {
    double t;            /* s */
    orient_vec3 gyr;     /* rad/s */
    orient_vec3 acc;     /* m/s^2 */
    orient_vec3 mag;     /* uT, valid where has_mag */
    orient_quat truth;   /* body->world ENU, valid where has_truth */
    bool has_gyr;        /* false where the gyro fields are empty/nan */
    bool has_acc;        /* false where the accelerometer fields are empty/nan */
    bool has_mag;
    bool has_truth;
    int moving;          /* 1/0 from the moving column, -1 when the trace has none */
} orient_trace_sample;

#define ORIENT_TRACE_MAX_COLUMNS 64
#define ORIENT_TRACE_ERROR_LEN 512

typedef struct {
    FILE *fp;
    bool own_fp;
    char path[256];
    long line;                            /* line number of the last line read (1-based) */
    int ncols;
    signed char col[ORIENT_TRACE_MAX_COLUMNS]; /* per input column: which field it fills, or -1 */
    bool has_mag_cols, has_truth_cols, has_moving_col;
    double rate_hz;                       /* from "# rate_hz:" metadata, 0 if absent */
    double last_t;
    long nsamples;
    char error[ORIENT_TRACE_ERROR_LEN];
    char *buf;                            /* line buffer (malloc'd by the hosted reader) */
    size_t bufcap;
} orient_trace;

/* Open a trace ("-" = stdin) and parse metadata and header. Returns 0, or -1 with orient_trace_error set. */
int orient_trace_open(orient_trace *tr, const char *path);
/* Next sample: 1 = got one, 0 = end of file, -1 = error (orient_trace_error says what and where). */
int orient_trace_next(orient_trace *tr, orient_trace_sample *s);
const char *orient_trace_error(const orient_trace *tr);
void orient_trace_close(orient_trace *tr);

#endif
