/* SPDX-License-Identifier: MIT */
/* select.c - order statistics in place (orient/select.h). */
#include "orient/select.h"

double orient_select_kth(double *a, size_t n, size_t k)
{
    size_t lo = 0, hi = n - 1;
    while (lo < hi) {
        double piv = a[lo + (hi - lo) / 2];
        size_t i = lo, j = hi;
        while (i <= j) {
            while (a[i] < piv) i++;
            while (a[j] > piv) j--;
            if (i <= j) {
                double tmp = a[i];
                a[i] = a[j];
                a[j] = tmp;
                i++;
                if (j == 0) break;
                j--;
            }
        }
        if (k <= j) hi = j;
        else if (k >= i) lo = i;
        else break;
    }
    return a[k];
}

double orient_median(double *a, size_t n)
{
    return n ? orient_select_kth(a, n, n / 2) : 0.0;
}
