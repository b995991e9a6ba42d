/* SPDX-License-Identifier: MIT */
/*
 * trace.c - strict, one-pass reader of Orient trace files (see trace.h for the decisions it makes).
 *
 * Reads the file in large blocks and splits lines in place, so a BROAD trial (57,000 rows) parses in a few tens
 * of milliseconds; numbers go through a correctly rounded fast path for short decimals, else strtod (C locale).
 * Every error is one line: "FILE:LINE: problem".
 */
/* Large-file interfaces on 32-bit systems (armhf): a trace may exceed 2 GiB, and readdir/open must not fail
 * with EOVERFLOW on a file system with 64-bit inode numbers or directory offsets. */
#define _FILE_OFFSET_BITS 64
#include "trace.h"
#include "csvparse.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum {
    F_T, F_GX, F_GY, F_GZ, F_AX, F_AY, F_AZ, F_MX, F_MY, F_MZ, F_QW, F_QX, F_QY, F_QZ, F_MOVING, F_COUNT
};
static const char *const field_names[F_COUNT] = {"t",  "gx", "gy", "gz", "ax", "ay", "az", "mx",
                                                 "my", "mz", "qw", "qx", "qy", "qz", "moving"};

#define CHUNK ((size_t)1 << 16)

#if ORIENT_DOUBLE
#define REAL_MAX DBL_MAX
#else
#define REAL_MAX ((double)FLT_MAX)
#endif

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static int fail(orient_trace *tr, const char *fmt, ...)
{
    int n;
    va_list ap;
    if (tr->failed) return -1; /* keep the first message */
    n = snprintf(tr->error, sizeof tr->error, "%s:%ld: ", tr->path, tr->line);
    if (n < 0) n = 0;
    if ((size_t)n < sizeof tr->error) {
        va_start(ap, fmt);
        vsnprintf(tr->error + n, sizeof tr->error - (size_t)n, fmt, ap);
        va_end(ap);
    }
    tr->failed = true;
    return -1;
}

/* Quote at most 40 bytes of a field in a message, so a huge field does not flood the one-line message. */
static const char *shown(const char *s, char out[64])
{
    size_t n = strlen(s), i;
    if (n > 40) {
        memcpy(out, s, 37);
        memcpy(out + 37, "...", 4);
    } else {
        memcpy(out, s, n + 1);
    }
    /* Control bytes (a lone CR, escape sequences in a binary file) would break the one-line message. */
    for (i = 0; out[i]; i++)
        if ((unsigned char)out[i] < 0x20 || out[i] == 0x7f) out[i] = '?';
    return out;
}

/*
 * Next line into *line (NUL-terminated, CR/LF stripped, inside tr->buf). 1 = a line, 0 = end of file,
 * -1 = error (read error, over-long line, NUL byte).
 */
static int read_line(orient_trace *tr, char **line, size_t *len)
{
    for (;;) {
        size_t avail = tr->buflen - tr->bufpos;
        char *start = tr->buf + tr->bufpos;
        char *nl = avail ? memchr(start, '\n', avail) : NULL;
        size_t n;
        if (nl || (tr->eof && avail > 0)) {
            n = nl ? (size_t)(nl - start) : avail;
            tr->line++;
            if (n > ORIENT_TRACE_MAX_LINE)
                return fail(tr, "line is longer than %d bytes", ORIENT_TRACE_MAX_LINE);
            tr->bufpos += nl ? n + 1 : n;
            start[n] = '\0'; /* overwrites '\n', or the spare byte after the buffer's end */
            if (memchr(start, '\0', n))
                return fail(tr, "NUL byte in line (not a text file?)");
            if (n > 0 && start[n - 1] == '\r') start[--n] = '\0';
            *line = start;
            *len = n;
            return 1;
        }
        if (tr->eof) return 0;
        if (avail > ORIENT_TRACE_MAX_LINE) {
            tr->line++;
            return fail(tr, "line is longer than %d bytes", ORIENT_TRACE_MAX_LINE);
        }
        /* Move the partial line to the front and refill. */
        if (tr->bufpos > 0) {
            memmove(tr->buf, start, avail);
            tr->buflen = avail;
            tr->bufpos = 0;
        }
        errno = 0;
        n = fread(tr->buf + tr->buflen, 1, tr->bufcap - tr->buflen, tr->fp);
        tr->buflen += n;
        if (n == 0) {
            if (ferror(tr->fp)) {
                int e = errno;
                tr->line++; /* the line being read */
                return fail(tr, "read error: %s", e ? strerror(e) : "I/O error");
            }
            tr->eof = true;
        }
    }
}

