# SPDX-License-Identifier: MIT
"""Rotation math, the numpy twin of the firmware core (firmware/core/include/orient/{quat,mat3,euler,interp}.h).

Conventions (../shared/CONVENTIONS.md, binding):
  - Quaternions are Hamilton (i j = k), scalar first: arrays of shape (..., 4) holding (w, x, y, z).
  - q maps body vectors into the world (ENU): v_world = q (x) (0, v) (x) q*. q and -q are the same rotation.
  - Rotation vectors are axis * angle (rad), shape (..., 3); the zero vector is the identity.
  - Matrices are (..., 3, 3), m[..., row, col], acting on column vectors: v_world = R @ v_body.
  - Euler: roll-pitch-yaw stored (roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll) (intrinsic Z-Y'-X'');
    Z-X-Z stored (a, b, c) with R = Rz(a) Rx(b) Rz(c). Radians.

Every function broadcasts over leading dimensions and is total: degenerate input gives the result the C header
documents (zero quaternion -> identity, zero axis -> identity, singular matrix -> identity), never NaN from a
valid input. Float64 throughout; thresholds derive from the float64 machine epsilon ``EPS`` (as the C core's
derive from ORIENT_EPSILON), never magic numbers. Where scipy is needed at a boundary, convert scalar order
explicitly (scipy's Rotation is scalar last).

The shared vectors tests/vectors/rotation.txt (an independent scipy oracle) hold this module and the C core
together; tests/python/test_rotation.py checks every line.
"""
from __future__ import annotations

import numpy as np

EPS = float(np.finfo(np.float64).eps)
# Below this angle the Taylor series of sin(x/2)/x to the x^4 term is exact to rounding
# (the first dropped term is x^6/322560 relative, < EPS when x < EPS^(1/4)); see Sophus' SO3::exp.
_SERIES_ANGLE = EPS**0.25
# nlerp is off the geodesic by phi^3/60 rad; below sqrt(EPS) that is far under rounding (the C core's choice).
_SLERP_NLERP = EPS**0.5
# A gimbal-lock axis pair counts as zero when it is at rounding level relative to the other pair.
_GIMBAL = 8.0 * EPS

__all__ = [
    "quat_identity", "quat_mul", "quat_conj", "quat_inv", "quat_norm", "quat_dot", "quat_normalize",
    "quat_canonical", "quat_rotate", "quat_angle_between", "quat_exp", "quat_log", "quat_from_axis_angle",
    "quat_to_axis_angle", "quat_integrate", "mat_from_quat", "mat_to_quat", "mat_from_axis_angle",
    "mat_orthonormalize", "mat_nearest_rotation", "quat_from_rpy", "quat_to_rpy", "mat_from_rpy", "mat_to_rpy",
    "quat_from_zxz", "quat_to_zxz", "mat_from_zxz", "mat_to_zxz", "nlerp", "slerp", "quat_pow", "QSpline",
]


def _arr(x, last: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 0 or a.shape[-1] != last:
        raise ValueError(f"{name} must have shape (..., {last}), got {a.shape}")
    return a


def _mat(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim < 2 or a.shape[-2:] != (3, 3):
        raise ValueError(f"{name} must have shape (..., 3, 3), got {a.shape}")
    return a


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # np.cross is slow for small arrays and handles broadcasting differently; write it out.
    ax, ay, az = a[..., 0], a[..., 1], a[..., 2]
    bx, by, bz = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=-1)


def _norm(v: np.ndarray) -> np.ndarray:
    """|v| over the last axis (keepdims), scaled by the largest component first so that tiny or huge but
    finite vectors neither underflow nor overflow (as the C core's normalize does)."""
    m = np.max(np.abs(v), axis=-1, keepdims=True)
    ok = (m > 0.0) & np.isfinite(m)
    ms = np.where(ok, m, 1.0)
    return np.where(ok, ms * np.sqrt(np.sum((v / ms) ** 2, axis=-1, keepdims=True)), np.where(m > 0.0, m, 0.0))


def _finite(v: np.ndarray) -> np.ndarray:
    return np.all(np.isfinite(v), axis=-1, keepdims=True)


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angle into (-pi, pi]."""
    a = np.asarray(a, dtype=np.float64)
    # only values outside move: a remainder taken everywhere would cost ulp(pi) absolute on tiny angles
    r = np.remainder(a + np.pi, 2.0 * np.pi) - np.pi  # [-pi, pi)
    r = np.where(r <= -np.pi, np.pi, r)
    return np.where((a > np.pi) | (a <= -np.pi), r, a)


# ------------------------------------------------------------------------------------------- quaternions
def quat_identity(shape=()) -> np.ndarray:
    """Identity quaternion(s) with the given leading shape."""
    shape = (shape,) if isinstance(shape, (int, np.integer)) else tuple(shape)
    q = np.zeros(shape + (4,))
    q[..., 0] = 1.0
    return q


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product a (x) b: apply b first, then a (for body->world maps). Bilinear, no normalization."""
    a = _arr(a, 4, "a")
    b = _arr(b, 4, "b")
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], axis=-1)


