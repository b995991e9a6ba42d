/* SPDX-License-Identifier: MIT */
/* orient/vec3.h - 3-vector arithmetic (conventions: see orient/types.h). */
#ifndef ORIENT_VEC3_H
#define ORIENT_VEC3_H

#include "orient/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The tiny operations are C99 inline definitions (below), so they inline at -O1 and up as Fusion's static
 * inline math does; vec3.c emits the one external definition of each, so the symbols still exist (for -O0
 * builds, function pointers and ctypes). */
inline orient_vec3 orient_vec3_make(orient_real x, orient_real y, orient_real z);
inline orient_vec3 orient_vec3_add(orient_vec3 a, orient_vec3 b);
inline orient_vec3 orient_vec3_sub(orient_vec3 a, orient_vec3 b);
inline orient_vec3 orient_vec3_scale(orient_vec3 a, orient_real s);
inline orient_real orient_vec3_dot(orient_vec3 a, orient_vec3 b);
inline orient_vec3 orient_vec3_cross(orient_vec3 a, orient_vec3 b);
orient_real orient_vec3_norm(orient_vec3 a);
/* Unit vector along a; the zero (or non-finite) vector gives (0, 0, 0); exact for subnormal and huge a. */
orient_vec3 orient_vec3_normalize(orient_vec3 a);

/* ---- inline definitions ---- */
inline orient_vec3 orient_vec3_make(orient_real x, orient_real y, orient_real z)
{
    orient_vec3 v;
    v.x = x;
    v.y = y;
    v.z = z;
    return v;
}

inline orient_vec3 orient_vec3_add(orient_vec3 a, orient_vec3 b)
{
    return orient_vec3_make(a.x + b.x, a.y + b.y, a.z + b.z);
}

inline orient_vec3 orient_vec3_sub(orient_vec3 a, orient_vec3 b)
{
    return orient_vec3_make(a.x - b.x, a.y - b.y, a.z - b.z);
}

inline orient_vec3 orient_vec3_scale(orient_vec3 a, orient_real s)
{
    return orient_vec3_make(a.x * s, a.y * s, a.z * s);
}

inline orient_real orient_vec3_dot(orient_vec3 a, orient_vec3 b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

inline orient_vec3 orient_vec3_cross(orient_vec3 a, orient_vec3 b)
{
    return orient_vec3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

#ifdef __cplusplus
}
#endif

#endif
