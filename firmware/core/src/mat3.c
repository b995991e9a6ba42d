/* SPDX-License-Identifier: MIT */
/*
 * mat3.c - 3x3 rotation matrices (see orient/mat3.h). m[row][col], v_world = R v_body.
 */
#include <math.h>
#include <stddef.h>
#include "orient/mat3.h"
#include "orient/quat.h"
#include "orient/vec3.h"

orient_mat3 orient_mat3_identity(void)
{
    orient_mat3 r = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
    return r;
}

orient_mat3 orient_mat3_mul(orient_mat3 a, orient_mat3 b)
{
    orient_mat3 r;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
    return r;
}

orient_vec3 orient_mat3_mul_vec(orient_mat3 a, orient_vec3 v)
{
    return orient_vec3_make(a.m[0][0] * v.x + a.m[0][1] * v.y + a.m[0][2] * v.z,
                            a.m[1][0] * v.x + a.m[1][1] * v.y + a.m[1][2] * v.z,
                            a.m[2][0] * v.x + a.m[2][1] * v.y + a.m[2][2] * v.z);
}

orient_mat3 orient_mat3_transpose(orient_mat3 a)
{
    orient_mat3 r;
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) r.m[i][j] = a.m[j][i];
    return r;
}

orient_real orient_mat3_det(orient_mat3 a)
{
    return a.m[0][0] * (a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1]) -
           a.m[0][1] * (a.m[1][0] * a.m[2][2] - a.m[1][2] * a.m[2][0]) +
           a.m[0][2] * (a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0]);
}

static int mat3_isfinite(const orient_mat3 *a)
{
    int i, j;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if (!isfinite(a->m[i][j])) return 0;
    return 1;
}

orient_mat3 orient_mat3_from_quat(orient_quat q)
{
    orient_mat3 r;
    orient_real ww, xx, yy, zz, xy, xz, yz, wx, wy, wz;
    q = orient_quat_normalize(q); /* non-unit input is a scaled rotation; zero/non-finite gives identity */
    ww = q.w * q.w; xx = q.x * q.x; yy = q.y * q.y; zz = q.z * q.z;
    xy = q.x * q.y; xz = q.x * q.z; yz = q.y * q.z;
    wx = q.w * q.x; wy = q.w * q.y; wz = q.w * q.z;
    r.m[0][0] = ww + xx - yy - zz;
    r.m[0][1] = 2 * (xy - wz);
    r.m[0][2] = 2 * (xz + wy);
    r.m[1][0] = 2 * (xy + wz);
    r.m[1][1] = ww - xx + yy - zz;
    r.m[1][2] = 2 * (yz - wx);
    r.m[2][0] = 2 * (xz - wy);
    r.m[2][1] = 2 * (yz + wx);
    r.m[2][2] = ww - xx - yy + zz;
    return r;
}