static char *trim(char *s)
{
    char *e;
    while (*s == ' ' || *s == '\t') s++;
    e = s + strlen(s);
    while (e > s && (e[-1] == ' ' || e[-1] == '\t')) *--e = '\0';
    return s;
}

static bool is_blank(const char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    return *s == '\0';
}

/* "# key: value" metadata. Only rate_hz and frame have meaning to the reader. */
static int parse_meta(orient_trace *tr, char *text)
{
    char *colon = strchr(text, ':');
    char *key, *val, *end;
    char tmp[64];
    if (!colon) return 0; /* a plain comment */
    *colon = '\0';
    key = trim(text);
    val = trim(colon + 1);
    if (strcmp(key, "rate_hz") == 0) {
        double r;
        errno = 0;
        r = strtod(val, &end);
        /* Text after the number (a comment such as "(nominal)") is allowed once separated by a blank. */
        if (end == val || errno == ERANGE || !isfinite(r) || r <= 0.0 ||
            (*end != '\0' && *end != ' ' && *end != '\t'))
            return fail(tr, "metadata rate_hz: '%s' is not a positive number", shown(val, tmp));
        tr->rate_hz = r;
    } else if (strcmp(key, "frame") == 0) {
        if (strcmp(val, "ENU") != 0)
            return fail(tr, "metadata frame: '%s' is not supported (traces are ENU, CONVENTIONS.md)",
                        shown(val, tmp));
    }
    return 0;
}

static int parse_header(orient_trace *tr, char *line)
{
    int seen[F_COUNT];
    int i, c = 0;
    char *p = line;
    char hdr[64];
    shown(line, hdr); /* before the split below cuts it at the first comma */
    for (i = 0; i < F_COUNT; i++) seen[i] = -1;
    for (;;) {
        char *comma = strchr(p, ',');
        char *name;
        int f = -1;
        if (comma) *comma = '\0';
        if (c >= ORIENT_TRACE_MAX_COLUMNS)
            return fail(tr, "header has more than %d columns", ORIENT_TRACE_MAX_COLUMNS);
        name = trim(p);
        for (i = 0; i < F_COUNT; i++)
            if (strcmp(name, field_names[i]) == 0) f = i;
        if (f >= 0) { /* an empty or unknown name is an ignored column (as orient.trace) */
            if (seen[f] >= 0) return fail(tr, "header names column '%s' twice", field_names[f]);
            seen[f] = c;
        }
        tr->col[c++] = (signed char)f;
        if (!comma) break;
        p = comma + 1;
    }
    tr->ncols = c;
    for (i = F_T; i <= F_AZ; i++)
        if (seen[i] < 0)
            return fail(tr, "header: required column '%s' is missing (need t,gx,gy,gz,ax,ay,az; header is '%s')",
                        field_names[i], hdr);
    /* Optional groups come whole or not at all. */
    {
        static const int groups[2][2] = {{F_MX, F_MZ}, {F_QW, F_QZ}};
        int g;
        for (g = 0; g < 2; g++) {
            int lo = groups[g][0], hi = groups[g][1], have = 0;
            for (i = lo; i <= hi; i++) have += seen[i] >= 0;
            if (have != 0 && have != hi - lo + 1) {
                for (i = lo; i <= hi; i++)
                    if (seen[i] < 0)
                        return fail(tr, "header: column '%s' is missing (the %s columns come together)",
                                    field_names[i], g == 0 ? "mx,my,mz" : "qw,qx,qy,qz");
            }
        }
    }
    tr->has_mag_cols = seen[F_MX] >= 0;
    tr->has_truth_cols = seen[F_QW] >= 0;
    tr->has_moving_col = seen[F_MOVING] >= 0;
    return 0;
}

static void reset(orient_trace *tr)
{
    memset(tr, 0, sizeof *tr);
    tr->last_t = -(double)INFINITY; /* INFINITY is a float constant */
}

