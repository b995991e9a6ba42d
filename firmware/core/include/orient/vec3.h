/* orient/vec3.h - 3-vector arithmetic (conventions: see orient/types.h). */
#ifndef ORIENT_VEC3_H
#define ORIENT_VEC3_H

#include "orient/types.h"

orient_vec3 orient_vec3_make(orient_real x, orient_real y, orient_real z);
orient_vec3 orient_vec3_add(orient_vec3 a, orient_vec3 b);
orient_vec3 orient_vec3_sub(orient_vec3 a, orient_vec3 b);
orient_vec3 orient_vec3_scale(orient_vec3 a, orient_real s);
orient_real orient_vec3_dot(orient_vec3 a, orient_vec3 b);
orient_vec3 orient_vec3_cross(orient_vec3 a, orient_vec3 b);
orient_real orient_vec3_norm(orient_vec3 a);
/* Unit vector along a; the zero (or non-finite) vector gives (0, 0, 0). */
orient_vec3 orient_vec3_normalize(orient_vec3 a);

#endif
