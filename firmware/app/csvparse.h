/* SPDX-License-Identifier: MIT */
/*
 * csvparse.h - the number and block parser of Orient's CSV dialect (../shared/CONVENTIONS.md, "Trace files"),
 * shared by the firmware's trace reader (trace.c) and the Python reader's fast path (orient.csvio, through the
 * orient_capi shared library and ctypes).
 *
 * Values are exactly what Python's float() gives for the same text (correctly rounded: Clinger's fast path for
 * short decimals, else the C library's strtod, which glibc and musl round correctly). Whatever is not a plain
 * decimal (blanks, "inf", "-nan", text, very long fields) is not guessed at: it is handed back to the caller.
 */
#ifndef ORIENT_APP_CSVPARSE_H
#define ORIENT_APP_CSVPARSE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Results of orient_csv_parse_block. */
#define ORIENT_CSV_OK 0        /* every row parsed */
#define ORIENT_CSV_BAD_ROW 1   /* a row without ncols fields (or more rows than max_rows) starts at *err_offset */
#define ORIENT_CSV_SLOW_FULL 2 /* more than slow_cap fields need the caller; nothing else is reported */

/*
 * A plain decimal [+-]digits[.digits][(e|E)[+-]digits] (at least one mantissa digit) of n bytes at s (no NUL
 * needed). 1: its correctly rounded value in *out (finite; -0 for "-0"); 0: not such a decimal, or one this
 * parser leaves to the caller (over 79 bytes, out of the double range, strtod not in the "C" locale).
 */
int orient_csv_decimal(const char *s, size_t n, double *out);

/*
 * Parse buf[begin, begin + len): complete rows, each ending with '\n' (the last one too), ncols fields each,
 * separated by ','. keep_map[j] is the output column of field j (0 .. k-1, increasing with j) or -1 (not parsed,
 * not checked); out is (rows, k) row-major. A field that is empty or "nan" (any case) gives NaN, a plain decimal
 * its value (orient_csv_decimal); any other field gives NaN and its index r * k + m goes to slow[] (at most
 * slow_cap of them, in order) for the caller to convert or refuse. ends (may be NULL) receives, for each row r
 * and field j, the index in buf of the ',' or '\n' that ends it: ends[r * ncols + j]. *rows: rows parsed.
 * Returns ORIENT_CSV_OK, ORIENT_CSV_BAD_ROW (*err_offset: index in buf of the start of the first bad row) or
 * ORIENT_CSV_SLOW_FULL.
 */
int orient_csv_parse_block(const char *buf, size_t begin, size_t len, int ncols, const int *keep_map, int k,
                           double *out, size_t max_rows, int32_t *ends, int64_t *slow, size_t slow_cap,
                           size_t *nslow, size_t *rows, size_t *err_offset);

/* The number of '\n' bytes in buf[0, len) (the rows of a block of whole lines), at memchr speed. */
size_t orient_csv_count_lines(const char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* ORIENT_APP_CSVPARSE_H */