static int start(orient_trace *tr)
{
    char *line;
    size_t len;
    int r;
    tr->bufcap = CHUNK;
    tr->buf = malloc(tr->bufcap + 1); /* +1: room for the NUL after a last line without '\n' */
    if (!tr->buf) return fail(tr, "out of memory");
    for (;;) {
        r = read_line(tr, &line, &len);
        if (r < 0) return -1;
        if (r == 0) {
            tr->line++; /* the line where the header was expected */
            return fail(tr, "no header row (empty file, or only '#' lines)");
        }
        if (tr->line == 1 && len >= 3 && memcmp(line, "\xEF\xBB\xBF", 3) == 0) line += 3; /* UTF-8 BOM */
        if (line[0] == '#') {
            if (parse_meta(tr, line + 1) < 0) return -1;
            continue;
        }
        if (is_blank(line)) continue; /* as orient.trace: blank lines before the header are skipped */
        return parse_header(tr, line);
    }
}

int orient_trace_open_stream(orient_trace *tr, FILE *fp, const char *name)
{
    reset(tr);
    snprintf(tr->path, sizeof tr->path, "%s", name ? name : "<stream>");
    tr->fp = fp;
    tr->own_fp = false;
    if (!fp) return fail(tr, "no stream");
    return start(tr);
}

int orient_trace_open(orient_trace *tr, const char *path)
{
    reset(tr);
    if (!path) path = "-";
    if (strcmp(path, "-") == 0) {
        snprintf(tr->path, sizeof tr->path, "<stdin>");
        tr->fp = stdin;
        tr->own_fp = false;
    } else {
        snprintf(tr->path, sizeof tr->path, "%s", path);
        errno = 0;
        tr->fp = fopen(path, "rb");
        if (!tr->fp) {
            int e = errno;
            tr->failed = true;
            snprintf(tr->error, sizeof tr->error, "%s: cannot open: %s", tr->path, e ? strerror(e) : "failed");
            return -1;
        }
        tr->own_fp = true;
    }
    return start(tr);
}

/* One numeric field. 1 = a value in *v, 0 = not measured (empty or nan), -1 = error. */
static int parse_number(orient_trace *tr, int col, char *field, double *v)
{
    char *s = trim(field), *end;
    char tmp[64];
    double x;
    if (*s == '\0') return 0;
    if (orient_csv_decimal(s, strlen(s), &x) == 1) { /* the one decimal parser, shared with orient.csvio */
        if (col != F_T && fabs(x) > REAL_MAX)
            return fail(tr, "column '%s': '%s' is out of range", field_names[col], shown(s, tmp));
        *v = x;
        return 1;
    }
    errno = 0;
    x = strtod(s, &end);
    /* Decimal only: strtod would also take hex floats ("0x1p3"), which the Python reader (orient.trace) and
     * spreadsheets do not, and one file must read the same everywhere. */
    if (end == s || *end != '\0' || strpbrk(s, "xX") != NULL)
        return fail(tr, "column '%s': '%s' is not a number", field_names[col], shown(s, tmp));
    if (isnan(x)) {
        /* Only a plain (signed) "nan" in any case, as the Python reader: strtod also takes "nan(chars)". */
        const char *q = s + (*s == '-' || *s == '+');
        if ((q[0] | 0x20) == 'n' && (q[1] | 0x20) == 'a' && (q[2] | 0x20) == 'n' && q[3] == '\0') return 0;
        return fail(tr, "column '%s': '%s' is not a number", field_names[col], shown(s, tmp));
    }
    if (errno == ERANGE && fabs(x) > 1.0) /* overflow: strtod gives HUGE_VAL; underflow to ~0 is fine */
        return fail(tr, "column '%s': '%s' is out of range", field_names[col], shown(s, tmp));
    if (isinf(x)) return fail(tr, "column '%s': '%s' is infinite", field_names[col], shown(s, tmp));
    if (col != F_T && fabs(x) > REAL_MAX)
        return fail(tr, "column '%s': '%s' is out of range", field_names[col], shown(s, tmp));
    *v = x;
    return 1;
}

/* All three (or four) fields of a group present, or all empty. */
static int group(orient_trace *tr, const int *have, int lo, int hi, bool *out)
{
    int i, n = 0;
    for (i = lo; i <= hi; i++) n += have[i];
    if (n != 0 && n != hi - lo + 1) {
        for (i = lo; i <= hi; i++)
            if (!have[i])
                return fail(tr, "column '%s' is empty but '%s' is not (a sensor's axes are measured together)",
                            field_names[i], field_names[have[lo] ? lo : hi]);
    }
    *out = n != 0;
    return 0;
}

