/* SPDX-License-Identifier: MIT */
/*
 * orient/interp.h - interpolation of orientations (conventions: see orient/types.h).
 */
#ifndef ORIENT_INTERP_H
#define ORIENT_INTERP_H

#include <stddef.h>
#include "orient/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* normalize((1 - t) a + t b') with a, b normalized first and b' = +-b on a's hemisphere. */
orient_quat orient_quat_nlerp(orient_quat a, orient_quat b, orient_real t);
/* Spherical linear interpolation along the shorter arc (inputs normalized first; t outside [0, 1] extrapolates
 * along the same great circle); nearly parallel inputs (angle below sqrt(ORIENT_EPSILON)) fall back to nlerp,
 * whose deviation there is far below rounding. At exactly opposite rotations (pi apart) either arc may be taken. */
orient_quat orient_quat_slerp(orient_quat a, orient_quat b, orient_real t);
/* Geometric power q^t = exp(t * log q) ("the t-th part of the rotation"); q^(1/n) applied n times gives q.
 * log is folded to [0, pi], so q and -q give the same curve (the shorter way). */
orient_quat orient_quat_pow(orient_quat q, orient_real t);

/*
 * A smooth (C2, continuous angular velocity) curve through n >= 1 orientations at strictly increasing times.
 * The curve does not own its arrays: the caller keeps knots/times alive. Evaluation outside
 * [times[0], times[n-1]] clamps to the ends.
 *
 * Method: a cumulative cubic B-spline on SO(3) (Kim, Kim & Shin, SIGGRAPH 1995) with the orientations as
 * control points and the (non-uniform) times as knots. It INTERPOLATES the two end orientations and
 * APPROXIMATES the interior ones: at an interior knot it passes within about a sixth of the local second
 * difference of the orientations (exactly that for uniform times; a B-spline smooths, and an interpolating
 * C2 spline would need a global solve and storage).
 * With n = 2 it is exactly slerp at constant rate. Evaluation is local (4 control points, binary search).
 * Outside [times[0], times[n-1]] the orientation is held at the end and omega is zero.
 */
typedef struct {
    const orient_quat *knots;
    const orient_real *times;
    size_t n;
} orient_qspline;

/* Returns ORIENT_OK, or ORIENT_EINVAL for n == 0, NULL arrays, non-increasing or non-finite times, or a zero or
 * non-finite knot (on failure *s is left as an empty curve, which evaluates to the identity). Knots need not be
 * unit; q and -q are the same knot. */
int orient_qspline_init(orient_qspline *s, const orient_quat *knots, const orient_real *times, size_t n);
/* Orientation at time t; if omega is non-NULL, the body-frame angular velocity (rad/s) there
 * (q' = q (x) (0, omega) / 2). NaN t gives the first knot. */
orient_quat orient_qspline_eval(const orient_qspline *s, orient_real t, orient_vec3 *omega);

#ifdef __cplusplus
}
#endif

#endif