def quat_conj(q) -> np.ndarray:
    """(w, -x, -y, -z)."""
    q = _arr(q, 4, "q")
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_norm(q) -> np.ndarray:
    return np.linalg.norm(_arr(q, 4, "q"), axis=-1)


def quat_dot(a, b) -> np.ndarray:
    return np.sum(_arr(a, 4, "a") * _arr(b, 4, "b"), axis=-1)


def quat_inv(q) -> np.ndarray:
    """q* / |q|^2, valid for non-unit q; the zero (or non-finite) quaternion gives the identity."""
    q = _arr(q, 4, "q")
    n = _norm(q)
    ok = (n > 0.0) & np.isfinite(n) & _finite(q)
    ns = np.where(ok, n, 1.0)
    return np.where(ok, quat_conj(q) / ns / ns, quat_identity())


def quat_normalize(q) -> np.ndarray:
    """q / |q|; the zero or non-finite quaternion gives the identity."""
    q = _arr(q, 4, "q")
    n = _norm(q)
    ok = (n > 0.0) & np.isfinite(n) & _finite(q)
    return np.where(ok, q / np.where(ok, n, 1.0), quat_identity())


def quat_canonical(q) -> np.ndarray:
    """Sign representative with w >= 0; for w == 0 the first non-zero of x, y, z is positive."""
    q = _arr(q, 4, "q")
    nz = q != 0.0
    first = np.argmax(nz, axis=-1)  # index of the first non-zero component (0 if all zero)
    lead = np.take_along_axis(q, first[..., None], axis=-1)
    return np.where(lead < 0.0, -q, q)


def quat_rotate(q, v) -> np.ndarray:
    """q (x) (0, v) (x) q* for unit q, as v + w t + u x t with t = 2 u x v (two cross products)."""
    q = _arr(q, 4, "q")
    v = _arr(v, 3, "v")
    u = q[..., 1:]
    t = 2.0 * _cross(u, v)
    return v + q[..., :1] * t + _cross(u, t)


def quat_angle_between(a, b) -> np.ndarray:
    """Angle in [0, pi] of a^-1 (x) b, for any positive scale of a and b. atan2 of the vector and scalar
    parts, so exact near 0 and near pi (an acos of the dot product loses half the digits at both ends).
    A zero quaternion gives 0; non-finite input gives NaN (a measurement: NaN must not read as "no error")."""
    a = _arr(a, 4, "a")
    b = _arr(b, 4, "b")
    ma = np.max(np.abs(a), axis=-1, keepdims=True)
    mb = np.max(np.abs(b), axis=-1, keepdims=True)
    with np.errstate(invalid="ignore"):  # inf / inf: the NaN result is the documented one
        d = quat_mul(quat_conj(a / np.where(ma > 0.0, ma, 1.0)), b / np.where(mb > 0.0, mb, 1.0))
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def quat_exp(rotvec) -> np.ndarray:
    """Rotation vector -> unit quaternion (cos(|r|/2), sin(|r|/2) r/|r|); exact at zero and tiny angles.
    No sign folding: |r| > pi gives w < 0. A non-finite vector (or angle) gives the identity."""
    r = _arr(rotvec, 3, "rotvec")
    th = _norm(r)
    ok = np.isfinite(th) & _finite(r)
    r = np.where(ok, r, 0.0)
    th = np.where(ok, th, 0.0)
    small = th < _SERIES_ANGLE
    th2 = np.where(small, th, 0.0) ** 2  # the series only where it is used (no overflow warnings elsewhere)
    # sin(th/2)/th = 1/2 - th^2/48 + th^4/3840 - ...
    k = np.where(small, 0.5 - th2 / 48.0 + th2 * th2 / 3840.0, np.sin(0.5 * th) / np.where(small, 1.0, th))
    return np.concatenate([np.cos(0.5 * th), k * r], axis=-1)  # cos(th/2) is exact to rounding without a series


