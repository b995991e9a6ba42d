/* SPDX-License-Identifier: MIT */
/*
 * csvparse.c - numbers and blocks of rows of Orient's CSV dialect (see csvparse.h).
 *
 * orient_csv_decimal is Clinger's fast path (W. D. Clinger, "How to read floating point numbers accurately",
 * PLDI 1990): a decimal whose significant digits make an integer m <= 2^53 is the exact double m, and 10^k is
 * exact for |k| <= 22, so one IEEE multiply or divide gives the correctly rounded value -- the double strtod and
 * Python's float() return. That covers nearly every field Orient writes (printf "%.9g", short repr); the rest of
 * the plain decimals (17-digit repr output, large exponents) go to strtod on a NUL-terminated copy. The fast path
 * needs arithmetic in the type's own precision (FLT_EVAL_METHOD 0: SSE, ARM), else x87 double rounding; without
 * it every number goes to strtod.
 */
#include "csvparse.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TWO53 9007199254740992u /* 2^53 */

#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define CSV_CLINGER 1
#else
#define CSV_CLINGER 0
#endif

#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define CSV_SWAR 1
/* Eight ASCII digits at p (first most significant) to their value: the SWAR steps of fast_float / simdjson. */
static uint64_t eight_digits(const char *p, int *ok)
{
    uint64_t v;
    memcpy(&v, p, 8);
    *ok = (((v & 0xF0F0F0F0F0F0F0F0u) | (((v + 0x0606060606060606u) & 0xF0F0F0F0F0F0F0F0u) >> 4)) ==
           0x3333333333333333u);
    v -= 0x3030303030303030u;
    v = (v * 10u) + (v >> 8);
    v = (((v & 0x000000FF000000FFu) * (100u + ((uint64_t)1000000u << 32))) +
         (((v >> 16) & 0x000000FF000000FFu) * (1u + ((uint64_t)10000u << 32)))) >> 32;
    return v;
}
#else
#define CSV_SWAR 0
#endif

/*
 * The fast path: a plain decimal from p, up to the first byte (before stop) that cannot continue it, with at most
 * 19 digits making m <= 2^53 and a decimal exponent within +-22 (Clinger). 1: *out holds it and *endp points past
 * it; 0: not taken (the caller uses the general path on the whole field).
 */
static int fast_decimal(const char *p, const char *stop, double *out, const char **endp)
{
#if CSV_CLINGER
    static const double p10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                   1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    uint64_t m = 0;
    const char *q;
    long ndig, nfrac = 0;
    int neg = 0, exp10 = 0;
    double x;
    if (p < stop && (*p == '-' || *p == '+')) neg = *p++ == '-';
    q = p;
    while (p < stop && (unsigned)(*p - '0') < 10u) m = m * 10u + (uint64_t)(*p++ - '0');
    ndig = p - q;
    if (p < stop && *p == '.') {
        q = ++p;
#if CSV_SWAR
        while (stop - p >= 8) {
            int ok;
            uint64_t v = eight_digits(p, &ok);
            if (!ok) break;
            m = m * 100000000u + v;
            p += 8;
        }
#endif
        while (p < stop && (unsigned)(*p - '0') < 10u) m = m * 10u + (uint64_t)(*p++ - '0');
        nfrac = p - q;
        ndig += nfrac;
    }
    if (ndig == 0 || ndig > 19) return 0; /* no digits; or m may have wrapped: the general path */
    if (p < stop && (*p | 0x20) == 'e') {
        int e = 0, eneg = 0;
        p++;
        if (p < stop && (*p == '-' || *p == '+')) eneg = *p++ == '-';
        q = p;
        while (p < stop && (unsigned)(*p - '0') < 10u && p - q < 4) e = e * 10 + (*p++ - '0');
        if (p == q || (p < stop && (unsigned)(*p - '0') < 10u)) return 0;
        exp10 = eneg ? -e : e;
    }
    exp10 -= (int)nfrac;
    if (m == 0) {
        x = 0.0;
    } else {
        if (m > TWO53 || exp10 < -22 || exp10 > 22) return 0;
        x = (double)m; /* exact: m <= 2^53 */
        x = exp10 < 0 ? x / p10[-exp10] : x * p10[exp10];
    }
    *out = neg ? -x : x;
    *endp = p;
    return 1;
#else
    (void)p;
    (void)stop;
    (void)out;
    (void)endp;
    return 0;
#endif
}

