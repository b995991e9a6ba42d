/* SPDX-License-Identifier: MIT */
/* vec3.c - 3-vector arithmetic (see orient/vec3.h). */
#include <math.h>
#include "orient/vec3.h"

/* The external definitions of the inline functions in vec3.h (C99 6.7.4). */
extern inline orient_vec3 orient_vec3_make(orient_real x, orient_real y, orient_real z);
extern inline orient_vec3 orient_vec3_add(orient_vec3 a, orient_vec3 b);
extern inline orient_vec3 orient_vec3_sub(orient_vec3 a, orient_vec3 b);
extern inline orient_vec3 orient_vec3_scale(orient_vec3 a, orient_real s);
extern inline orient_real orient_vec3_dot(orient_vec3 a, orient_vec3 b);
extern inline orient_vec3 orient_vec3_cross(orient_vec3 a, orient_vec3 b);

orient_real orient_vec3_norm(orient_vec3 a)
{
    return orient_sqrt(orient_vec3_dot(a, a));
}

orient_vec3 orient_vec3_normalize(orient_vec3 a)
{
    orient_real m, n, n2 = orient_vec3_dot(a, a);
    /* Fast path: |a|^2 comfortably inside the normal range (NaN fails the test). */
    if (n2 > ORIENT_EPSILON && n2 < 1 / ORIENT_EPSILON) return orient_vec3_scale(a, 1 / orient_sqrt(n2));
    /* Otherwise scale by the largest component first so that neither tiny (subnormal squares) nor huge
     * (overflowing squares) but finite vectors lose their direction. */
    m = orient_fabs(a.x);
    if (orient_fabs(a.y) > m) m = orient_fabs(a.y);
    if (orient_fabs(a.z) > m) m = orient_fabs(a.z);
    if (!(m > 0) || !isfinite(a.x) || !isfinite(a.y) || !isfinite(a.z)) return orient_vec3_make(0, 0, 0);
    a = orient_vec3_make(a.x / m, a.y / m, a.z / m); /* divide: 1 / m overflows for subnormal m */
    n = orient_sqrt(orient_vec3_dot(a, a));          /* in [1, 3] */
    return orient_vec3_scale(a, 1 / n);
}
