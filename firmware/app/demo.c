/* SPDX-License-Identifier: MIT */
/*
 * demo.c - `orientd --demo`: the rotation core at work, printed. Every number below is computed by the core
 * (orient/quat.h, euler.h, interp.h, mat3.h) at run time; nothing is canned.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "demo.h"
#include "orient/config.h"
#include "orient/euler.h"
#include "orient/interp.h"
#include "orient/mat3.h"
#include "orient/quat.h"
#include "orient/vec3.h"

#define DEG (180.0 / 3.14159265358979323846)

static double deg(orient_real rad) { return (double)rad * DEG; }

static void print_q(const char *label, orient_quat q)
{
    orient_vec3 e = orient_quat_to_rpy(q);
    printf("  %-22s q = (%+.6f %+.6f %+.6f %+.6f)  rpy = (%+8.3f %+8.3f %+8.3f) deg\n", label, (double)q.w,
           (double)q.x, (double)q.y, (double)q.z, deg(e.x), deg(e.y), deg(e.z));
}

static orient_quat rpy_deg(double r, double p, double y)
{
    return orient_quat_from_rpy(orient_vec3_make((orient_real)(r / DEG), (orient_real)(p / DEG), (orient_real)(y / DEG)));
}

int orientd_demo_main(int argc, char **argv)
{
    int i;
    char label[64];
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
            printf("usage: %s --demo\n  prints slerp, a spline, exp/log and gimbal-lock examples computed by the "
                   "Orient rotation core (%s precision)\n", argv[0], ORIENT_DOUBLE ? "double" : "single");
            return 0;
        }
    }
    printf("Orient rotation core demo (%s precision; quaternions w x y z, Hamilton, body->world ENU;\n"
           "rpy = roll pitch yaw with R = Rz(yaw) Ry(pitch) Rx(roll))\n\n", ORIENT_DOUBLE ? "double" : "single");

    {
        orient_quat a = rpy_deg(0, 0, 0), b = rpy_deg(30, -20, 120);
        printf("slerp from rpy (0, 0, 0) to (30, -20, 120) deg, angle %.3f deg:\n",
               deg(orient_quat_angle_between(a, b)));
        for (i = 0; i <= 4; i++) {
            orient_real t = (orient_real)i / 4;
            orient_quat q = orient_quat_slerp(a, b, t);
            snprintf(label, sizeof label, "t = %.2f (%.2f deg)", (double)t, deg(orient_quat_angle_between(a, q)));
            print_q(label, q);
        }
    }

    {
        orient_quat knots[4];
        orient_real times[4] = {0, 1, ORIENT_R(1.5), 3};
        orient_qspline sp;
        knots[0] = rpy_deg(0, 0, 0);
        knots[1] = rpy_deg(45, 0, 90);
        knots[2] = rpy_deg(45, 30, 180);
        knots[3] = rpy_deg(0, 10, -90);
        if (orient_qspline_init(&sp, knots, times, 4) != 0) {
            fprintf(stderr, "orientd --demo: spline init failed\n");
            return 1;
        }
        printf("\ncumulative cubic B-spline through 4 orientations at t = 0, 1, 1.5, 3 s\n"
               "(interpolates the end knots, approximates the interior ones; omega = body rate, continuous):\n");
        for (i = 0; i < 4; i++) {
            snprintf(label, sizeof label, "knot %d (t = %.1f)", i, (double)times[i]);
            print_q(label, knots[i]);
        }
        for (i = 0; i <= 12; i++) {
            orient_real t = (orient_real)i * ORIENT_R(0.25);
            orient_vec3 w;
            orient_quat q = orient_qspline_eval(&sp, t, &w);
            snprintf(label, sizeof label, "t = %.2f s", (double)t);
            print_q(label, q);
            printf("  %-22s omega = (%+.4f %+.4f %+.4f) rad/s\n", "", (double)w.x, (double)w.y, (double)w.z);
        }
    }

    {
        const double angles[] = {0, 1e-8, 1e-3, 1.0, 3.14159, 3.14159265358979};
        printf("\nexp / log round trip about axis (1, 2, 3)/|.|: log returns angles in [0, pi] (past pi, w < 0 is\n"
               "folded to the other side), so the round trip exp(log(q)) is compared with q as a rotation:\n");
        for (i = 0; i < (int)(sizeof angles / sizeof angles[0]); i++) {
            orient_vec3 ax = orient_vec3_normalize(orient_vec3_make(1, 2, 3));
            orient_vec3 v = orient_vec3_scale(ax, (orient_real)angles[i]);
            orient_quat q = orient_quat_exp(v);
            orient_vec3 l = orient_quat_log(q);
            double err = (double)orient_quat_angle_between(orient_quat_exp(l), q);
            printf("  angle %-16.15g exp = (%+.9f %+.3e %+.3e %+.3e)  |log| = %-12.9g err %.1e rad\n", angles[i],
                   (double)q.w, (double)q.x, (double)q.y, (double)q.z, (double)orient_vec3_norm(l), err);
        }
    }

    {
        orient_quat a = rpy_deg(0, 90, 0), b = rpy_deg(90, 90, 90);
        orient_vec3 ea = orient_quat_to_rpy(a), eb = orient_quat_to_rpy(b);
        printf("\ngimbal lock: at pitch 90 deg only yaw - roll is defined.\n");
        printf("  rpy (0, 90, 0)    -> q = (%+.6f %+.6f %+.6f %+.6f) -> rpy (%g, %g, %g) deg\n", (double)a.w,
               (double)a.x, (double)a.y, (double)a.z, deg(ea.x), deg(ea.y), deg(ea.z));
        printf("  rpy (90, 90, 90)  -> q = (%+.6f %+.6f %+.6f %+.6f) -> rpy (%g, %g, %g) deg\n", (double)b.w,
               (double)b.x, (double)b.y, (double)b.z, deg(eb.x), deg(eb.y), deg(eb.z));
        printf("  angle between them: %.3g deg (the same orientation; extraction is canonical, roll = 0)\n",
               deg(orient_quat_angle_between(a, b)));
    }

    {
        orient_mat3 r = orient_mat3_from_quat(rpy_deg(10, 20, 30)), d = r, n, o;
        int ok = 0;
        d.m[0][1] += ORIENT_R(0.01);
        d.m[2][0] -= ORIENT_R(0.02);
        d.m[1][1] *= ORIENT_R(1.03);
        n = orient_mat3_nearest_rotation(d, &ok);
        o = orient_mat3_orthonormalize(d);
        printf("\na drifted rotation matrix (det %.5f) repaired:\n", (double)orient_mat3_det(d));
        printf("  nearest rotation (polar):  det %.7f, %.4f deg from the original\n", (double)orient_mat3_det(n),
               deg(orient_quat_angle_between(orient_mat3_to_quat(n), orient_mat3_to_quat(r))));
        printf("  re-orthonormalized (DCM):  det %.7f, %.4f deg from the original\n", (double)orient_mat3_det(o),
               deg(orient_quat_angle_between(orient_mat3_to_quat(o), orient_mat3_to_quat(r))));
    }
    return 0;
}
