/* SPDX-License-Identifier: MIT */
/*
 * calib.h - mounting (sensor frame -> body frame) and per-sensor calibration, as pure functions on
 * orient_imu_sample. Rotation math is the core's (orient/mat3.h, orient/quat.h).
 *
 * Per sensor (gyro, accelerometer, magnetometer), in the sensor frame the driver reports:
 *     v_cal = M * (v_raw - offset)
 * offset: gyro bias (rad/s), accelerometer offset (m/s^2), magnetometer hard iron (uT);
 * M: scale and misalignment (and the magnetometer's soft iron), identity when uncalibrated.
 * The magnetometer then goes through mag_align (its chip frame -> the IMU sensor frame; identity where the
 * driver already remaps, as for the AK8963), and every vector through the mounting: v_body = R * v_cal.
 *
 * Mounting by name: three signed axes, one per body axis x, y, z, naming the sensor axis it lies along.
 * "-y+x+z" means body x = -sensor y, body y = +sensor x, body z = +sensor z (a 90 deg turn about z).
 * Only the 24 proper rotations are names (orient_mount_names); mirror images are rejected.
 * Mounting by quaternion q (scalar first, Hamilton): v_body = q (x) (0, v_sensor) (x) q*.
 */
#ifndef ORIENT_CALIB_H
#define ORIENT_CALIB_H

#include "orient/imu.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    orient_vec3 offset;
    orient_mat3 m;
} orient_calib3;

typedef struct {
    orient_calib3 gyr, acc, mag;
    orient_mat3 mag_align; /* magnetometer frame -> sensor frame */
    orient_mat3 mount;     /* sensor frame -> body frame, a rotation */
} orient_calib;

#define ORIENT_MOUNT_COUNT 24
extern const char *const orient_mount_names[ORIENT_MOUNT_COUNT];

/* No correction: zero offsets, identity matrices, identity mounting. */
orient_calib orient_calib_identity(void);
/* Rotation matrix for one of the 24 names (e.g. "+x+y+z", "-y+x+z"); ORIENT_EINVAL for anything else. */
int orient_mount_from_name(const char *name, orient_mat3 *r);
/* Rotation matrix for a quaternion (normalized here); ORIENT_EINVAL for a zero or non-finite one. */
int orient_mount_from_quat(orient_quat q, orient_mat3 *r);
/* Either form as text: a name, or "qw,qx,qy,qz". ORIENT_EINVAL for malformed text. */
int orient_mount_parse(const char *text, orient_mat3 *r);
/* Name of an axis-aligned rotation (tolerance 1e-3 per element) into name[7]; ORIENT_ENOTSUP otherwise. */
int orient_mount_name(orient_mat3 r, char name[7]);
/* M * (v - offset). */
orient_vec3 orient_calib3_apply(const orient_calib3 *c, orient_vec3 v);
/* Calibrate each sensor of s, then rotate into the body frame. Other fields are kept. */
orient_imu_sample orient_calib_apply(const orient_calib *c, orient_imu_sample s);

#ifdef __cplusplus
}
#endif

#endif
