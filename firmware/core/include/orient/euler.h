/* SPDX-License-Identifier: MIT */
/*
 * orient/euler.h - Euler angles, radians.
 *
 * Roll-pitch-yaw (default everywhere in Orient): R = Rz(yaw) * Ry(pitch) * Rx(roll), intrinsic Z-Y'-X''.
 *   Stored in orient_vec3 as (x = roll, y = pitch, z = yaw); roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2].
 *   Gimbal lock at pitch = +-pi/2: only yaw -+ roll is defined; extraction returns the canonical answer roll = 0.
 *   (So RPY(0, 90 deg, 0) and RPY(90, 90, 90 deg) are the same orientation and both extract as (0, 90 deg, 0).)
 * Z-X-Z (proper Euler): R = Rz(a) * Rx(b) * Rz(c), stored (x = a, y = b, z = c); b in [0, pi], a, c in (-pi, pi].
 *   Gimbal lock at b = 0 or pi: extraction returns c = 0.
 * Gimbal lock is declared within sqrt(2) * 8 * ORIENT_EPSILON rad of it; snapping there moves the rotation by no
 * more than that. Everywhere else the extracted angles reproduce the rotation to rounding (near the lock the
 * individual outer angles are ill-conditioned, the rotation they make is not).
 * from_*: not sign-folded (the product of the elementary half-angle quaternions); non-finite angles give the
 * identity. to_*: the quaternion / matrix is normalized first (zero or non-finite gives (0, 0, 0)).
 */
#ifndef ORIENT_EULER_H
#define ORIENT_EULER_H

#include "orient/types.h"

#ifdef __cplusplus
extern "C" {
#endif

orient_quat orient_quat_from_rpy(orient_vec3 rpy);
orient_vec3 orient_quat_to_rpy(orient_quat q);
orient_mat3 orient_mat3_from_rpy(orient_vec3 rpy);
orient_vec3 orient_mat3_to_rpy(orient_mat3 r);
orient_quat orient_quat_from_zxz(orient_vec3 zxz);
orient_vec3 orient_quat_to_zxz(orient_quat q);
orient_mat3 orient_mat3_from_zxz(orient_vec3 zxz);
orient_vec3 orient_mat3_to_zxz(orient_mat3 r);

#ifdef __cplusplus
}
#endif

#endif