def quat_log(q) -> np.ndarray:
    """Unit quaternion -> rotation vector with angle in [0, pi]; w < 0 is folded (q ~ -q).
    q is normalized first (as in C), so the zero or a non-finite quaternion gives 0 (the identity)."""
    q = quat_normalize(q)
    q = np.where(q[..., :1] < 0.0, -q, q)
    w = q[..., :1]
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    # 2 atan(s/w)/s = (2/w)(1 - (s/w)^2/3 + (s/w)^4/5 - ...) for s << w: tiny angles
    series = s < _SERIES_ANGLE * w
    wsafe = np.where(series, w, 1.0)
    r2 = (s / wsafe) ** 2
    k_series = (2.0 / wsafe) * (1.0 - r2 / 3.0 + r2 * r2 / 5.0)
    k_atan = 2.0 * np.arctan2(s, w) / np.where(s > 0.0, s, 1.0)
    return np.where(series, k_series, np.where(s > 0.0, k_atan, 0.0)) * v


def quat_from_axis_angle(axis, angle) -> np.ndarray:
    """Rot(k, angle) = (cos(angle/2), sin(angle/2) k/|k|); k need not be unit; a zero axis, or a non-finite
    axis or angle, gives the identity."""
    k = _arr(axis, 3, "axis")
    angle = np.asarray(angle, dtype=np.float64)[..., None]
    n = _norm(k)
    ok = (n > 0.0) & np.isfinite(n) & _finite(k) & np.isfinite(angle)
    angle = np.where(ok, angle, 0.0)
    u = np.where(ok, k, 0.0) / np.where(ok, n, 1.0)
    c = np.broadcast_to(np.cos(0.5 * angle), np.broadcast_shapes(angle.shape, n.shape))
    q = np.concatenate([c, np.sin(0.5 * angle) * u], axis=-1)
    return np.where(ok, q, quat_identity())


def quat_to_axis_angle(q):
    """(axis (..., 3) unit, angle (...) in [0, pi]) of the canonical sign of q (so at angle pi the first
    non-zero axis component is positive); the identity gives axis (1, 0, 0) and angle 0."""
    q = quat_canonical(quat_normalize(q))
    v = q[..., 1:]
    s = _norm(v)
    ok = s > 0.0
    axis = np.where(ok, v / np.where(ok, s, 1.0), np.array([1.0, 0.0, 0.0]))
    angle = np.where(ok, 2.0 * np.arctan2(s, q[..., :1]), 0.0)[..., 0]
    return axis, angle


def quat_integrate(q, omega, dt) -> np.ndarray:
    """One strapdown step with a body-frame rate (rad/s) over dt (s): normalize(q (x) exp(omega dt))."""
    omega = _arr(omega, 3, "omega")
    dt = np.asarray(dt, dtype=np.float64)[..., None]
    return quat_normalize(quat_mul(q, quat_exp(omega * dt)))


def quat_pow(q, t) -> np.ndarray:
    """Geometric power q^t = exp(t log q), with log folded to [0, pi]: "the t-th part of the rotation".
    A non-finite t gives the identity."""
    t = np.asarray(t, dtype=np.float64)[..., None]
    return quat_exp(np.where(np.isfinite(t), t, 0.0) * quat_log(q))


# ------------------------------------------------------------------------------------------- matrices
def mat_from_quat(q) -> np.ndarray:
    """Rotation matrix of normalize(q) (a non-unit q is a scaled rotation; the zero or a non-finite
    quaternion gives the identity)."""
    q = quat_normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    xx, yy, zz = 2.0 * x * x, 2.0 * y * y, 2.0 * z * z
    xy, xz, yz = 2.0 * x * y, 2.0 * x * z, 2.0 * y * z
    wx, wy, wz = 2.0 * w * x, 2.0 * w * y, 2.0 * w * z
    return np.stack([
        np.stack([1.0 - (yy + zz), xy - wz, xz + wy], axis=-1),
        np.stack([xy + wz, 1.0 - (xx + zz), yz - wx], axis=-1),
        np.stack([xz - wy, yz + wx, 1.0 - (xx + yy)], axis=-1),
    ], axis=-2)