orient_quat orient_mat3_to_quat(orient_mat3 r)
{
    /* Shepperd, "Quaternion from rotation matrix", J. Guidance and Control 1(3), 1978: take the square root
     * of the largest of 1+tr, 1+2 r00-tr, 1+2 r11-tr, 1+2 r22-tr (that one is >= 1 for any matrix, so no
     * cancellation and no negative sqrt argument), the other components from the off-diagonal sums and
     * differences. The result is normalized (a drifted matrix gives the nearby unit quaternion) with w >= 0. */
    const orient_real (*m)[3] = (const orient_real(*)[3])r.m;
    orient_real tr, s;
    orient_quat q;
    if (!mat3_isfinite(&r)) return orient_quat_identity();
    tr = m[0][0] + m[1][1] + m[2][2];
    if (tr >= m[0][0] && tr >= m[1][1] && tr >= m[2][2]) {
        s = 2 * orient_sqrt(1 + tr); /* s = 4 w */
        q = orient_quat_make(s / 4, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s);
    } else if (m[0][0] >= m[1][1] && m[0][0] >= m[2][2]) {
        s = 2 * orient_sqrt(1 + 2 * m[0][0] - tr); /* s = 4 x */
        q = orient_quat_make((m[2][1] - m[1][2]) / s, s / 4, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s);
    } else if (m[1][1] >= m[2][2]) {
        s = 2 * orient_sqrt(1 + 2 * m[1][1] - tr); /* s = 4 y */
        q = orient_quat_make((m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, s / 4, (m[1][2] + m[2][1]) / s);
    } else {
        s = 2 * orient_sqrt(1 + 2 * m[2][2] - tr); /* s = 4 z */
        q = orient_quat_make((m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, s / 4);
    }
    q = orient_quat_normalize(q);
    if (q.w < 0) q = orient_quat_make(-q.w, -q.x, -q.y, -q.z);
    return q;
}

orient_mat3 orient_mat3_from_axis_angle(orient_vec3 axis, orient_real angle)
{
    /* Rodrigues: R = I + sin(a) K + (1 - cos a) K^2, with 1 - cos a = 2 sin^2(a/2) (no cancellation at small a). */
    orient_vec3 u = orient_vec3_normalize(axis);
    orient_real s, c1, h;
    orient_mat3 r;
    if (!isfinite(angle) || !(orient_vec3_dot(u, u) > 0)) return orient_mat3_identity();
    s = orient_sin(angle);
    h = orient_sin(ORIENT_R(0.5) * angle);
    c1 = 2 * h * h;
    r.m[0][0] = 1 - c1 * (u.y * u.y + u.z * u.z);
    r.m[1][1] = 1 - c1 * (u.x * u.x + u.z * u.z);
    r.m[2][2] = 1 - c1 * (u.x * u.x + u.y * u.y);
    r.m[0][1] = c1 * u.x * u.y - s * u.z;
    r.m[1][0] = c1 * u.x * u.y + s * u.z;
    r.m[0][2] = c1 * u.x * u.z + s * u.y;
    r.m[2][0] = c1 * u.x * u.z - s * u.y;
    r.m[1][2] = c1 * u.y * u.z - s * u.x;
    r.m[2][1] = c1 * u.y * u.z + s * u.x;
    return r;
}

static orient_vec3 mat3_row(const orient_mat3 *a, int i)
{
    return orient_vec3_make(a->m[i][0], a->m[i][1], a->m[i][2]);
}

orient_mat3 orient_mat3_orthonormalize(orient_mat3 r)
{
    /* Premerlani & Bizard, "Direction Cosine Matrix IMU: Theory" (2009), eqs. 18-21: the non-orthogonality
     * e = x.y is split half to each of the first two rows, z is rebuilt as x cross y (so det = +1), and each
     * row is normalized. Rows that are zero, parallel or non-finite cannot be repaired this way: then the
     * nearest rotation (identity for a singular matrix) is returned instead. */
    orient_vec3 x = mat3_row(&r, 0), y = mat3_row(&r, 1), z;
    orient_real e = orient_vec3_dot(x, y) / 2;
    orient_vec3 x2 = orient_vec3_normalize(orient_vec3_sub(x, orient_vec3_scale(y, e)));
    orient_vec3 y2 = orient_vec3_normalize(orient_vec3_sub(y, orient_vec3_scale(x, e)));
    orient_mat3 o;
    z = orient_vec3_normalize(orient_vec3_cross(x2, y2));
    if (!(orient_vec3_dot(z, z) > 0) || !mat3_isfinite(&r)) return orient_mat3_nearest_rotation(r, NULL);
    /* Make y exactly orthogonal to x and z (the half split leaves an O(e^2) residue). */
    y2 = orient_vec3_cross(z, x2);
    o.m[0][0] = x2.x; o.m[0][1] = x2.y; o.m[0][2] = x2.z;
    o.m[1][0] = y2.x; o.m[1][1] = y2.y; o.m[1][2] = y2.z;
    o.m[2][0] = z.x;  o.m[2][1] = z.y;  o.m[2][2] = z.z;
    return o;
}

/* Eigenvector of the largest eigenvalue of a symmetric 4x4 matrix by cyclic Jacobi rotations
 * (Golub & Van Loan, "Matrix Computations", 4th ed., sec. 8.5.2). Converges quadratically; 30 sweeps are far
 * more than the 5-8 that float or double need. */
static void sym4_max_eigvec(orient_real a[4][4], orient_real v[4])
{
    orient_real e[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
    int sweep, p, q, k, best;
    for (sweep = 0; sweep < 30; sweep++) {
        orient_real off = 0, diag = 0;
        for (p = 0; p < 4; p++) {
            diag += a[p][p] * a[p][p];
            for (q = p + 1; q < 4; q++) off += a[p][q] * a[p][q];
        }
        if (!(off > ORIENT_EPSILON * ORIENT_EPSILON * diag)) break;
        for (p = 0; p < 3; p++) {
            for (q = p + 1; q < 4; q++) {
                orient_real apq = a[p][q], theta, t, c, s;
                if (!(orient_fabs(apq) > 0)) continue;
                theta = (a[q][q] - a[p][p]) / (2 * apq);
                /* t = tan of the rotation angle, the smaller root of t^2 + 2 theta t - 1 = 0. */
                if (orient_fabs(theta) > 1 / ORIENT_SQRT_EPSILON)
                    t = 1 / (2 * theta);
                else
                    t = 1 / (orient_fabs(theta) + orient_sqrt(theta * theta + 1)) * (theta < 0 ? -1 : 1);
                c = 1 / orient_sqrt(t * t + 1);
                s = t * c;
                for (k = 0; k < 4; k++) { /* A <- A J (columns p, q) */
                    orient_real akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for (k = 0; k < 4; k++) { /* A <- J^T A (rows p, q) */
                    orient_real apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for (k = 0; k < 4; k++) { /* E <- E J */
                    orient_real ekp = e[k][p], ekq = e[k][q];
                    e[k][p] = c * ekp - s * ekq;
                    e[k][q] = s * ekp + c * ekq;
                }
            }
        }
    }
    best = 0;
    for (k = 1; k < 4; k++)
        if (a[k][k] > a[best][best]) best = k;
    for (k = 0; k < 4; k++) v[k] = e[k][best];
}

orient_mat3 orient_mat3_nearest_rotation(orient_mat3 a, int *ok)
{
    /* The rotation R nearest to A in the Frobenius norm maximizes tr(R^T A) = q^T K q over unit q, K the
     * symmetric 4x4 matrix below (Davenport's q-method; Horn, "Closed-form solution of absolute orientation
     * using unit quaternions", JOSA A 4(4), 1987; Bar-Itzhack, "New method for extracting the quaternion from
     * a rotation matrix", JGCD 23(6), 2000). So R is the eigenvector of K's largest eigenvalue: no SVD, det +1
     * by construction, and for det A > 0 it is the orthogonal polar factor of A. */
    orient_real k[4][4], v[4], mx = 0, fro2 = 0, det;
    const orient_real (*m)[3];
    int i, j;
    if (ok) *ok = 0;
    if (!mat3_isfinite(&a)) return orient_mat3_identity();
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            if (orient_fabs(a.m[i][j]) > mx) mx = orient_fabs(a.m[i][j]);
    if (!(mx > 0)) return orient_mat3_identity();
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            a.m[i][j] /= mx;
            fro2 += a.m[i][j] * a.m[i][j];
        }
    /* Singular: |det| no larger than the rounding of a determinant of entries of size |A|_F / sqrt 3. */
    det = orient_mat3_det(a);
    if (!(orient_fabs(det) > 4 * ORIENT_EPSILON * fro2 * orient_sqrt(fro2 / 3) / 3)) return orient_mat3_identity();
    m = (const orient_real(*)[3])a.m;
    k[0][0] = m[0][0] + m[1][1] + m[2][2];
    k[1][1] = m[0][0] - m[1][1] - m[2][2];
    k[2][2] = -m[0][0] + m[1][1] - m[2][2];
    k[3][3] = -m[0][0] - m[1][1] + m[2][2];
    k[0][1] = k[1][0] = m[2][1] - m[1][2];
    k[0][2] = k[2][0] = m[0][2] - m[2][0];
    k[0][3] = k[3][0] = m[1][0] - m[0][1];
    k[1][2] = k[2][1] = m[0][1] + m[1][0];
    k[1][3] = k[3][1] = m[0][2] + m[2][0];
    k[2][3] = k[3][2] = m[1][2] + m[2][1];
    sym4_max_eigvec(k, v);
    if (ok) *ok = 1;
    return orient_mat3_from_quat(orient_quat_make(v[0], v[1], v[2], v[3]));
}
