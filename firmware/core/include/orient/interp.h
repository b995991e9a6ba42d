/*
 * orient/interp.h - interpolation of orientations (conventions: see orient/types.h).
 */
#ifndef ORIENT_INTERP_H
#define ORIENT_INTERP_H

#include <stddef.h>
#include "orient/types.h"

/* normalize((1 - t) a + t b') with b' = +-b on a's hemisphere. */
orient_quat orient_quat_nlerp(orient_quat a, orient_quat b, orient_real t);
/* Spherical linear interpolation along the shorter arc; nearly parallel inputs fall back to nlerp. */
orient_quat orient_quat_slerp(orient_quat a, orient_quat b, orient_real t);
/* Geometric power q^t = exp(t * log q) ("the t-th part of the rotation"); q^(1/n) applied n times gives q. */
orient_quat orient_quat_pow(orient_quat q, orient_real t);

/*
 * A smooth (C2, continuous angular velocity) curve through n >= 1 orientations at strictly increasing times.
 * The curve does not own its arrays: the caller keeps knots/times alive. Evaluation outside
 * [times[0], times[n-1]] clamps to the ends.
 */
typedef struct {
    const orient_quat *knots;
    const orient_real *times;
    size_t n;
} orient_qspline;

/* Returns ORIENT_OK, or ORIENT_EINVAL for n == 0, NULL arrays or non-increasing times. */
int orient_qspline_init(orient_qspline *s, const orient_quat *knots, const orient_real *times, size_t n);
/* Orientation at time t; if omega is non-NULL, the body-frame angular velocity (rad/s) there. */
orient_quat orient_qspline_eval(const orient_qspline *s, orient_real t, orient_vec3 *omega);

#endif