def mat_to_quat(m) -> np.ndarray:
    """Shepperd's method (J. Guidance and Control 1(3):223, 1978): of 4w^2, 4x^2, 4y^2, 4z^2 (from the trace
    and diagonal) pick the largest (>= 1 for a rotation, so no cancellation for any sign of the trace); the
    matching row of 4 q q^T (that entry and the off-diagonal sums/differences) is q times 4 w (or 4 x, ...),
    and normalizing it gives q without the square root. Result normalized (a drifted matrix gives the nearby
    unit quaternion), w >= 0; a non-finite matrix gives the identity."""
    m = _mat(m, "m")
    finite = np.all(np.isfinite(m), axis=(-2, -1))[..., None]
    m = np.where(finite[..., None], m, np.eye(3))
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    t = np.stack([1.0 + m00 + m11 + m22, 1.0 + m00 - m11 - m22, 1.0 - m00 + m11 - m22,
                  1.0 - m00 - m11 + m22], axis=-1)  # 4w^2, 4x^2, 4y^2, 4z^2 for a rotation
    cand = np.stack([
        np.stack([t[..., 0], m21 - m12, m02 - m20, m10 - m01], axis=-1),
        np.stack([m21 - m12, t[..., 1], m01 + m10, m02 + m20], axis=-1),
        np.stack([m02 - m20, m01 + m10, t[..., 2], m12 + m21], axis=-1),
        np.stack([m10 - m01, m02 + m20, m12 + m21, t[..., 3]], axis=-1),
    ], axis=-2)
    best = np.argmax(t, axis=-1)
    q = np.take_along_axis(cand, best[..., None, None], axis=-2)[..., 0, :]
    q = np.where(q[..., :1] < 0.0, -q, q)
    return np.where(finite, quat_normalize(q), quat_identity())


def mat_from_axis_angle(axis, angle) -> np.ndarray:
    """Rot(k, angle) by Rodrigues' formula I + sin(a) K + (1 - cos(a)) K^2; a zero axis, or a non-finite
    axis or angle, gives the identity."""
    k = _arr(axis, 3, "axis")
    angle = np.asarray(angle, dtype=np.float64)[..., None]
    n = _norm(k)
    ok = (n > 0.0) & np.isfinite(n) & _finite(k) & np.isfinite(angle)
    u = np.where(ok, k / np.where(ok, n, 1.0), 0.0)
    angle = np.where(ok, angle, 0.0)[..., None]
    ux, uy, uz = u[..., 0], u[..., 1], u[..., 2]
    zero = np.zeros_like(ux)
    kx = np.stack([np.stack([zero, -uz, uy], -1), np.stack([uz, zero, -ux], -1),
                   np.stack([-uy, ux, zero], -1)], axis=-2)
    # 1 - cos(a) = 2 sin^2(a/2): no cancellation at small angles
    return np.eye(3) + np.sin(angle) * kx + 2.0 * np.sin(0.5 * angle) ** 2 * (kx @ kx)


def mat_orthonormalize(r) -> np.ndarray:
    """Re-orthonormalize a slightly drifted rotation matrix (Premerlani & Bizard, "Direction Cosine Matrix
    IMU: Theory", 2009, eqs. 18-21): the rows' non-orthogonality e = x.y is split half to each of the first two
    rows, z is rebuilt as x cross y (so det = +1), each row is normalized, and y is finally rebuilt as z cross x
    (the half split leaves an O(e^2) residue). Rows that are zero, parallel or non-finite cannot be repaired this
    way: then the nearest rotation (identity for a singular matrix) is returned, as in C."""
    r = _mat(r, "r")
    finite = np.all(np.isfinite(r), axis=(-2, -1))[..., None]
    rs = np.where(finite[..., None], r, np.eye(3))
    x, y = rs[..., 0, :], rs[..., 1, :]
    e = 0.5 * np.sum(x * y, axis=-1, keepdims=True)

    def unit(v):
        n = _norm(v)
        ok = (n > 0.0) & np.isfinite(n) & _finite(v)
        return np.where(ok, v / np.where(ok, n, 1.0), 0.0), ok

    x2, _ = unit(x - e * y)
    y2, _ = unit(y - e * x)
    z, ok = unit(_cross(x2, y2))
    ok = ok & finite
    out = np.stack([x2, _cross(z, x2), z], axis=-2)
    if np.all(ok):
        return out
    return np.where(ok[..., None], out, mat_nearest_rotation(np.where(ok[..., None], np.eye(3), r)))


