/* vec3.c - 3-vector arithmetic (see orient/vec3.h). */
#include <math.h>
#include "orient/vec3.h"

orient_vec3 orient_vec3_make(orient_real x, orient_real y, orient_real z)
{
    orient_vec3 v;
    v.x = x;
    v.y = y;
    v.z = z;
    return v;
}

orient_vec3 orient_vec3_add(orient_vec3 a, orient_vec3 b)
{
    return orient_vec3_make(a.x + b.x, a.y + b.y, a.z + b.z);
}

orient_vec3 orient_vec3_sub(orient_vec3 a, orient_vec3 b)
{
    return orient_vec3_make(a.x - b.x, a.y - b.y, a.z - b.z);
}

orient_vec3 orient_vec3_scale(orient_vec3 a, orient_real s)
{
    return orient_vec3_make(a.x * s, a.y * s, a.z * s);
}

orient_real orient_vec3_dot(orient_vec3 a, orient_vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

orient_vec3 orient_vec3_cross(orient_vec3 a, orient_vec3 b)
{
    return orient_vec3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

orient_real orient_vec3_norm(orient_vec3 a)
{
    return orient_sqrt(orient_vec3_dot(a, a));
}

orient_vec3 orient_vec3_normalize(orient_vec3 a)
{
    /* Scale by the largest component first so that neither tiny (subnormal squares) nor huge (overflowing
     * squares) but finite vectors lose their direction. */
    orient_real m = orient_fabs(a.x);
    orient_real n;
    if (orient_fabs(a.y) > m) m = orient_fabs(a.y);
    if (orient_fabs(a.z) > m) m = orient_fabs(a.z);
    if (!(m > 0) || !isfinite(a.x) || !isfinite(a.y) || !isfinite(a.z)) return orient_vec3_make(0, 0, 0);
    a = orient_vec3_make(a.x / m, a.y / m, a.z / m); /* divide: 1 / m overflows for subnormal m */
    n = orient_sqrt(orient_vec3_dot(a, a));          /* in [1, 3] */
    return orient_vec3_scale(a, 1 / n);
}
