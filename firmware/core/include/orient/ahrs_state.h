/* SPDX-License-Identifier: MIT */
/*
 * orient/ahrs_state.h - settings and state of the Orient attitude estimator (see orient/ahrs.h for the API).
 *
 * The estimator keeps three rotations whose product is the output (the structure of VQF, Laidig & Seel 2023,
 * "VQF: Highly accurate IMU orientation estimation with bias estimation and magnetic disturbance rejection",
 * Information Fusion 91, doi:10.1016/j.inffus.2022.10.014, in a leaner formulation):
 *   q = h (x) a (x) g
 *   g: body -> an almost-inertial frame I, pure strapdown integration of the bias-corrected gyroscope;
 *   a: I -> 6D earth frame, the inclination correction (rotation about horizontal axes only);
 *   h: 6D earth -> 9D earth (ENU, magnetic north), the heading correction (rotation about +z only).
 * The accelerometer is low-pass filtered in frame I (first-order, time constant tau_acc), where gravity is
 * constant and non-gravity accelerations average out (velocity stays bounded); a is then set so that the
 * filtered vector points up. The gyro bias is learned at rest (filtered gyro, Kalman gain from the noise density)
 * and in motion (a Kalman filter on the corrections the accelerometer keeps having to apply); the in-motion loop
 * also learns a correction matrix M for the gyro's scale-factor and cross-axis errors (the rate integrated is
 * u + M u).
 * Everything is plain data of fixed size; no pointers, so a state can be copied.
 */
#ifndef ORIENT_AHRS_STATE_H
#define ORIENT_AHRS_STATE_H

#include <stdbool.h>
#include <stdint.h>
#include "orient/types.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    ORIENT_INTEGRATOR_EULER = 0,     /* first order: q + q (x) (0, w dt)/2, renormalized (for comparison) */
    ORIENT_INTEGRATOR_EXP = 1,       /* exponential map, exact for a constant rate over the interval */
    ORIENT_INTEGRATOR_EXP_CONING = 2 /* exp map of dtheta + dtheta_prev x dtheta / 12 (interval-average rates) */
} orient_integrator;

typedef struct {
    /* behaviour switches */
    orient_integrator integrator;
    orient_real tau_acc;       /* s; low-pass time constant of the accelerometer in the inertial frame (in motion) */
    orient_real tau_scale;     /* s; time constant of the in-motion gyro scale-factor/cross-axis loop (normalized: at
                                * rates well above 2.6 rad/s, AHRS_SCALE_MIN_RATE); 0 = off */
    orient_real tau_hi;        /* s; memory (forgetting time) of the online hard-iron estimate (a magnetized part
                                * that turns with the sensor); 0 = off */
    bool mag_delay_comp;       /* compensate the magnetometer's delay against the gyro (estimated with the hard iron) */
    /* s; delay of the gyro samples relative to the motion (e.g. the group delay of the sensor's digital
     * low-pass filter): the output is predicted that far ahead with the latest rate. 0 = none. */
    orient_real latency;
    /* sensor figures (datasheet-class values; defaults for MEMS consumer parts) */
    orient_real gyr_max;       /* rad/s; a gyro component beyond this is a fault: the sample is flagged
                                * ORIENT_AHRS_BAD_INPUT and ignored (as if dropped) */
    orient_real gyr_noise;     /* rad/s/sqrt(Hz), gyro noise density */
    /* gyro bias: in motion a Kalman filter on the inclination corrections (3 states, covariance bias_p) */
    orient_real bias_sigma_init;   /* rad/s; prior std of each bias component, also the ceiling its std grows to */
    orient_real bias_sigma_motion; /* rad/s; std the in-motion estimate settles at in a well-excited direction (bias
                                    * instability: the variance grows by its square per AHRS_TAU_BIAS_MOTION, 4 s) */
    orient_real scale_clip;    /* the diagonal (scale-factor) elements of the correction matrix are clipped to +-this */
    orient_real cross_clip;    /* the off-diagonal (cross-axis) elements to +-this; 0 = scale factors only */
    orient_real acc_dir_noise; /* rad, std of the filtered gravity direction */
    orient_real mag_noise;     /* relative (std / field norm) noise of one magnetometer sample */
    orient_real mag_floor;     /* rad; std of a clean field's heading error that is not white noise (residual soft
                                * iron, the field's inhomogeneity): counted once per mag_corr_t, reported as a floor */
    orient_real mag_corr_t;    /* s; correlation time of a clean field's heading errors */
} orient_ahrs_settings;

#ifndef ORIENT_AHRS_REST_SNAPS
#define ORIENT_AHRS_REST_SNAPS 4 /* 4 x AHRS_REST_MIN_T (0.5 s) = 2 s of rest are undone when rest ends */
#endif

/* Each part of the estimator (one source file each, firmware/core/src/ahrs_*.c) keeps its own state struct; the
 * estimator's one fixed-size state nests them. */

/* ahrs_strapdown.c: gyro integration into frame I */
typedef struct {
    orient_quat g;             /* body -> frame I */
    orient_vec3 prev_dtheta;   /* previous rotation increment (coning correction) */
    orient_vec3 last_w;        /* latest corrected rate (latency prediction, hard iron, scale loop) */
} orient_ahrs_strapdown_state;