def mat_nearest_rotation(a, return_ok: bool = False):
    """The rotation nearest to a in the Frobenius norm (the R maximizing tr(R^T a)): for det a > 0 the
    orthogonal polar factor; for det a < 0 still a rotation, U diag(1, 1, -1) V^T. Computed here from the SVD
    (the C core gets the same R from Davenport's q-method). Singular or non-finite input gives the identity
    and ok = False, with C's test: after scaling a by its largest |entry|, |det a| <= 4 eps |a|_F^3 / 3^(3/2)
    (the rounding of a determinant of entries of that size). Returns R, or (R, ok) with return_ok=True."""
    a = _mat(a, "a")
    finite = np.all(np.isfinite(a), axis=(-2, -1))
    mx = np.max(np.abs(np.where(finite[..., None, None], a, 0.0)), axis=(-2, -1))
    ok = finite & (mx > 0.0)
    a_s = np.where(ok[..., None, None], a / np.where(ok, mx, 1.0)[..., None, None], np.eye(3))
    fro2 = np.sum(a_s * a_s, axis=(-2, -1))
    ok &= np.abs(np.linalg.det(a_s)) > 4.0 * EPS * fro2 * np.sqrt(fro2 / 3.0) / 3.0
    a_s = np.where(ok[..., None, None], a_s, np.eye(3))
    u, _, vt = np.linalg.svd(a_s)
    d = np.sign(np.linalg.det(u @ vt))
    u = u * np.stack([np.ones_like(d), np.ones_like(d), d], axis=-1)[..., None, :]
    rot = np.where(ok[..., None, None], u @ vt, np.eye(3))
    return (rot, ok) if return_ok else rot


# ------------------------------------------------------------------------------------------- Euler angles
def _elem_half(angle):
    a = 0.5 * np.asarray(angle, dtype=np.float64)
    return np.cos(a), np.sin(a)


def quat_from_rpy(rpy) -> np.ndarray:
    """qz(yaw) (x) qy(pitch) (x) qx(roll) from rpy = (roll, pitch, yaw); the elementary half-angle product,
    not sign-folded. Non-finite angles give the identity."""
    rpy = _arr(rpy, 3, "rpy")
    ok = _finite(rpy)
    rpy = np.where(ok, rpy, 0.0)
    cr, sr = _elem_half(rpy[..., 0])
    cp, sp = _elem_half(rpy[..., 1])
    cy, sy = _elem_half(rpy[..., 2])
    return np.stack([
        cy * cp * cr + sy * sp * sr,
        cy * cp * sr - sy * sp * cr,
        cy * sp * cr + sy * cp * sr,
        sy * cp * cr - cy * sp * sr,
    ], axis=-1)


def quat_to_rpy(q) -> np.ndarray:
    """(roll, pitch, yaw): roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2]. At gimbal lock (pitch = +-pi/2)
    only yaw -+ roll is defined and the canonical answer has roll = 0.

    Method (after Bernardes & Viollet, PLoS ONE 17(11):e0276302, 2022): q (x) qy(pi/2) is the proper
    Z-Y-Z rotation (yaw, pitch + pi/2, roll), whose half-angle sum and difference are plain atan2s of
    quaternion components: (yaw + roll)/2 = atan2(x + z, w - y), (yaw - roll)/2 = atan2(z - x, w + y).
    Each is well conditioned wherever it matters for the rotation, so the result is exact as a rotation
    right up to and at the singularity (an asin of -R20 is not). q is normalized first (zero or non-finite:
    the identity, as in C)."""
    q = quat_normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    a = np.hypot(w - y, x + z)  # sqrt2 |q| cos(beta/2), beta = pitch + pi/2
    b = np.hypot(x - z, w + y)  # sqrt2 |q| sin(beta/2)
    # sin(pitch) = -cos(beta) = (b^2 - a^2)/(2|q|^2) = 2(wy - xz)/|q|^2, cos(pitch) = sin(beta) = ab/|q|^2
    pitch = np.arctan2(2.0 * (w * y - x * z), a * b)
    hs = np.arctan2(x + z, w - y)
    hd = np.arctan2(z - x, w + y)
    lock_up = a <= _GIMBAL * b    # beta = pi, pitch = +pi/2: only yaw - roll = 2 hd defined
    lock_down = b <= _GIMBAL * a  # beta = 0, pitch = -pi/2: only yaw + roll = 2 hs defined
    yaw = np.where(lock_up, 2.0 * hd, np.where(lock_down, 2.0 * hs, hs + hd))
    roll = np.where(lock_up | lock_down, 0.0, hs - hd)
    return np.stack([_wrap(roll), pitch, _wrap(yaw)], axis=-1)


