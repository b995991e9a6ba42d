/* SPDX-License-Identifier: MIT */
/*
 * orient/select.h - order statistics of a double array in place (no heap): the k-th smallest value and the median.
 * Used by the offline estimate (robust reference field) and by orientd (the sensor rate of a trace).
 */
#ifndef ORIENT_SELECT_H
#define ORIENT_SELECT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The k-th smallest (0-based) of a[0..n), n >= 1, k < n. Reorders a (Hoare's selection with deterministic middle
 * pivots: O(n) on average). NaN must not occur in a. */
double orient_select_kth(double *a, size_t n, size_t k);

/* The upper median a[n / 2] of the sorted values (reorders a); 0 for n = 0. */
double orient_median(double *a, size_t n);

#ifdef __cplusplus
}
#endif

#endif
