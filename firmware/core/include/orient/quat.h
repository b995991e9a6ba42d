/*
 * orient/quat.h - unit quaternions for rotations.
 *
 * Conventions: Hamilton product, scalar first (w, x, y, z); q rotates body vectors into the world (ENU):
 * v_world = q (x) (0, v) (x) q*. q and -q are the same rotation. See orient/types.h.
 * Every function is total: degenerate input (zero quaternion, zero axis) gives the documented result, never NaN.
 */
#ifndef ORIENT_QUAT_H
#define ORIENT_QUAT_H

#include "orient/types.h"

orient_quat orient_quat_make(orient_real w, orient_real x, orient_real y, orient_real z);
orient_quat orient_quat_identity(void);
/* Hamilton product a (x) b: apply b first, then a (for body->world maps). */
orient_quat orient_quat_mul(orient_quat a, orient_quat b);
orient_quat orient_quat_conj(orient_quat q);
/* q^-1 = q* / |q|^2 (valid for non-unit q); the zero quaternion gives the identity. */
orient_quat orient_quat_inv(orient_quat q);
orient_real orient_quat_norm(orient_quat q);
orient_real orient_quat_dot(orient_quat a, orient_quat b);
/* q / |q|; the zero or non-finite quaternion gives the identity. */
orient_quat orient_quat_normalize(orient_quat q);
/* Sign representative with w >= 0 (for w == 0, the first non-zero of x, y, z is positive). */
orient_quat orient_quat_canonical(orient_quat q);
/* q (x) (0, v) (x) q*, for unit q. */
orient_vec3 orient_quat_rotate(orient_quat q, orient_vec3 v);
/* Angle in [0, pi] of the rotation a^-1 (x) b (the geodesic distance on SO(3)). */
orient_real orient_quat_angle_between(orient_quat a, orient_quat b);
/* Exponential map: rotation vector (axis * angle, rad) -> unit quaternion; exact at zero and tiny angles. */
orient_quat orient_quat_exp(orient_vec3 rotvec);
/* Log map: unit quaternion -> rotation vector with angle in [0, pi]; folds w < 0 (q ~ -q). */
orient_vec3 orient_quat_log(orient_quat q);
/* Rot(k, theta) as a quaternion; k need not be unit; a zero axis gives the identity. */
orient_quat orient_quat_from_axis_angle(orient_vec3 axis, orient_real angle);
/* Axis (unit) and angle in [0, pi]; the identity gives axis (1, 0, 0) and angle 0. */
void orient_quat_to_axis_angle(orient_quat q, orient_vec3 *axis, orient_real *angle);
/* One strapdown step with a body-frame rate: normalize(q (x) exp(omega * dt)). */
orient_quat orient_quat_integrate(orient_quat q, orient_vec3 omega, orient_real dt);

#endif
