/* SPDX-License-Identifier: MIT */
/*
 * trace.h - strict reader of Orient trace files (../shared/CONVENTIONS.md, "Trace files").
 *
 * Columns are found by name in any order; t, gx..gz, ax..az are required; mx..mz, qw..qz and moving are optional.
 * An empty field or "nan" means "not measured at this sample". A malformed file (missing required column, wrong
 * column count, text in a number, non-increasing t, infinite value) is an error naming the file, the line and the
 * problem: orient_trace_next returns -1 and orient_trace_error() gives the one-line message.
 *
 * Decisions the conventions leave open (documented here, tested in tests/c/test_trace.c):
 *  - A file with a header row and no samples is valid: zero samples. A file with no header row (empty, or only
 *    '#' lines) is an error.
 *  - '#' lines are metadata only before the header (blank lines there are skipped); "# rate_hz: X" must hold a
 *    positive number (text after the number is a comment), "# frame: F" must be ENU (data in another frame would
 *    be read silently wrong). Other keys are ignored.
 *  - A UTF-8 byte-order mark at the start and CRLF line ends are accepted; header names may be surrounded by
 *    blanks (not quoted: a quoted name is an unknown column; an empty name too). A known name twice, more than
 *    ORIENT_TRACE_MAX_COLUMNS columns, and a partial optional group (mx without my, say) are errors.
 *  These choices match host/src/orient/trace.py (the Python reader), except where noted in tests/c/test_trace.c.
 *  - A sensor group (gx,gy,gz), (ax,ay,az), (mx,my,mz), (qw..qz) is all present or all empty at a row; a partial
 *    group is an error. t must be present and finite at every row and strictly increase.
 *  - Values: decimal numbers (strtod syntax in the C locale, but no hex floats), blanks around a field allowed;
 *    "nan" in any case (optionally signed, no "nan(...)") is "not measured". +-Inf, values out of range (e.g.
 *    1e999, or beyond float range in the single-precision build) and any trailing text are errors. A truth
 *    quaternion whose norm is off 1 by more than ORIENT_TRACE_TRUTH_NORM_TOL is an error (it is not a rotation).
 *    moving is 0 or 1 (empty = unknown, -1).
 *  - A blank line is allowed only at the end of the file; one followed by more data is an error.
 *  - A line longer than ORIENT_TRACE_MAX_LINE bytes, or containing a NUL byte, is an error.
 * After an error every further orient_trace_next returns -1 with the same message.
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
    int moving;          /* 1/0 from the moving column, -1 when the trace has none (or the field is empty) */
} orient_trace_sample;

#define ORIENT_TRACE_MAX_COLUMNS 64
#define ORIENT_TRACE_ERROR_LEN 512
#define ORIENT_TRACE_MAX_LINE 4096      /* bytes per line, without the line end */
#define ORIENT_TRACE_TRUTH_NORM_TOL 1e-3 /* |norm(q) - 1| allowed for a truth quaternion (as orient.trace) */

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
    char *buf;                            /* read buffer (malloc'd by the hosted reader) */
    size_t bufcap;
    size_t buflen, bufpos;                /* valid bytes in buf, start of the next unread line */
    bool eof;                             /* fp has reached its end; buf holds the rest */
    bool failed;                          /* an error happened; error[] says what */
    long blank_line;                      /* first blank data line not yet followed by data, 0 if none */
} orient_trace;

/* Open a trace ("-" = stdin) and parse metadata and header. Returns 0, or -1 with orient_trace_error set. */
int orient_trace_open(orient_trace *tr, const char *path);
/* The same on a stream the caller owns (not closed by orient_trace_close); name is used in messages. */
int orient_trace_open_stream(orient_trace *tr, FILE *fp, const char *name);
/* Next sample: 1 = got one, 0 = end of file, -1 = error (orient_trace_error says what and where). */
int orient_trace_next(orient_trace *tr, orient_trace_sample *s);
const char *orient_trace_error(const orient_trace *tr);
void orient_trace_close(orient_trace *tr);

#endif
