/* SPDX-License-Identifier: MIT */
/*
 * command.h - the device side of COMMAND/REPLY (docs/PROTOCOL.md, "COMMAND (0x10) and REPLY (0x11)").
 *
 * orient_cmd_handle parses one COMMAND, validates every argument first and only then changes the configuration
 * (a rejected command changes no state), and builds the REPLY. What only the device can do (reset the estimator,
 * zero the heading, re-apply mounting/calibration, change rate or mode) is returned as ORIENT_ACT_* bits.
 * Gyro bias calibration runs over the next samples (orient_cmd_cal_sample) and replies when done.
 * Portable C99: no OS headers, no heap.
 */
#ifndef ORIENT_COMMAND_H
#define ORIENT_COMMAND_H

#include <stdbool.h>
#include <stdint.h>

#include "orient/frame.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    ORIENT_CMD_START = 0x01,
    ORIENT_CMD_STOP = 0x02,
    ORIENT_CMD_SET_RATE = 0x03,
    ORIENT_CMD_SET_CONTENT = 0x04,
    ORIENT_CMD_RESET_ORIENTATION = 0x05,
    ORIENT_CMD_ZERO_HEADING = 0x06,
    ORIENT_CMD_CALIBRATE_GYRO = 0x07,
    ORIENT_CMD_SET_MOUNTING = 0x08,
    ORIENT_CMD_SET_CALIBRATION = 0x09,
    ORIENT_CMD_GET_VERSION = 0x0A,
    ORIENT_CMD_GET_CONFIG = 0x0B,
    ORIENT_CMD_SET_MODE = 0x0C,
    ORIENT_CMD_GET_STATUS = 0x0D
} orient_cmd_id;

typedef enum {
    ORIENT_REPLY_OK = 0,
    ORIENT_REPLY_UNKNOWN_COMMAND = 1,
    ORIENT_REPLY_BAD_ARGUMENT = 2,
    ORIENT_REPLY_FAILED = 3,
    ORIENT_REPLY_BUSY = 4
} orient_reply_status;

/* What the device must do after a command (bits). */
enum {
    ORIENT_ACT_RESET_ORIENTATION = 1u << 0,
    ORIENT_ACT_ZERO_HEADING = 1u << 1,
    ORIENT_ACT_MODE = 1u << 2,        /* cfg.mode changed: orient_ahrs_set_mode */
    ORIENT_ACT_RATE = 1u << 3,        /* cfg.rate_hz changed */
    ORIENT_ACT_MOUNTING = 1u << 4,    /* cfg.mount_q changed */
    ORIENT_ACT_CALIBRATION = 1u << 5, /* cfg.calib[] changed (also after a successful gyro calibration) */
    ORIENT_ACT_STREAMING = 1u << 6,   /* cfg.streaming changed */
    ORIENT_ACT_CONTENT = 1u << 7      /* cfg.content / samples / status_period_ms changed */
};

enum { ORIENT_SENSOR_GYRO = 0, ORIENT_SENSOR_ACC = 1, ORIENT_SENSOR_MAG = 2 };

/* Per-sensor calibration, applied in the sensor frame: v_cal = matrix * (v_raw - offset). */
typedef struct {
    float offset[3];
    float matrix[9]; /* row-major */
} orient_sensor_calib;

/* Everything commands can change (and GET_CONFIG reports). */
typedef struct {
    bool streaming;
    uint8_t mode;              /* 0 gyro, 1 6d, 2 9d */
    uint8_t content;           /* ORIENT_OUT_* bits of ORIENTATION frames */
    bool samples;              /* also send SAMPLE frames */
    uint16_t status_period_ms; /* 0 = no periodic STATUS */
    float rate_hz;             /* orientation output rate in effect: sensor_rate_hz / decimation */
    float sensor_rate_hz;      /* the IMU's sample rate (not settable by command) */
    float mount_q[4];          /* sensor->body rotation, unit, w x y z */
    orient_sensor_calib calib[3];
} orient_device_config;

/* Rest thresholds for CALIBRATE_GYRO: the standard deviation of every gyro / accelerometer axis over the window.
 * The values are VQF's rest-detection defaults (Laidig & Seel 2023, restThGyr = 2 deg/s, restThAcc = 0.5 m/s^2). */
#define ORIENT_CAL_REST_GYR_STD 0.034906585f /* 2 deg/s in rad/s */
#define ORIENT_CAL_REST_ACC_STD 0.5f
#define ORIENT_CAL_MIN_SAMPLES 10u
/* A slow steady rotation passes the standard-deviation test (a constant rate has none) and would be taken for a
 * bias; it shows as a change of the gravity (and field) direction between the window's halves. FAILED when the mean
 * accelerometer of the second half differs from the first half's by more than ORIENT_CAL_REST_ACC_DRIFT (about 0.6
 * deg of tilt of 1 g; 20 times the rest noise of a half-window mean of 100 MPU-9250 samples) or the magnetometer's
 * by more than ORIENT_CAL_REST_MAG_DRIFT (about 3 deg of turn of a 20 uT horizontal field, for a turn about the
 * vertical that the accelerometer cannot see; 4 times the noise of two 5-sample means of an AK8963). Over a 1 s
 * window that catches about 1.2 deg/s of tilting and 6 deg/s of turning. */
#define ORIENT_CAL_REST_ACC_DRIFT 0.1f /* m/s^2 */
#define ORIENT_CAL_REST_MAG_DRIFT 1.0f /* uT */

/* Limits of SET_RATE / --out-rate: ORIENT_CMD_MIN_RATE_HZ <= hz <= the sensor rate. Below it a stream would look
 * dead (one frame every 10 s and more); a rate outside the range is refused, never clamped. */