int orient_trace_next(orient_trace *tr, orient_trace_sample *s)
{
    char *line;
    size_t len;
    double v[F_COUNT];
    int have[F_COUNT];
    int r, c, i;
    char *p;
    if (tr->failed) return -1;
    for (;;) {
        r = read_line(tr, &line, &len);
        if (r < 0) return -1;
        if (r == 0) return 0; /* trailing blank lines are fine */
        if (!is_blank(line)) break;
        if (tr->blank_line == 0) tr->blank_line = tr->line;
    }
    if (tr->blank_line) {
        tr->line = tr->blank_line;
        return fail(tr, "blank line inside the data (a sample row follows it)");
    }
    for (i = 0; i < F_COUNT; i++) have[i] = 0;
    p = line;
    for (c = 0;; c++) {
        char *comma = strchr(p, ',');
        if (comma) *comma = '\0';
        if (c < tr->ncols && tr->col[c] >= 0) {
            int f = tr->col[c];
            r = parse_number(tr, f, p, &v[f]);
            if (r < 0) return -1;
            have[f] = r;
        }
        if (!comma) break;
        p = comma + 1;
    }
    if (c + 1 != tr->ncols) return fail(tr, "row has %d fields, the header has %d", c + 1, tr->ncols);

    if (!have[F_T]) return fail(tr, "column 't' is empty or nan (every row needs a time)");
    if (!(v[F_T] > tr->last_t))
        return fail(tr, "t = %.9g is not after the previous row's t = %.9g (t must increase)", v[F_T], tr->last_t);
    memset(s, 0, sizeof *s);
    if (group(tr, have, F_GX, F_GZ, &s->has_gyr) < 0 || group(tr, have, F_AX, F_AZ, &s->has_acc) < 0 ||
        group(tr, have, F_MX, F_MZ, &s->has_mag) < 0 || group(tr, have, F_QW, F_QZ, &s->has_truth) < 0)
        return -1;
    s->t = v[F_T];
    if (s->has_gyr) {
        s->gyr.x = (orient_real)v[F_GX];
        s->gyr.y = (orient_real)v[F_GY];
        s->gyr.z = (orient_real)v[F_GZ];
    }
    if (s->has_acc) {
        s->acc.x = (orient_real)v[F_AX];
        s->acc.y = (orient_real)v[F_AY];
        s->acc.z = (orient_real)v[F_AZ];
    }
    if (s->has_mag) {
        s->mag.x = (orient_real)v[F_MX];
        s->mag.y = (orient_real)v[F_MY];
        s->mag.z = (orient_real)v[F_MZ];
    }
    if (s->has_truth) {
        double n = sqrt(v[F_QW] * v[F_QW] + v[F_QX] * v[F_QX] + v[F_QY] * v[F_QY] + v[F_QZ] * v[F_QZ]);
        if (!(fabs(n - 1.0) <= ORIENT_TRACE_TRUTH_NORM_TOL))
            return fail(tr, "truth quaternion (qw,qx,qy,qz) has norm %.6g, not 1", n);
        s->truth.w = (orient_real)v[F_QW];
        s->truth.x = (orient_real)v[F_QX];
        s->truth.y = (orient_real)v[F_QY];
        s->truth.z = (orient_real)v[F_QZ];
    }
    s->moving = -1;
    if (have[F_MOVING]) {
        if (v[F_MOVING] == 0.0) {
            s->moving = 0;
        } else if (v[F_MOVING] == 1.0) {
            s->moving = 1;
        } else {
            return fail(tr, "column 'moving': %.9g is not 0 or 1", v[F_MOVING]);
        }
    }
    tr->last_t = s->t;
    tr->nsamples++;
    return 1;
}

const char *orient_trace_error(const orient_trace *tr)
{
    return tr->failed ? tr->error : "";
}

void orient_trace_close(orient_trace *tr)
{
    if (tr->own_fp && tr->fp) fclose(tr->fp);
    free(tr->buf);
    tr->fp = NULL;
    tr->own_fp = false;
    tr->buf = NULL;
    tr->bufcap = tr->buflen = tr->bufpos = 0;
}
