/* SPDX-License-Identifier: MIT */
/*
 * m4f_main.c - a small bare-metal image that runs the Orient estimator (9D) on a Cortex-M4F, built and sized by
 * scripts/cross.sh m4f (firmware/mcu/README.md). It proves the portable core links with no OS: only the core's
 * sources, libm and this file.
 * The input is synthetic (a body turning about a tilted axis in a constant field), made on the chip, so the image
 * needs no data; the result goes to a volatile so nothing is optimized away.
 */
#include <math.h>
#include "orient.h"

volatile orient_quat m4f_result;
volatile uint32_t m4f_flags;

int main(void)
{
    static orient_ahrs ahrs; /* in .bss: the state's RAM shows up in the size report */
    const orient_real dt = ORIENT_R(0.01);
    int i;
    orient_ahrs_init(&ahrs, &orient_ahrs_default_settings, ORIENT_MODE_9D);
    for (i = 0; i < 1000; i++) {
        /* Body yawing at 0.5 rad/s: gravity stays on body z, the field turns in the body x-y plane. */
        orient_real yaw = ORIENT_R(0.5) * dt * (orient_real)i;
        orient_vec3 gyr = {ORIENT_R(0.0), ORIENT_R(0.0), ORIENT_R(0.5)};
        orient_vec3 acc = {ORIENT_R(0.0), ORIENT_R(0.0), ORIENT_R(9.81)};
        orient_vec3 mag = {ORIENT_R(20.0) * orient_sin(yaw), ORIENT_R(20.0) * orient_cos(yaw), ORIENT_R(-40.0)};
        /* The float-dt entry point: no double arithmetic on a single-precision FPU (see firmware/mcu/README.md). */
        m4f_flags = orient_ahrs_update_dt(&ahrs, dt, gyr, &acc, (i % 4 == 0) ? &mag : 0);
    }
    {
        orient_quat q = orient_ahrs_quat(&ahrs);
        m4f_result.w = q.w;
        m4f_result.x = q.x;
        m4f_result.y = q.y;
        m4f_result.z = q.z;
    }
    return 0;
}
