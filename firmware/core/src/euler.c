/* SPDX-License-Identifier: MIT */
/*
 * euler.c - roll-pitch-yaw (Rz Ry Rx) and Z-X-Z Euler angles (see orient/euler.h).
 *
 * Extraction follows Bernardes & Viollet, "Quaternion to Euler angles conversion: A direct, general and
 * computationally efficient method", PLOS ONE 17(11), 2022: the middle angle is 2 atan2 of two hypotenuses of
 * quaternion component pairs, the outer angles are sums and differences of two half-angle atan2's. Each
 * atan2 is well conditioned exactly where its pair is large, so the extracted angles reproduce the rotation
 * to rounding accuracy everywhere, gimbal lock included (the angle-by-angle formulas through asin lose half
 * the digits of pitch near +-90 deg).
 */
#include <math.h>
#include "orient/euler.h"
#include "orient/mat3.h"
#include "orient/quat.h"
#include "orient/vec3.h"

/* Gimbal lock is declared when the vanishing pair (a, b) of a unit quaternion, in the rotated coordinates
 * below (|(a, b, c, d)| = sqrt 2), is shorter than this. Snapping it to zero (pitch exactly +-pi/2, roll 0)
 * moves the quaternion by |(a, b)| / sqrt 2, i.e. the rotation by at most sqrt 2 * 8 eps rad: rounding level. */
#define EULER_GIMBAL_HYPOT (8 * ORIENT_EPSILON)

static orient_real hypot2(orient_real a, orient_real b)
{
    /* Unit quaternion components: no overflow or harmful underflow, so the plain form is accurate. */
    return orient_sqrt(a * a + b * b);
}

/* Wrap an angle in (-2 pi, 2 pi] (a sum of two atan2 values) to (-pi, pi]. */
static orient_real wrap_pi(orient_real a)
{
    if (a > ORIENT_PI) return a - 2 * ORIENT_PI;
    if (a <= -ORIENT_PI) return a + 2 * ORIENT_PI;
    return a;
}

static int vec3_isfinite(orient_vec3 v)
{
    return isfinite(v.x) && isfinite(v.y) && isfinite(v.z);
}

orient_quat orient_quat_from_rpy(orient_vec3 rpy)
{
    /* qz(yaw) (x) qy(pitch) (x) qx(roll), expanded; not sign-folded. */
    orient_real cr, sr, cp, sp, cy, sy;
    if (!vec3_isfinite(rpy)) return orient_quat_identity();
    cr = orient_cos(ORIENT_R(0.5) * rpy.x); sr = orient_sin(ORIENT_R(0.5) * rpy.x);
    cp = orient_cos(ORIENT_R(0.5) * rpy.y); sp = orient_sin(ORIENT_R(0.5) * rpy.y);
    cy = orient_cos(ORIENT_R(0.5) * rpy.z); sy = orient_sin(ORIENT_R(0.5) * rpy.z);
    return orient_quat_make(cy * cp * cr + sy * sp * sr, cy * cp * sr - sy * sp * cr,
                            cy * sp * cr + sy * cp * sr, sy * cp * cr - cy * sp * sr);
}

orient_vec3 orient_quat_to_rpy(orient_quat q)
{
    /* With A, B, C the half yaw, pitch, roll angles, the expansion above gives
     *   w - y = (cB - sB) cos(A + C),  z + x = (cB - sB) sin(A + C),
     *   w + y = (cB + sB) cos(A - C),  z - x = (cB + sB) sin(A - C),
     * and cB - sB = sqrt2 cos(B + pi/4), cB + sB = sqrt2 sin(B + pi/4). */
    orient_real a, b, c, d, hab, hcd, pitch, sum, dif;
    q = orient_quat_normalize(q);
    a = q.w - q.y; b = q.z + q.x;
    c = q.w + q.y; d = q.z - q.x;
    hab = hypot2(a, b);
    hcd = hypot2(c, d);
    if (hab < EULER_GIMBAL_HYPOT) { /* pitch = +pi/2: only yaw - roll = 2 (A - C) is defined */
        return orient_vec3_make(0, ORIENT_PI / 2, wrap_pi(2 * orient_atan2(d, c)));
    }
    if (hcd < EULER_GIMBAL_HYPOT) { /* pitch = -pi/2: only yaw + roll = 2 (A + C) is defined */
        return orient_vec3_make(0, -ORIENT_PI / 2, wrap_pi(2 * orient_atan2(b, a)));
    }
    pitch = 2 * orient_atan2(hcd, hab) - ORIENT_PI / 2;
    sum = orient_atan2(b, a); /* A + C (mod pi) */
    dif = orient_atan2(d, c); /* A - C (mod pi) */
    return orient_vec3_make(wrap_pi(sum - dif), pitch, wrap_pi(sum + dif));
}

