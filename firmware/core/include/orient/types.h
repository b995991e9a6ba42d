/* SPDX-License-Identifier: MIT */
/*
 * orient/types.h - the value types of the Orient core.
 *
 * Conventions (../shared/CONVENTIONS.md, binding on every part of Orient):
 *  - Quaternions are Hamilton (i*j = k), scalar first: (w, x, y, z).
 *  - A quaternion q maps body-frame vectors into the world frame: v_world = q (x) (0, v_body) (x) q*.
 *  - World frame is ENU (x east, y north, z up); a resting, level accelerometer reads (0, 0, +9.81) m/s^2.
 *  - Rotation vectors are axis * angle in radians; the zero vector is the identity.
 *  - Rotation matrices act on column vectors, v_world = R * v_body; m[row][col].
 *  - Euler angles default to roll-pitch-yaw, R = Rz(yaw) * Ry(pitch) * Rx(roll), radians.
 *  - Units: s, rad/s, m/s^2, uT.
 * All types are small values passed and returned by value.
 */
#ifndef ORIENT_TYPES_H
#define ORIENT_TYPES_H

#include "orient/config.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct { orient_real x, y, z; } orient_vec3;
typedef struct { orient_real w, x, y, z; } orient_quat;
typedef struct { orient_real m[3][3]; } orient_mat3;

#ifdef __cplusplus
}
#endif

#endif /* ORIENT_TYPES_H */
