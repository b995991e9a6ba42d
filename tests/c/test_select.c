/* SPDX-License-Identifier: MIT */
/* test_select.c - orient/select.h against a sort: every k of random, repeated and sorted arrays. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "orient/select.h"

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(void)
{
    enum { N = 101 };
    double v[N], sorted[N], w[N];
    unsigned s = 12345u;
    for (int kind = 0; kind < 4; kind++) {
        for (size_t n = 1; n <= N; n += (n < 10 ? 1 : 23)) {
            for (size_t i = 0; i < n; i++) {
                s = s * 1103515245u + 12345u;
                double r = (double)((s >> 8) % 1000u);
                v[i] = kind == 0 ? r : kind == 1 ? (double)((s >> 8) % 3u) : kind == 2 ? (double)i : -(double)i;
            }
            memcpy(sorted, v, n * sizeof v[0]);
            qsort(sorted, n, sizeof sorted[0], cmp);
            for (size_t k = 0; k < n; k++) {
                memcpy(w, v, n * sizeof v[0]);
                CHECK(orient_select_kth(w, n, k) == sorted[k]);
            }
            memcpy(w, v, n * sizeof v[0]);
            CHECK(orient_median(w, n) == sorted[n / 2]);
        }
    }
    CHECK(orient_median(w, 0) == 0.0);
    return check_report("test_select");
}