def mat_from_rpy(rpy) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll); non-finite angles give the identity."""
    rpy = _arr(rpy, 3, "rpy")
    rpy = np.where(_finite(rpy), rpy, 0.0)
    cr, sr = np.cos(rpy[..., 0]), np.sin(rpy[..., 0])
    cp, sp = np.cos(rpy[..., 1]), np.sin(rpy[..., 1])
    cy, sy = np.cos(rpy[..., 2]), np.sin(rpy[..., 2])
    return np.stack([
        np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], axis=-1),
        np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], axis=-1),
        np.stack([-sp, cp * sr, cp * cr], axis=-1),
    ], axis=-2)


def mat_to_rpy(m) -> np.ndarray:
    """quat_to_rpy of the Shepperd quaternion (one extraction, exact at the singularity)."""
    return quat_to_rpy(mat_to_quat(m))


def quat_from_zxz(zxz) -> np.ndarray:
    """qz(a) (x) qx(b) (x) qz(c) from zxz = (a, b, c); the elementary half-angle product, not sign-folded.
    Non-finite angles give the identity."""
    zxz = _arr(zxz, 3, "zxz")
    zxz = np.where(_finite(zxz), zxz, 0.0)
    ca, sa = _elem_half(zxz[..., 0])
    cb, sb = _elem_half(zxz[..., 1])
    cc, sc = _elem_half(zxz[..., 2])
    # with p = (a + c)/2, m = (a - c)/2: (cb cos p, sb cos m, sb sin m, cb sin p)
    return np.stack([cb * (ca * cc - sa * sc), sb * (ca * cc + sa * sc), sb * (sa * cc - ca * sc),
                     cb * (sa * cc + ca * sc)], axis=-1)


def quat_to_zxz(q) -> np.ndarray:
    """(a, b, c): a, c in (-pi, pi], b in [0, pi]. q = cos(b/2)(cos p, 0, 0, sin p) + sin(b/2)(0, cos m, sin m, 0)
    with p = (a + c)/2, m = (a - c)/2, so p, m and b are atan2s of component pairs (exact everywhere as a
    rotation). Gimbal lock b = 0 (only a + c defined) or b = pi (only a - c): canonical c = 0.
    q is normalized first (zero or non-finite: the identity)."""
    q = quat_normalize(q)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    cz = np.hypot(w, z)
    sxy = np.hypot(x, y)
    b = 2.0 * np.arctan2(sxy, cz)
    p = np.arctan2(z, w)
    m = np.arctan2(y, x)
    lock0 = sxy <= _GIMBAL * cz
    lockpi = cz <= _GIMBAL * sxy
    a = np.where(lock0, 2.0 * p, np.where(lockpi, 2.0 * m, p + m))
    c = np.where(lock0 | lockpi, 0.0, p - m)
    return np.stack([_wrap(a), b, _wrap(c)], axis=-1)


def mat_from_zxz(zxz) -> np.ndarray:
    """Rz(a) Rx(b) Rz(c)."""
    return mat_from_quat(quat_from_zxz(zxz))


def mat_to_zxz(m) -> np.ndarray:
    return quat_to_zxz(mat_to_quat(m))


# ------------------------------------------------------------------------------------------- interpolation
def nlerp(a, b, t) -> np.ndarray:
    """normalize((1 - t) a' + t b') with a', b' the normalized inputs and b' = +-b on a's hemisphere."""
    a = quat_normalize(a)
    b = quat_normalize(b)
    t = np.asarray(t, dtype=np.float64)[..., None]
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0.0, -b, b)
    return quat_normalize((1.0 - t) * a + t * b)


def slerp(a, b, t) -> np.ndarray:
    """Spherical linear interpolation along the shorter arc (a, b normalized first):
    (sin((1-t) phi) a + sin(t phi) b') / sin(phi), phi the angle between a and b' = +-b on S^3, from
    2 atan2(|a - b'|, |a + b'|) (exact at both ends, unlike acos of the dot product). Nearly parallel inputs
    (phi < sqrt(eps), where nlerp is off the geodesic by phi^3/60, far below rounding) use nlerp, as in C.
    t outside [0, 1] extrapolates; a non-finite t gives the identity."""
    a = quat_normalize(a)
    b = quat_normalize(b)
    t = np.asarray(t, dtype=np.float64)[..., None]
    b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0.0, -b, b)
    phi = 2.0 * np.arctan2(np.linalg.norm(a - b, axis=-1, keepdims=True),
                           np.linalg.norm(a + b, axis=-1, keepdims=True))
    near = phi < _SLERP_NLERP
    sphi = np.where(near, 1.0, np.sin(phi))
    out = quat_normalize((np.sin((1.0 - t) * phi) * a + np.sin(t * phi) * b) / sphi)
    out = np.where(near, quat_normalize((1.0 - t) * a + t * b), out)
    return np.where(np.isfinite(t), out, quat_identity())


class QSpline:
    """A C2 curve (continuous angular velocity) through n >= 1 orientations at strictly increasing times:
    the same curve as the C core's orient_qspline (firmware/core/src/interp.c), evaluated vectorized.

    Definition (Kim, Kim & Shin, SIGGRAPH 1995: a cumulative cubic B-spline on SO(3), non-uniform knots):
    the knots q_k are control points P_k and the times t_k the B-spline knots; control point k is the centre
    of the cubic basis N_k with support [t_(k-2), t_(k+2)]. Beyond the ends the times are extended at the end
    intervals' spacing. In the span [t_i, t_(i+1)], i in [0, n-2],
        q(t) = P_(i-1) (x) exp(B_1 d_i) (x) exp(B_2 d_(i+1)) (x) exp(B_3 d_(i+2)),
    with d_k = log(P_(k-1)^-1 P_k) (shorter arc; knots are normalized first) and the cumulative bases
    B_1 = N_i + N_(i+1) + N_(i+2), B_2 = N_(i+1) + N_(i+2), B_3 = N_(i+2) (Piegl & Tiller, "The NURBS Book",
    A2.2/A2.3). Two phantom control points P_-1 = P_0 exp(-d_0), d_0 = r_0 d_1, and d_n = r_1 d_(n-1), with
    r_0 = N_1/N_-1 at t_0 and r_1 = N_(n-2)/N_n at t_(n-1), make the curve INTERPOLATE the end knots; it
    APPROXIMATES the interior ones (within about a sixth of the knots' second difference). For n = 2 it runs
    along the geodesic (slerp's path). The body-frame rate is omega = sum_j Bdot_j d_j, each term rotated into
    the frame after the later factors (Sommer et al., CVPR 2020). Outside [t_0, t_(n-1)] the curve holds the
    end orientation with zero rate; n = 1 is constant; NaN t gives the first knot.
    """

    def __init__(self, knots, times):
        knots = _arr(knots, 4, "knots")
        times = np.asarray(times, dtype=np.float64)
        if knots.ndim != 2 or times.ndim != 1 or len(times) != len(knots):
            raise ValueError(f"QSpline needs knots (n, 4) and times (n,), got {knots.shape} and {times.shape}")
        n = len(times)
        if n == 0:
            raise ValueError("QSpline needs at least one knot")
        bad = np.flatnonzero(~np.isfinite(times))
        if bad.size:
            raise ValueError(f"QSpline: times[{bad[0]}] is not finite")
        bad = np.flatnonzero(~(np.diff(times) > 0.0))
        if bad.size:
            raise ValueError(f"QSpline: times must increase strictly, but times[{bad[0] + 1}] = "
                             f"{times[bad[0] + 1]!r} after {times[bad[0]]!r}")
        bad = np.flatnonzero(~np.all(np.isfinite(knots), axis=-1) | ~(np.sum(knots * knots, axis=-1) > 0.0))
        if bad.size:
            raise ValueError(f"QSpline: knots[{bad[0]}] is zero or not finite")
        self.knots = quat_normalize(knots)
        self.times = times.copy()
        self.n = n
        if n == 1:
            return
        t = self.times
        k = np.arange(-2, n + 2)  # extended knots tau_k, k in [-2, n+1], stored at index k + 2
        self._tau = np.where(k < 0, t[0] + k * (t[1] - t[0]),
                             np.where(k >= n, t[-1] + (k - n + 1) * (t[-1] - t[-2]), t[np.clip(k, 0, n - 1)]))
        d = np.zeros((n + 1, 3))
        d[1:n] = quat_log(quat_mul(quat_conj(self.knots[:-1]), self.knots[1:]))
        nb0, _ = self._basis(np.array([0]), np.array([t[0]]))
        nb1, _ = self._basis(np.array([n - 2]), np.array([t[-1]]))
        d[0] = d[1] * (nb0[0, 2] / nb0[0, 0])
        d[n] = d[n - 1] * (nb1[0, 1] / nb1[0, 3])
        self._d = d
        base = self.knots[np.maximum(np.arange(n - 1) - 1, 0)].copy()  # P_(i-1) for the span i
        base[0] = quat_mul(self.knots[0], quat_exp(-d[0]))  # phantom P_-1
        self._base = base

    def _basis(self, i, t):
        """The four cubic basis values N_(i-1..i+2) and their derivatives at t in span i (arrays of spans)."""
        def tau(k):
            return self._tau[k + 2]

        left = [None] + [t - tau(i + 1 - j) for j in (1, 2, 3)]
        right = [None] + [tau(i + j) - t for j in (1, 2, 3)]
        ndu = [[None] * 4 for _ in range(4)]
        ndu[0][0] = np.ones_like(t)
        for j in (1, 2, 3):
            saved = np.zeros_like(t)
            for r in range(j):
                ndu[j][r] = right[r + 1] + left[j - r]
                temp = ndu[r][j - 1] / ndu[j][r]
                ndu[r][j] = saved + right[r + 1] * temp
                saved = left[j - r] * temp
            ndu[j][j] = saved
        nb = np.stack([ndu[r][3] for r in range(4)], axis=-1)
        db = []
        for r in range(4):
            dr = np.zeros_like(t)
            if r >= 1:
                dr = dr + ndu[r - 1][2] / ndu[3][r - 1]
            if r <= 2:
                dr = dr - ndu[r][2] / ndu[3][r]
            db.append(3.0 * dr)
        return nb, np.stack(db, axis=-1)

    def eval(self, t):
        """(q (..., 4), omega (..., 3)): orientation and body-frame angular velocity (rad/s) at times t."""
        t = np.asarray(t, dtype=np.float64)
        shape = t.shape
        t = t.reshape(-1)
        n = self.n
        q = np.broadcast_to(self.knots[0], (len(t), 4)).copy()
        omega = np.zeros((len(t), 3))
        if n > 1:
            after = t > self.times[-1]
            q[after] = self.knots[-1]
            inside = np.flatnonzero((t >= self.times[0]) & ~after)
            if inside.size:
                ti = t[inside]
                i = np.clip(np.searchsorted(self.times, ti, side="right") - 1, 0, n - 2)
                nb, db = self._basis(i, ti)
                b = np.stack([nb[:, 1] + nb[:, 2] + nb[:, 3], nb[:, 2] + nb[:, 3], nb[:, 3]], axis=-1)
                bd = np.stack([db[:, 1] + db[:, 2] + db[:, 3], db[:, 2] + db[:, 3], db[:, 3]], axis=-1)
                qi = self._base[i]
                w = self._d[i] * bd[:, :1]
                for j in range(3):
                    dj = self._d[i + j]
                    f = quat_exp(dj * b[:, j : j + 1])
                    qi = quat_mul(qi, f)
                    if j > 0:
                        w = quat_rotate(quat_conj(f), w) + dj * bd[:, j : j + 1]
                q[inside] = quat_normalize(qi)
                omega[inside] = w
        return q.reshape(shape + (4,)), omega.reshape(shape + (3,))

    def __call__(self, t) -> np.ndarray:
        """Orientation(s) at time(s) t, shape t.shape + (4,)."""
        return self.eval(t)[0]