orient_mat3 orient_mat3_from_rpy(orient_vec3 rpy)
{
    orient_real cr, sr, cp, sp, cy, sy;
    orient_mat3 r;
    if (!vec3_isfinite(rpy)) return orient_mat3_identity();
    cr = orient_cos(rpy.x); sr = orient_sin(rpy.x);
    cp = orient_cos(rpy.y); sp = orient_sin(rpy.y);
    cy = orient_cos(rpy.z); sy = orient_sin(rpy.z);
    r.m[0][0] = cy * cp;
    r.m[0][1] = cy * sp * sr - sy * cr;
    r.m[0][2] = cy * sp * cr + sy * sr;
    r.m[1][0] = sy * cp;
    r.m[1][1] = sy * sp * sr + cy * cr;
    r.m[1][2] = sy * sp * cr - cy * sr;
    r.m[2][0] = -sp;
    r.m[2][1] = cp * sr;
    r.m[2][2] = cp * cr;
    return r;
}

orient_vec3 orient_mat3_to_rpy(orient_mat3 r)
{
    /* Shepperd's conversion is accurate for every rotation, so the quaternion path loses nothing. */
    return orient_quat_to_rpy(orient_mat3_to_quat(r));
}

orient_quat orient_quat_from_zxz(orient_vec3 zxz)
{
    /* qz(a) (x) qx(b) (x) qz(c), expanded; not sign-folded. */
    orient_real ha, hb, hc;
    if (!vec3_isfinite(zxz)) return orient_quat_identity();
    ha = ORIENT_R(0.5) * zxz.x; hb = ORIENT_R(0.5) * zxz.y; hc = ORIENT_R(0.5) * zxz.z;
    return orient_quat_make(orient_cos(hb) * orient_cos(ha + hc), orient_sin(hb) * orient_cos(ha - hc),
                            orient_sin(hb) * orient_sin(ha - hc), orient_cos(hb) * orient_sin(ha + hc));
}

orient_vec3 orient_quat_to_zxz(orient_quat q)
{
    /* From the expansion: w = cB cos(A + C), z = cB sin(A + C), x = sB cos(A - C), y = sB sin(A - C). */
    orient_real hwz, hxy, sum, dif;
    q = orient_quat_normalize(q);
    hwz = hypot2(q.w, q.z);
    hxy = hypot2(q.x, q.y);
    if (hxy < EULER_GIMBAL_HYPOT) { /* b = 0: only a + c is defined */
        return orient_vec3_make(wrap_pi(2 * orient_atan2(q.z, q.w)), 0, 0);
    }
    if (hwz < EULER_GIMBAL_HYPOT) { /* b = pi: only a - c is defined */
        return orient_vec3_make(wrap_pi(2 * orient_atan2(q.y, q.x)), ORIENT_PI, 0);
    }
    sum = orient_atan2(q.z, q.w);
    dif = orient_atan2(q.y, q.x);
    return orient_vec3_make(wrap_pi(sum + dif), 2 * orient_atan2(hxy, hwz), wrap_pi(sum - dif));
}

orient_mat3 orient_mat3_from_zxz(orient_vec3 zxz)
{
    orient_real ca, sa, cb, sb, cc, sc;
    orient_mat3 r;
    if (!vec3_isfinite(zxz)) return orient_mat3_identity();
    ca = orient_cos(zxz.x); sa = orient_sin(zxz.x);
    cb = orient_cos(zxz.y); sb = orient_sin(zxz.y);
    cc = orient_cos(zxz.z); sc = orient_sin(zxz.z);
    /* Rz(a) Rx(b) Rz(c) */
    r.m[0][0] = ca * cc - sa * cb * sc;
    r.m[0][1] = -ca * sc - sa * cb * cc;
    r.m[0][2] = sa * sb;
    r.m[1][0] = sa * cc + ca * cb * sc;
    r.m[1][1] = -sa * sc + ca * cb * cc;
    r.m[1][2] = -ca * sb;
    r.m[2][0] = sb * sc;
    r.m[2][1] = sb * cc;
    r.m[2][2] = cb;
    return r;
}

orient_vec3 orient_mat3_to_zxz(orient_mat3 r)
{
    return orient_quat_to_zxz(orient_mat3_to_quat(r));
}
