/* SPDX-License-Identifier: MIT */
/*
 * ahrs_sim.h - helpers shared by the estimator tests (tests/c/test_ahrs*.c): a body moving through a known field,
 * sensor readings from it, and error measures. Everything static (each test is one executable).
 */
#ifndef ORIENT_TEST_AHRS_SIM_H
#define ORIENT_TEST_AHRS_SIM_H

#include <math.h>
#include <stdint.h>

#include "orient/ahrs.h"
#include "orient/quat.h"
#include "orient/vec3.h"

#define DEG (3.14159265358979 / 180.0)
static const orient_vec3 G_WORLD = {0, 0, (orient_real)9.81};
static const orient_vec3 M_WORLD = {0, (orient_real)16.0, (orient_real)-42.0}; /* Berlin-like: north, down */

static inline orient_vec3 v3(double x, double y, double z)
{
    return orient_vec3_make((orient_real)x, (orient_real)y, (orient_real)z);
}

/* body-frame readings of a world vector for orientation q */
static inline orient_vec3 to_body(orient_quat q, orient_vec3 w)
{
    return orient_quat_rotate(orient_quat_conj(q), w);
}

static inline double angle_deg(orient_quat a, orient_quat b)
{
    return (double)orient_quat_angle_between(a, b) / DEG;
}

/* inclination error: angle between the estimated and true "up" seen in the body */
static inline double incl_err_deg(orient_quat est, orient_quat truth)
{
    orient_vec3 ue = to_body(est, v3(0, 0, 1)), ut = to_body(truth, v3(0, 0, 1));
    double c = (double)orient_vec3_dot(ue, ut);
    return acos(c > 1 ? 1 : c) / DEG;
}

/* signed heading error (deg) of the body x axis (or y where x points nearly up) */
static inline double heading_err_signed_deg(orient_quat est, orient_quat truth)
{
    orient_vec3 xe = orient_quat_rotate(est, v3(1, 0, 0)), xt = orient_quat_rotate(truth, v3(1, 0, 0));
    double d = atan2((double)xe.y, (double)xe.x) - atan2((double)xt.y, (double)xt.x);
    while (d > 3.14159265358979) d -= 2 * 3.14159265358979;
    while (d < -3.14159265358979) d += 2 * 3.14159265358979;
    return d / DEG;
}

static inline double heading_err_deg(orient_quat est, orient_quat truth)
{
    return fabs(heading_err_signed_deg(est, truth));
}

/* heading error (deg) as the benchmarks score it: of e = est (x) truth^-1 in the world frame, 2 atan(|e_z / e_w|)
 * (defined at any attitude, unlike the heading of one body axis, which a small tilt error swings where that axis
 * points nearly up) */
static inline double world_heading_err_deg(orient_quat est, orient_quat truth)
{
    orient_quat d = orient_quat_mul(est, orient_quat_conj(truth));
    return 2 * atan(fabs((double)d.z / (double)d.w)) / DEG;
}

/* a smooth rotation about changing axes (rad/s), amplitude scaled by amp */
static inline orient_vec3 wander_rate(double t, double amp)
{
    return v3(amp * 0.8 * sin(0.37 * t), amp * 0.6 * sin(0.23 * t + 1), amp * 1.0 * cos(0.11 * t));
}

/* tiny deterministic noise generator (xorshift, Box-Muller) */
static uint32_t sim_rng_ = 12345u;
static inline double sim_uniform(void)
{
    sim_rng_ ^= sim_rng_ << 13;
    sim_rng_ ^= sim_rng_ >> 17;
    sim_rng_ ^= sim_rng_ << 5;
    return ((double)sim_rng_ + 0.5) / 4294967296.0;
}
static inline double sim_gauss(void)
{
    return sqrt(-2 * log(sim_uniform())) * cos(2 * 3.14159265358979 * sim_uniform());
}
static inline orient_vec3 sim_noise3(double sigma)
{
    return v3(sigma * sim_gauss(), sigma * sim_gauss(), sigma * sim_gauss());
}

#endif