/* ahrs_rest.c: rest detection */
typedef struct {
    orient_vec3 gyr_lp, acc_lp; /* low-passed gyro and accelerometer */
    orient_real t;              /* s still so far */
    orient_vec3 acc_ref;        /* filtered accelerometer when the current stillness began */
    bool init, rest;
} orient_ahrs_rest_state;

/* ahrs_incl.c: inclination (accelerometer low-passed in frame I) */
typedef struct {
    orient_quat a;             /* frame I -> 6D earth frame (rotation about horizontal axes) */
    orient_vec3 lp1, lp;       /* accelerometer in frame I, first and second low-pass stage */
    orient_real n;             /* samples filtered so far (1/n gain for a fast start), capped */
    orient_real ct;            /* s since the last correction of a */
    orient_real var;           /* rad^2, inclination error variance (uncertainty output) */
} orient_ahrs_incl_state;

/* ahrs_bias.c: gyro bias (at rest and in motion), scale-factor and cross-axis correction */
typedef struct {
    orient_vec3 b;             /* rad/s, the bias estimate */
    orient_real gm[9];         /* gyro correction matrix (row-major): the rate used is u + M u, u = gyr - bias */
    orient_real p[6];          /* rad^2/s^2, covariance of the bias estimate, packed symmetric: 00 01 02 11 12 22 */
    /* in-motion loop: low-passed rows x, y of R and R b_est (two stages), summed corrections; then the scale
     * loop's regressors: rows x, y of R (x) w (R_ia w_b for a = 0..2, b = 0..2) and R M w */
    orient_real lp1[28], lp[28];
    orient_real c[2], dt;      /* corrections and time summed over the decimation interval */
    orient_real var;           /* low-passed squared disagreement */
    int count;
    bool init;
    orient_vec3 snap[ORIENT_AHRS_REST_SNAPS]; /* bias every rest_min_t at rest; the oldest is restored when rest
                                                * ends (rest that was a slow start of motion) */
    orient_real snap_t;
} orient_ahrs_bias_state;

/* ahrs_heading.c: heading/vertical-bias Kalman filter and magnetic disturbance detection */
typedef struct {
    orient_quat h;             /* 6D earth -> 9D earth (rotation about +z) */
    orient_real var;           /* rad^2, heading error variance P_dd (uncertainty output) */
    orient_real pdv, pvv;      /* rad^2/s, rad^2/s^2: heading/vertical-bias cross-covariance, vertical-bias variance */
    orient_real sn2, sd2;      /* learned scatter (variance) of a clean field's relative norm and sin(dip) */
    orient_real n;             /* magnetometer samples used (capped) */
    orient_real ref_norm, ref_dip; /* reference field: norm and sin(dip) */
    orient_real ref_var;       /* relative^2, the reference's own variance */
    orient_real cand_norm, cand_dip, cand_t; /* candidate for a new homogeneous field */
    orient_real incons_t;      /* s the heading innovation has been inconsistent while the field passed */
    orient_real e2;            /* rad^2, low-passed squared heading innovation (about em) beyond its white noise */
    orient_real em;            /* rad, low-passed heading innovation (its mean over tau_mag_ref) */
    orient_real llr;           /* log-likelihood ratio (CUSUM): the field without the hard-iron estimate fits better */
    orient_real vt;            /* rad^2, the inclination variance seen through the dip at the last field sample */
    orient_real res;           /* rad, the heading innovation left after the last update (what the next should be) */
    orient_real jump, jump_t;  /* rad, s: a step of the heading innovation held out as a disturbance, and since when */
    orient_real ds2;           /* rad^2, learned scatter of the innovation's steps between samples */
    orient_real dist_t;        /* s the innovation has been gated/held out, or the field failed with a hard iron applied */
    orient_real since;         /* s since the last magnetometer sample used */
    bool dist, have_ref;
} orient_ahrs_heading_state;

/* ahrs_hardiron.c: normal equations of p2 - p1 = (R2 - R1) b + (u2 - u1) delay over sample pairs in frame I */
typedef struct {
    orient_vec3 b;             /* uT, the estimate applied (subtracted from the magnetometer) */
    orient_real delay;         /* s; estimated delay of the magnetometer against the gyro (by-product) */
    orient_real A[10];         /* packed symmetric 4x4 */
    orient_real y[4];
    orient_vec3 ref_p, ref_u;  /* reference sample: field and delay term in frame I, rotation g */
    orient_quat ref_g;
    orient_real since;         /* s since the reference sample */
    bool have_ref;
} orient_ahrs_hardiron_state;

typedef struct {
    orient_ahrs_settings s;
    int mode;                  /* orient_mode */
    uint32_t flags;
    double t_last;
    orient_real dt_nom;        /* s, nominal sample step (tracked) */
    orient_real gap_th;        /* s, steps longer than this are gaps */
    bool have_t;
    bool initialized;
    orient_ahrs_strapdown_state sd;
    orient_ahrs_rest_state rest;
    orient_ahrs_incl_state incl;
    orient_ahrs_bias_state bias;
    orient_ahrs_heading_state head;
    orient_ahrs_hardiron_state hi;
} orient_ahrs;

#ifdef __cplusplus
}
#endif

#endif