int orient_csv_decimal(const char *s, size_t n, double *out)
{
    const char *p = s, *end = s + n, *after;
    int any = 0;
    char copy[80];
    char *stop;
    double x;
    if (fast_decimal(s, end, &x, &after) && after == end) {
        *out = x;
        return 1;
    }
    /* The grammar, then strtod (which alone would also take hex, "inf", "nan(...)" and leading blanks). */
    if (p < end && (*p == '-' || *p == '+')) p++;
    for (; p < end && (unsigned)(*p - '0') < 10u; p++) any = 1;
    if (p < end && *p == '.')
        for (p++; p < end && (unsigned)(*p - '0') < 10u; p++) any = 1;
    if (!any) return 0;
    if (p < end && (*p == 'e' || *p == 'E')) {
        const char *d;
        p++;
        if (p < end && (*p == '-' || *p == '+')) p++;
        for (d = p; p < end && (unsigned)(*p - '0') < 10u; p++) {
        }
        if (p == d) return 0;
    }
    if (p != end || n >= sizeof copy) return 0;
    memcpy(copy, s, n);
    copy[n] = '\0';
    errno = 0;
    x = strtod(copy, &stop);
    if (stop != copy + n) return 0;     /* a locale whose decimal point is not '.' */
    if (isinf(x) || isnan(x)) return 0; /* overflow: the caller decides */
    *out = x;
    return 1;
}

/* "nan" in any case, unsigned (what the dialect writes for "not measured"; signed forms go to the caller). */
static int is_nan_text(const char *s, size_t n)
{
    return n == 3 && (s[0] | 0x20) == 'n' && (s[1] | 0x20) == 'a' && (s[2] | 0x20) == 'n';
}

int orient_csv_parse_block(const char *buf, size_t begin, size_t len, int ncols, const int *keep_map, int k,
                           double *out, size_t max_rows, int32_t *ends, int64_t *slow, size_t slow_cap,
                           size_t *nslow, size_t *rows, size_t *err_offset)
{
    const char *p = buf + begin, *stop = buf + begin + len;
    const double not_measured = (double)NAN;
    size_t r = 0, ns = 0;
    int rc = ORIENT_CSV_OK;
    *err_offset = 0;
    if (ncols < 1 || k < 0) {
        *err_offset = begin;
        rc = ORIENT_CSV_BAD_ROW;
        goto done;
    }
    while (p < stop) {
        const char *row = p;
        double *o = out + r * (size_t)k;
        int j;
        if (r == max_rows) {
            *err_offset = (size_t)(row - buf);
            rc = ORIENT_CSV_BAD_ROW;
            goto done;
        }
        for (j = 0; j < ncols; j++) {
            const char *f = p, *after;
            int m = keep_map[j];
            double x;
            if (m >= 0 && fast_decimal(p, stop, &x, &after) && after < stop && (*after == ',' || *after == '\n')) {
                p = after; /* the common case: one pass, the value is x */
                if ((*p == '\n') != (j == ncols - 1)) {
                    *err_offset = (size_t)(row - buf);
                    rc = ORIENT_CSV_BAD_ROW;
                    goto done;
                }
                if (ends) ends[r * (size_t)ncols + (size_t)j] = (int32_t)(p - buf);
                o[m] = x;
                p++;
                continue;
            }
            p = f;
            while (p < stop && *p != ',' && *p != '\n') p++;
            /* the last field ends the line, the others end at a ',' */
            if (p == stop || (*p == '\n') != (j == ncols - 1)) {
                *err_offset = (size_t)(row - buf);
                rc = ORIENT_CSV_BAD_ROW;
                goto done;
            }
            if (ends) ends[r * (size_t)ncols + (size_t)j] = (int32_t)(p - buf);
            if (m >= 0) {
                size_t n = (size_t)(p - f);
                if (n == 0 || is_nan_text(f, n)) {
                    o[m] = not_measured;
                } else if (!orient_csv_decimal(f, n, &o[m])) {
                    o[m] = not_measured;
                    if (ns == slow_cap) {
                        rc = ORIENT_CSV_SLOW_FULL;
                        goto done;
                    }
                    slow[ns++] = (int64_t)(r * (size_t)k + (size_t)m);
                }
            }
            p++; /* past the ',' or '\n' */
        }
        r++;
    }
done:
    *rows = r;
    *nslow = ns;
    return rc;
}

size_t orient_csv_count_lines(const char *buf, size_t len)
{
    const char *p = buf, *end = buf + len;
    size_t n = 0;
    while (p < end) {
        const char *nl = (const char *)memchr(p, '\n', (size_t)(end - p));
        if (!nl) break;
        n++;
        p = nl + 1;
    }
    return n;
}
