/* SPDX-License-Identifier: MIT */
/*
 * orient/mat3.h - 3x3 rotation matrices. m[row][col]; R acts on column vectors, v_world = R v_body.
 * Conventions: see orient/types.h.
 */
#ifndef ORIENT_MAT3_H
#define ORIENT_MAT3_H

#include "orient/types.h"

#ifdef __cplusplus
extern "C" {
#endif

orient_mat3 orient_mat3_identity(void);
orient_mat3 orient_mat3_mul(orient_mat3 a, orient_mat3 b);
orient_vec3 orient_mat3_mul_vec(orient_mat3 a, orient_vec3 v);
/* For a rotation, the transpose is the inverse. */
orient_mat3 orient_mat3_transpose(orient_mat3 a);
orient_real orient_mat3_det(orient_mat3 a);
/* q is normalized first (any non-zero scale gives the same rotation; zero/non-finite gives the identity). */
orient_mat3 orient_mat3_from_quat(orient_quat q);
/* Shepperd's method: robust for every sign of the trace; result is unit with w >= 0 (a drifted matrix gives the
 * nearby unit quaternion; a non-finite matrix gives the identity). */
orient_quat orient_mat3_to_quat(orient_mat3 r);
/* Rot(k, theta) by Euler's rotation theorem (Rodrigues' formula); a zero axis gives the identity. */
orient_mat3 orient_mat3_from_axis_angle(orient_vec3 axis, orient_real angle);
/* Re-orthonormalize a slightly drifted rotation matrix (symmetric error split, then row normalization; the
 * third row is rebuilt as row0 x row1, so det = +1). Rows too degenerate for that fall back to
 * orient_mat3_nearest_rotation. Cheaper than, but not quite, the nearest rotation. */
orient_mat3 orient_mat3_orthonormalize(orient_mat3 r);
/* Nearest rotation (polar decomposition, orthogonal factor with det +1) of a non-singular matrix: the R that
 * maximizes tr(R^T A), found SVD-free as the top eigenvector of Davenport's 4x4 matrix (Jacobi iteration).
 * For det A < 0 that is U diag(1, 1, -1) V^T of the SVD. Any scale of A. *ok = 1 on success; a singular
 * (|det| at rounding level of |A|^3) or non-finite matrix gives the identity and *ok = 0 (ok may be NULL). */
orient_mat3 orient_mat3_nearest_rotation(orient_mat3 a, int *ok);

#ifdef __cplusplus
}
#endif

#endif