#define ORIENT_CMD_MIN_RATE_HZ 0.1f

/* Limits of a calibration (SET_CALIBRATION and orientd's --*-offset / --*-matrix flags), checked in double on the
 * matrix scaled by its largest entry, so that no product can overflow however large the floats are:
 * - every value finite; every |offset| <= ORIENT_CAL_OFFSET_MAX (in the sensor's unit: rad/s, m/s^2, uT);
 * - the largest |matrix entry| within [ORIENT_CAL_MATRIX_MIN, ORIENT_CAL_MATRIX_MAX] (a scale/misalignment matrix
 *   of a real sensor is near the identity; 1e38 would turn every reading into infinity and freeze the estimate);
 * - the Frobenius condition number ||M|| ||M^-1|| (scale-invariant; 3 for a rotation) <= ORIENT_CAL_COND_MAX, so
 *   that no measurement direction is collapsed (a singular or nearly singular matrix). */
#define ORIENT_CAL_OFFSET_MAX 1.0e4
#define ORIENT_CAL_MATRIX_MAX 1.0e3
#define ORIENT_CAL_MATRIX_MIN 1.0e-3
#define ORIENT_CAL_COND_MAX 1.0e4

typedef struct {
    orient_device_config cfg;
    char part[16];           /* IMU name for GET_VERSION, NUL-padded */
    uint8_t fw_version[3];
    uint32_t crc_errors;     /* command-path frames with bad COBS or bad CRC (STATUS cmd_crc_errors) */
    uint32_t rejected;       /* other dropped frames + commands answered UNKNOWN/BAD_ARGUMENT (cmd_rejected) */
    const char *why;         /* after orient_cmd_handle: why the command was refused (a static string), else NULL */
    /* gyro calibration in progress */
    bool calibrating;
    uint16_t cal_cmd_seq;
    float cal_seconds;
    double cal_t0;
    uint32_t cal_n;
    double cal_sum[6], cal_sumsq[6]; /* gyro xyz, acc xyz */
    uint32_t cal_half_n[2], cal_mag_n[2];     /* samples (with acc / with mag) in each half of the window */
    double cal_half_acc[2][3], cal_half_mag[2][3]; /* their sums */
} orient_cmd_state;

/* Defaults: stopped, mode 6d, quaternion only, no samples, STATUS every 1000 ms, rate = sensor rate, identity
 * mounting and calibration. part may be NULL. */
void orient_cmd_init(orient_cmd_state *st, float sensor_rate_hz, const char *part, const uint8_t fw_version[3]);

/* Output decimation for a requested rate: round(sensor/hz), at least 1. */
uint32_t orient_cmd_decimation(float sensor_rate_hz, float hz);

/* NULL when hz is a rate the output can run at (ORIENT_CMD_MIN_RATE_HZ <= hz <= sensor rate, finite), else why
 * not (a static string). */
const char *orient_cmd_rate_problem(float sensor_rate_hz, float hz);

/* NULL when c is a usable calibration (the limits above), else why not (a static string). */
const char *orient_cmd_calib_problem(const orient_sensor_calib *c);

/* ORIENTATION content from its names: a comma-separated list of euler, bias, std (also "uncertainty"), all, none
 * (spaces around items allowed, none only alone). The one parser of these names on the device side (orientd
 * --content and its config file); the host's `orient send content` takes the same names (shared vectors:
 * tests/vectors/protocol/content_names.txt). Returns 0 with *bits set, or -1 (then *bits is unchanged). */
int orient_cmd_content_parse(const char *text, uint8_t *bits);

/* Account a frame that arrived on the command path and was dropped (r != OK), or accepted but is not a COMMAND.
 * Returns true when msg is a COMMAND to hand to orient_cmd_handle. */
bool orient_cmd_accept_frame(orient_cmd_state *st, orient_frame_result r, const orient_message *msg);

/* Handle one COMMAND message. status is the current STATUS body (for GET_STATUS; may be NULL, then that command
 * FAILS). Returns true when *reply is to be sent now; false only when CALIBRATE_GYRO was accepted (its reply comes
 * from orient_cmd_cal_sample). *actions gets ORIENT_ACT_* bits. */
bool orient_cmd_handle(orient_cmd_state *st, const orient_message *cmd, const orient_msg_status *status,
                       orient_msg_reply *reply, uint32_t *actions);

/* One raw (uncalibrated, sensor-frame) sample while calibrating: t in s, gyr rad/s, acc m/s^2 (acc may be NULL).
 * The window ends at the first sample at least `seconds` after the first one, and not before
 * ORIENT_CAL_MIN_SAMPLES samples. Returns true when the calibration has ended and *reply holds its REPLY: OK with the bias (then cfg.calib[gyro]
 * .offset is the bias and ORIENT_ACT_CALIBRATION is set) or FAILED when the sensor was not at rest (a standard
 * deviation over the thresholds above, or the accelerometer mean drifting between the window's halves). */
bool orient_cmd_cal_sample(orient_cmd_state *st, double t, const float gyr[3], const float acc[3],
                           orient_msg_reply *reply, uint32_t *actions);

/* As orient_cmd_cal_sample, with the raw magnetometer reading (uT, sensor frame) where this sample has a fresh one
 * (mag may be NULL): a change of the field's direction over the window also means "not at rest". */
bool orient_cmd_cal_sample_mag(orient_cmd_state *st, double t, const float gyr[3], const float acc[3],
                               const float mag[3], orient_msg_reply *reply, uint32_t *actions);

/* Abort a calibration in progress (e.g. the sensor stopped delivering samples): *reply gets FAILED. */
bool orient_cmd_cal_abort(orient_cmd_state *st, orient_msg_reply *reply);

#ifdef __cplusplus
}
#endif

#endif
