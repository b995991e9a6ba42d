/*
 * fuzz_trace.c - libFuzzer harness for the trace reader (firmware/app/trace.c).
 * Any input must end in a clean end of file or in one error line "NAME:LINE: problem"; every sample handed out
 * must be finite with strictly increasing t. A violated invariant aborts, which libFuzzer reports as a crash.
 */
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

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    orient_trace tr;
    orient_trace_sample s;
    FILE *fp;
    int r;
    double last = -INFINITY;
    long n = 0;
    if (size == 0) return 0; /* fmemopen needs a size; the empty file is a unit test */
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
