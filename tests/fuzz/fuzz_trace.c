/* SPDX-License-Identifier: MIT */
/*
 * fuzz_trace.c - libFuzzer harness for the trace reader (firmware/app/trace.c).
 * Any input must end in a clean end of file or in one error line "NAME:LINE: problem"; every sample handed out
 * must be finite with strictly increasing t; a short input read as one number gives exactly strtod's value.
 * A violated invariant aborts, which libFuzzer reports as a crash.
 */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "trace.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int finite3(orient_vec3 v)
{
    return isfinite(v.x) && isfinite(v.y) && isfinite(v.z);
}

/* The input as one t field: the reader's value must be strtod's, bit for bit (its fast path for short decimals
 * must round exactly like strtod), and it must accept exactly the finite decimals strtod parses whole. */
static void number_differential(const uint8_t *data, size_t size)
{
    static const char hdr[] = "t,gx,gy,gz,ax,ay,az\n", tail[] = ",0,0,0,0,0,0\n";
    char text[128], field[64];
    orient_trace tr;
    orient_trace_sample s;
    FILE *fp;
    char *end;
    double want;
    int r;
    size_t i;
    if (size == 0 || size >= sizeof field) return;
    for (i = 0; i < size; i++)
        if (data[i] == ',' || data[i] == '\n' || data[i] == '\r' || data[i] == '\0' || data[i] == ' ' ||
            data[i] == '\t' || data[i] == 'x' || data[i] == 'X')
            return; /* separators, blanks and hex are covered elsewhere */
    memcpy(field, data, size);
    field[size] = '\0';
    snprintf(text, sizeof text, "%s%s%s", hdr, field, tail);
    fp = fmemopen(text, strlen(text), "rb");
    if (!fp) return;
    if (orient_trace_open_stream(&tr, fp, "num.csv") != 0) abort();
    r = orient_trace_next(&tr, &s);
    errno = 0;
    want = strtod(field, &end);
    if (*end == '\0' && end != field && isfinite(want) && !(errno == ERANGE && fabs(want) > 1.0)) {
        if (r != 1 || memcmp(&s.t, &want, sizeof want) != 0) abort();
    } else if (r == 1) {
        abort(); /* accepted something strtod does not read as a finite number */
    }
    orient_trace_close(&tr);
    fclose(fp);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    orient_trace tr;
    orient_trace_sample s;
    FILE *fp;
    int r;
    double last = -(double)INFINITY;
    long n = 0;
    if (size == 0) return 0; /* fmemopen needs a size; the empty file is a unit test */
    number_differential(data, size);
    fp = fmemopen((void *)(uintptr_t)data, size, "rb");
    if (!fp) return 0;
    r = orient_trace_open_stream(&tr, fp, "fuzz.csv");
    if (r == 0) {
        while ((r = orient_trace_next(&tr, &s)) == 1) {
            if (!(s.t > last) || !isfinite(s.t)) abort();
            if ((s.has_gyr && !finite3(s.gyr)) || (s.has_acc && !finite3(s.acc)) || (s.has_mag && !finite3(s.mag)))
                abort();
            if (s.moving < -1 || s.moving > 1) abort();
            last = s.t;
            n++;
        }
        if (r == 0 && n != tr.nsamples) abort();
    }
    if (r < 0) {
        const char *e = orient_trace_error(&tr);
        if (strncmp(e, "fuzz.csv:", 9) != 0 || strchr(e, '\n') != NULL) abort();
        if (orient_trace_next(&tr, &s) != -1) abort(); /* errors are sticky */
    }
    orient_trace_close(&tr);
    fclose(fp);
    return 0;
}
