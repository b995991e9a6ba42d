# SPDX-License-Identifier: MIT
"""orient.rotation against the shared vectors (tests/vectors/rotation.txt, an independent scipy oracle) and
property tests over the regimes: identity, tiny (1e-8), near pi, pi, w < 0, gimbal lock, random.

Float64 throughout, so tolerances are a few hundred ulps, not the single-precision ones the C test uses.
"""
from __future__ import annotations

import importlib.util
import math
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

from orient import rotation as R

ROOT = Path(__file__).resolve().parents[2]
VECTORS = ROOT / "tests" / "vectors" / "rotation.txt"
PI = math.pi

ARITY = {  # op: (input sizes, output sizes), as tests/vectors/gen_rotation.py documents
    "quat_mul": ((4, 4), (4,)), "quat_inv": ((4,), (4,)), "quat_rotate": ((4, 3), (3,)),
    "quat_angle": ((4, 4), (1,)), "quat_exp": ((3,), (4,)), "quat_log": ((4,), (3,)),
    "axis_angle_quat": ((3, 1), (4,)), "axis_angle_mat": ((3, 1), (9,)), "mat_from_quat": ((4,), (9,)),
    "mat_to_quat": ((9,), (4,)), "rpy_to_quat": ((3,), (4,)), "quat_to_rpy": ((4,), (3,)),
    "zxz_to_quat": ((3,), (4,)), "quat_to_zxz": ((4,), (3,)), "slerp": ((4, 4, 1), (4,)),
    "quat_pow": ((4, 1), (4,)), "nearest_rotation": ((9,), (9,)),
}


def parse(text: str, where: str = "rotation.txt"):
    """{op: [(tag, [inputs], [outputs], lineno)]}; a malformed line fails naming the line."""
    cases = defaultdict(list)
    for no, line in enumerate(text.splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        parts = line.split(":")
        assert len(parts) == 3, f"{where}:{no}: expected 'OP TAG : IN : OUT'"
        head = parts[0].split()
        assert len(head) == 2, f"{where}:{no}: expected OP and TAG before the first ':'"
        op, tag = head
        assert op in ARITY, f"{where}:{no}: unknown op {op!r}"
        ins, outs = (np.array([float(x) for x in p.split()]) for p in parts[1:])
        sizes_in, sizes_out = ARITY[op]
        assert len(ins) == sum(sizes_in) and len(outs) == sum(sizes_out), f"{where}:{no}: wrong arity for {op}"

        def split(v, sizes):
            return [a for a in np.split(v, np.cumsum(sizes)[:-1])]

        cases[op].append((tag, split(ins, sizes_in), split(outs, sizes_out), no))
    return cases


@pytest.fixture(scope="module")
def vectors():
    return parse(VECTORS.read_text())


def same_rot(q1, q2):
    """Distance between rotations, robust to sign: min(|q1 - q2|, |q1 + q2|)."""
    q1 = np.asarray(q1)
    q2 = np.asarray(q2)
    return np.minimum(np.max(np.abs(q1 - q2), axis=-1), np.max(np.abs(q1 + q2), axis=-1))


def close(out, ref, rtol=0.0, atol=0.0):
    out = np.asarray(out, dtype=float)
    ref = np.asarray(ref, dtype=float)
    return bool(np.all(np.abs(out - ref) <= rtol * np.abs(ref) + atol))


def tiny(tag):
    return tag == "tiny"


# -------------------------------------------------------------------------------------------- the vectors
def test_vector_file_covers_every_op_and_regime(vectors):
    assert set(vectors) == set(ARITY)
    tags = {tag for cases in vectors.values() for tag, *_ in cases}
    for regime in ("identity", "tiny", "near_pi", "pi", "w_neg", "gimbal", "random", "nonunit", "zero"):
        assert regime in tags, regime
    assert sum(len(c) for c in vectors.values()) >= 300
    assert VECTORS.stat().st_size < 300_000


def test_vector_file_is_what_the_generator_writes():
    """The committed file matches a fresh run of the (seeded) generator, to 1e-12: nobody edited it by hand."""
    pytest.importorskip("scipy")
    spec = importlib.util.spec_from_file_location("gen_rotation", ROOT / "tests" / "vectors" / "gen_rotation.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    fresh = parse(gen.generate(), "generated")
    committed = parse(VECTORS.read_text())
    assert fresh.keys() == committed.keys()
    for op in fresh:
        assert len(fresh[op]) == len(committed[op]), op
        for (t1, i1, o1, no), (t2, i2, o2, _) in zip(fresh[op], committed[op]):
            assert t1 == t2, f"line {no}"
            for a, b in zip(i1 + o1, i2 + o2):
                assert close(a, b, 1e-12, 1e-15), f"rotation.txt:{no} differs from the generator"


def _check(op, vectors, fn):
    bad = []
    for tag, ins, outs, no in vectors[op]:
        msg = fn(tag, *ins, *outs)
        if msg:
            bad.append(f"rotation.txt:{no} {op} {tag}: {msg}")
    assert not bad, "\n".join(bad)


def test_quat_mul(vectors):
    _check("quat_mul", vectors, lambda tag, a, b, q: None if close(R.quat_mul(a, b), q, 1e-14, 1e-15)
           else f"got {R.quat_mul(a, b)}")


def test_quat_inv(vectors):
    _check("quat_inv", vectors, lambda tag, q, qi: None if close(R.quat_inv(q), qi, 1e-14, 1e-16)
           else f"got {R.quat_inv(q)}")


def test_quat_rotate(vectors):
    def f(tag, q, v, ref):
        out = R.quat_rotate(q, v)
        return None if close(out, ref, 0, 1e-14 * max(1.0, np.linalg.norm(v))) else f"got {out}"
    _check("quat_rotate", vectors, f)


def test_quat_angle(vectors):
    def f(tag, a, b, ang):
        out = R.quat_angle_between(a, b)
        # the inputs are rounded, so the true angle of the stored a, b is the stated one to ~1e-16 absolute
        return None if 0.0 <= out <= PI and close(out, ang, 1e-14, 4e-16) else f"got {out!r}"
    _check("quat_angle", vectors, f)


def test_quat_exp(vectors):
    def f(tag, r, q):
        out = R.quat_exp(r)
        # 1 ulp of |r| moves cos(|r|/2) by ~ulp(|r|)/2 absolute (relative to w near pi)
        return None if close(out, q, 2e-15, 1e-300 if tiny(tag) else 2 * R.EPS * max(1.0, np.linalg.norm(r))) \
            else f"got {out}"
    _check("quat_exp", vectors, f)


def test_quat_log(vectors):
    def f(tag, q, r):
        out = R.quat_log(q)
        if np.linalg.norm(out) > PI * (1 + 4 * R.EPS):
            return f"angle {np.linalg.norm(out)} > pi"
        if tag == "pi":  # +-axis*pi are one rotation
            return None if same_rot(R.quat_exp(out), R.quat_exp(r)) < 1e-15 else f"got {out}"
        if tag in ("tiny", "w_neg", "identity"):  # relative accuracy down to the smallest angles
            return None if close(out, r, 1e-13, 1e-300) else f"got {out}"
        # the atan2 form has no cancellation near pi either: a few ulps of pi absolute
        return None if close(out, r, 0, 4 * R.EPS * PI) else f"got {out}"
    _check("quat_log", vectors, f)


def test_axis_angle(vectors):
    def fq(tag, k, ang, q):
        out = R.quat_from_axis_angle(k, ang[0])
        return None if close(out, q, 2e-15, 1e-300 if tiny(tag) else 1e-16) else f"got {out}"

    def fm(tag, k, ang, m):
        out = R.mat_from_axis_angle(k, ang[0]).ravel()
        diag = np.eye(3).ravel() == 1
        if tiny(tag):  # off-diagonal entries ~angle: relative accuracy; the diagonal ~1: absolute
            ok = close(out[diag], m[diag], 0, 2e-16) and close(out[~diag], m[~diag], 1e-13, 1e-300)
        else:
            ok = close(out, m, 0, 1e-15)
        return None if ok else f"got {out}"
    _check("axis_angle_quat", vectors, fq)
    _check("axis_angle_mat", vectors, fm)


def test_mat_from_quat(vectors):
    _check("mat_from_quat", vectors, lambda tag, q, m: None if close(R.mat_from_quat(q).ravel(), m, 0, 2e-15)
           else f"got {R.mat_from_quat(q).ravel()}")


def test_mat_to_quat(vectors):
    def f(tag, m, q):
        out = R.mat_to_quat(m.reshape(3, 3))
        if out[0] < 0:
            return f"w < 0: {out}"
        return None if same_rot(out, q) < 2e-15 else f"got {out}"
    _check("mat_to_quat", vectors, f)


def test_rpy_zxz_to_quat(vectors):
    # the elementary half-angle product: exact, including its sign
    _check("rpy_to_quat", vectors, lambda tag, e, q: None if close(R.quat_from_rpy(e), q, 0, 2e-16 * 4)
           else f"got {R.quat_from_rpy(e)}")
    _check("zxz_to_quat", vectors, lambda tag, e, q: None if close(R.quat_from_zxz(e), q, 0, 2e-16 * 4)
           else f"got {R.quat_from_zxz(e)}")


def _euler_check(to_euler, from_euler, ranges):
    def f(tag, q, e):
        out = to_euler(q)
        for (lo, hi), v in zip(ranges, out):
            if not lo <= v <= hi:
                return f"{out} out of range"
        # as a rotation, exact everywhere (this is what matters at and near the singularity)
        if same_rot(from_euler(out), q / np.linalg.norm(q)) > 1e-15:
            return f"got {out}, not the same rotation"
        if tag == "gimbal":  # canonical: the third angle is 0
            return None if out[0 if to_euler is R.quat_to_rpy else 2] == 0.0 and close(out, e, 0, 1e-14) \
                else f"got {out}"
        # away from it, the angles themselves (near it, to the conditioning 1/cos(pitch) allows)
        tol = 1e-14 if tag != "near_gimbal" else 1e-11
        return None if close(R._wrap(out - e), 0.0, 0, tol) else f"got {out}"
    return f


def test_quat_to_rpy(vectors):
    _check("quat_to_rpy", vectors, _euler_check(R.quat_to_rpy, R.quat_from_rpy,
                                                [(-PI, PI), (-PI / 2, PI / 2), (-PI, PI)]))


def test_quat_to_zxz(vectors):
    _check("quat_to_zxz", vectors, _euler_check(R.quat_to_zxz, R.quat_from_zxz,
                                                [(-PI, PI), (0, PI), (-PI, PI)]))


def test_slerp(vectors):
    _check("slerp", vectors, lambda tag, a, b, t, q: None if same_rot(R.slerp(a, b, t[0]), q) < 1e-14
           else f"got {R.slerp(a, b, t[0])}")


def test_quat_pow(vectors):
    _check("quat_pow", vectors, lambda tag, q, t, ref: None if same_rot(R.quat_pow(q, t[0]), ref) < 1e-14
           else f"got {R.quat_pow(q, t[0])}")


def test_nearest_rotation(vectors):
    def f(tag, m, ref):
        out, ok = R.mat_nearest_rotation(m.reshape(3, 3), return_ok=True)
        if bool(ok) == (tag == "singular"):
            return f"ok = {ok}"
        return None if close(out.ravel(), ref, 0, 1e-13) else f"got {out.ravel()}"
    _check("nearest_rotation", vectors, f)


# -------------------------------------------------------------------------------------------- properties
RNG = np.random.default_rng(7)


def rand_quats(n, rng=RNG):
    q = rng.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quats_at_angles(angles, rng=RNG):
    angles = np.asarray(angles, dtype=float)
    u = rng.normal(size=angles.shape + (3,))
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    return np.concatenate([np.cos(angles / 2)[..., None], np.sin(angles / 2)[..., None] * u], axis=-1)


REGIME_ANGLES = np.concatenate([[0.0, 1e-12, 1e-8, 3e-8, 1e-4, 0.1], RNG.uniform(0, PI, 50),
                                PI - np.array([1e-2, 1e-5, 1e-8]), [PI]])


def test_exp_log_round_trips():
    q = quats_at_angles(REGIME_ANGLES)
    q = np.concatenate([q, -q])  # the w < 0 fold
    r = R.quat_log(q)
    assert np.all(np.linalg.norm(r, axis=-1) <= PI * (1 + 4 * R.EPS))
    assert np.all(same_rot(R.quat_exp(r), q) < 4e-16)
    # log(exp(r)) = r for |r| < pi, relative accuracy at tiny angles
    u = RNG.normal(size=(len(REGIME_ANGLES) - 1, 3))
    rv = u / np.linalg.norm(u, axis=-1, keepdims=True) * REGIME_ANGLES[:-1, None]
    back = R.quat_log(R.quat_exp(rv))
    err = np.linalg.norm(back - rv, axis=-1)
    # a few ulps relative to the angle in every regime (tiny ones included, near pi included)
    assert np.all(err <= 4 * R.EPS * REGIME_ANGLES[:-1]), err


def test_exp_beyond_pi_keeps_w_negative():
    q = R.quat_exp([0.0, 0.0, 1.5 * PI])
    assert q[0] < 0 and close(q, [math.cos(0.75 * PI), 0, 0, math.sin(0.75 * PI)], 0, 1e-16)


def test_quat_times_inverse_is_identity():
    q = np.concatenate([rand_quats(20) * RNG.uniform(1e-3, 1e3, size=(20, 1)), quats_at_angles(REGIME_ANGLES)])
    assert close(R.quat_mul(q, R.quat_inv(q)), R.quat_identity(len(q)), 0, 1e-15)
    assert close(R.quat_mul(R.quat_inv(q), q), R.quat_identity(len(q)), 0, 1e-15)


def test_matrix_round_trips():
    q = np.concatenate([quats_at_angles(REGIME_ANGLES), -rand_quats(20)])
    m = R.mat_from_quat(q)
    ulps = 4e-15  # products of a few rounded terms: ~10-20 ulps
    assert close(m @ np.swapaxes(m, -1, -2), np.eye(3), 0, ulps)
    assert close(np.linalg.det(m), 1.0, 0, ulps)
    back = R.mat_to_quat(m)
    assert np.all(back[:, 0] >= 0) and np.all(same_rot(back, q) < 1e-15)
    assert close(R.mat_from_quat(back), m, 0, ulps)
    # rotate a vector both ways
    v = RNG.normal(size=(len(q), 3))
    assert close(R.quat_rotate(q, v), np.einsum("nij,nj->ni", m, v), 0, 1e-14)
    # axis-angle: matrix and quaternion agree
    axis = RNG.normal(size=(30, 3)) * 3
    ang = RNG.uniform(-2 * PI, 2 * PI, 30)
    assert close(R.mat_from_axis_angle(axis, ang), R.mat_from_quat(R.quat_from_axis_angle(axis, ang)), 0, ulps)
    ax, a = R.quat_to_axis_angle(R.quat_from_axis_angle(axis, ang))
    assert np.all((a >= 0) & (a <= PI))
    assert np.all(same_rot(R.quat_from_axis_angle(ax, a), R.quat_from_axis_angle(axis, ang)) < 1e-15)


def test_euler_round_trips_away_from_singularity():
    n = 200
    rpy = np.stack([RNG.uniform(-PI, PI, n), RNG.uniform(-1.5, 1.5, n), RNG.uniform(-PI, PI, n)], axis=-1)
    assert close(R._wrap(R.quat_to_rpy(R.quat_from_rpy(rpy)) - rpy), 0, 0, 1e-13)
    assert close(R._wrap(R.mat_to_rpy(R.mat_from_rpy(rpy)) - rpy), 0, 0, 1e-13)
    assert close(R.mat_from_rpy(rpy), R.mat_from_quat(R.quat_from_rpy(rpy)), 0, 4e-15)
    zxz = np.stack([RNG.uniform(-PI, PI, n), RNG.uniform(0.05, PI - 0.05, n), RNG.uniform(-PI, PI, n)], axis=-1)
    assert close(R._wrap(R.quat_to_zxz(R.quat_from_zxz(zxz)) - zxz), 0, 0, 1e-13)
    assert close(R._wrap(R.mat_to_zxz(R.mat_from_zxz(zxz)) - zxz), 0, 0, 1e-13)
    # tiny angles keep their relative accuracy
    small = np.array([1e-9, -2e-9, 3e-9])
    assert close(R.quat_to_rpy(R.quat_from_rpy(small)), small, 1e-12, 0)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_euler_through_the_singularity(sign):
    """Sweep pitch through +-pi/2 (offsets from 1e-1 down to 0 and past it): the extracted angles always
    give back the same rotation to rounding, with no loss of digits near the singularity, and at it roll = 0."""
    offs = np.concatenate([-np.logspace(-1, -16, 31), [0.0], np.logspace(-16, -1, 31)])
    roll, yaw = 0.7, -2.1
    rpy = np.stack([np.full_like(offs, roll), sign * PI / 2 + offs, np.full_like(offs, yaw)], axis=-1)
    q = R.quat_from_rpy(rpy)
    out = R.quat_to_rpy(q)
    assert np.all(np.abs(out[:, 1]) <= PI / 2)
    # within R._GIMBAL (8 eps) of the singularity the canonical answer drops a roll of that size: ~20 ulps
    assert np.all(same_rot(R.quat_from_rpy(out), q) < 4e-15)
    assert np.all(same_rot(R.mat_to_quat(R.mat_from_rpy(R.mat_to_rpy(R.mat_from_rpy(rpy)))), q) < 4e-15)
    far = np.abs(offs) > 1e-13
    assert np.all(same_rot(R.quat_from_rpy(out[far]), q[far]) < 1e-15)
    at = offs == 0
    assert out[at, 0] == 0.0 and close(out[at, 2], R._wrap(yaw - sign * roll), 0, 1e-15)
    # the documented example: RPY(0, 90, 0) and RPY(90, 90, 90) deg are one orientation, extracted alike
    a = R.quat_to_rpy(R.quat_from_rpy([0, sign * PI / 2, 0]))
    b = R.quat_to_rpy(R.quat_from_rpy([PI / 2, sign * PI / 2, sign * PI / 2]))
    assert close(a, [0, sign * PI / 2, 0], 0, 1e-15) and close(b, a, 0, 1e-15)


@pytest.mark.parametrize("b0", [0.0, PI])
def test_zxz_through_the_singularity(b0):
    offs = np.logspace(-16, -1, 31)
    b = np.concatenate([[b0], b0 + offs if b0 == 0 else b0 - offs])
    zxz = np.stack([np.full_like(b, 0.4), b, np.full_like(b, 1.3)], axis=-1)
    q = R.quat_from_zxz(zxz)
    out = R.quat_to_zxz(q)
    assert np.all((out[:, 1] >= 0) & (out[:, 1] <= PI))
    assert np.all(same_rot(R.quat_from_zxz(out), q) < 4e-15)  # see the RPY sweep
    far = np.r_[False, offs > 1e-13]
    assert np.all(same_rot(R.quat_from_zxz(out[far]), q[far]) < 1e-15)
    assert out[0, 2] == 0.0 and close(out[0, 0], 0.4 + 1.3 if b0 == 0 else 0.4 - 1.3, 0, 1e-15)


def test_slerp_properties():
    a, b = rand_quats(50), rand_quats(50)
    assert np.all(same_rot(R.slerp(a, b, 0.0), a) < 1e-15)
    assert np.all(same_rot(R.slerp(a, b, 1.0), b) < 1e-15)
    # shorter arc: b and -b interpolate identically; constant angular speed along the arc
    assert np.all(same_rot(R.slerp(a, b, 0.3), R.slerp(a, -b, 0.3)) < 1e-15)
    full = R.quat_angle_between(a, b)
    for t in (0.25, 0.5, 0.8):
        m = R.slerp(a, b, t)
        assert close(R.quat_angle_between(a, m), t * full, 0, 1e-14)
        assert close(R.quat_angle_between(m, b), (1 - t) * full, 0, 1e-14)
        assert close(np.linalg.norm(m, axis=-1), 1.0, 0, 1e-15)
    # slerp = a (a^-1 b)^t = the geodesic, and agrees with nlerp when nearly parallel
    t = RNG.uniform(size=50)
    assert np.all(same_rot(R.slerp(a, b, t), R.quat_mul(a, R.quat_pow(R.quat_mul(R.quat_conj(a), b), t))) < 1e-14)
    c = R.quat_mul(a, quats_at_angles(np.full(50, 1e-7)))
    assert np.all(same_rot(R.slerp(a, c, 0.5), R.nlerp(a, c, 0.5)) < 1e-15)
    assert np.all(same_rot(R.slerp(a, a, 0.5), a) < 2 * R.EPS)


def test_quat_pow_properties():
    q = np.concatenate([quats_at_angles(REGIME_ANGLES[:-1]), -rand_quats(10)])
    for n in (2, 3, 7):
        r = R.quat_pow(q, 1.0 / n)
        acc = R.quat_identity(len(q))
        for _ in range(n):
            acc = R.quat_mul(acc, r)
        assert np.all(same_rot(acc, q) < 1e-14)
    assert np.all(same_rot(R.quat_pow(q, 0.0), R.quat_identity()) < 1e-16)
    assert np.all(same_rot(R.quat_pow(q, -1.0), R.quat_conj(q)) < 1e-15)


def test_integrate():
    # a constant body rate integrated in many steps equals one exp of the whole rotation
    q0 = rand_quats(1)[0]
    w = np.array([0.3, -1.1, 2.0])
    q = q0
    for _ in range(1000):
        q = R.quat_integrate(q, w, 1e-3)
    assert same_rot(q, R.quat_mul(q0, R.quat_exp(w))) < 1e-13
    assert abs(np.linalg.norm(q) - 1) < 1e-15
    # vectorized over samples with per-sample dt
    qs = R.quat_integrate(rand_quats(5), RNG.normal(size=(5, 3)), RNG.uniform(0, 0.01, 5))
    assert qs.shape == (5, 4) and close(np.linalg.norm(qs, axis=-1), 1.0, 0, 1e-15)


def test_orthonormalize_and_nearest_rotation():
    m = R.mat_from_quat(rand_quats(20))
    drift = m + 1e-6 * RNG.normal(size=m.shape)
    o = R.mat_orthonormalize(drift)
    # one split-and-normalize step leaves O(drift^2) non-orthogonality
    assert close(o @ np.swapaxes(o, -1, -2), np.eye(3), 0, 1e-11)
    assert close(np.linalg.det(o), 1.0, 0, 1e-11)
    # it rebuilds the third row from the first two, so it is O(drift) from the polar factor, not O(drift^2)
    assert close(o, R.mat_nearest_rotation(drift), 0, 1e-5) and close(o, m, 0, 1e-5)
    n = R.mat_nearest_rotation(np.array([[2.0, 0, 0], [0, 3, 0], [0, 0, -1]]))  # det < 0: still a rotation
    assert close(np.linalg.det(n), 1.0, 0, 1e-15)


def test_canonical():
    q = np.array([[-1.0, 0, 0, 0], [0.0, -0.6, 0.8, 0], [0.0, 0, -1, 0], [0, 0, 0, -1.0], [0.5, -0.5, 0.5, -0.5],
                  [0.0, 0, 0, 0]])
    c = R.quat_canonical(q)
    assert close(c, [[1, 0, 0, 0], [0, 0.6, -0.8, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0.5, -0.5, 0.5, -0.5],
                     [0, 0, 0, 0]], 0, 0)


def test_conventions():
    """ENU and body->world: yaw +90 deg turns the body's x (forward) to world north (+y); a level body's
    accelerometer reading (0, 0, g) stays up; Hamilton i j = k."""
    q = R.quat_from_rpy([0, 0, PI / 2])
    assert close(R.quat_rotate(q, [1.0, 0, 0]), [0, 1, 0], 0, 1e-15)
    assert close(R.quat_rotate(R.quat_identity(), [0, 0, 9.81]), [0, 0, 9.81], 0, 0)
    assert close(R.quat_mul([0, 1, 0, 0], [0, 0, 1, 0]), [0, 0, 0, 1], 0, 0)
    # composition: a (x) b applies b first, like the matrices
    a, b = rand_quats(2)
    assert close(R.mat_from_quat(R.quat_mul(a, b)), R.mat_from_quat(a) @ R.mat_from_quat(b), 0, 1e-15)
    # pitch up about body y: nose (x) goes down toward -z for positive pitch in R = Rz Ry Rx
    assert close(R.quat_rotate(R.quat_from_rpy([0, PI / 2, 0]), [1.0, 0, 0]), [0, 0, -1], 0, 1e-15)


def test_broadcasting_shapes():
    a = rand_quats(10).reshape(5, 2, 4)[:, :1]  # (5, 1, 4)
    b = rand_quats(3).reshape(1, 3, 4)
    assert R.quat_mul(a, b).shape == (5, 3, 4)
    assert R.quat_angle_between(a, b).shape == (5, 3)
    assert R.slerp(a, b, np.linspace(0, 1, 3)).shape == (5, 3, 4)
    assert R.quat_pow(a, np.array([0.5, 2.0, 3.0])).shape == (5, 3, 4)
    assert R.quat_rotate(a, np.ones(3)).shape == (5, 1, 3)
    assert R.mat_from_quat(b).shape == (1, 3, 3, 3)
    assert R.mat_to_quat(R.mat_from_quat(b)).shape == (1, 3, 4)
    assert R.quat_from_axis_angle(np.ones(3), np.zeros((2, 7))).shape == (2, 7, 4)
    assert R.mat_from_axis_angle(np.ones((4, 3)), 0.3).shape == (4, 3, 3)
    assert R.quat_to_rpy(b).shape == (1, 3, 3) and R.quat_to_zxz(a).shape == (5, 1, 3)
    ax, ang = R.quat_to_axis_angle(a)
    assert ax.shape == (5, 1, 3) and ang.shape == (5, 1)
    # each element of a batch equals the scalar call
    flat = R.quat_mul(a, b).reshape(-1, 4)
    assert close(flat[4], R.quat_mul(a[1, 0], b[0, 1]), 0, 0)
    # single inputs come back as plain shapes
    assert R.quat_exp([0.1, 0, 0]).shape == (4,) and R.quat_log([1.0, 0, 0, 0]).shape == (3,)


def test_degenerate_inputs():
    ident = np.array([1.0, 0, 0, 0])
    zero = np.zeros(4)
    assert close(R.quat_inv(zero), ident, 0, 0)
    assert close(R.quat_normalize(zero), ident, 0, 0)
    assert close(R.quat_normalize([np.nan, 0, 0, 1]), ident, 0, 0)
    assert close(R.quat_normalize([np.inf, 0, 0, 1]), ident, 0, 0)
    assert close(R.quat_log(zero), np.zeros(3), 0, 0)
    assert close(R.quat_exp(np.zeros(3)), ident, 0, 0)
    assert close(R.quat_from_axis_angle(np.zeros(3), 1.0), ident, 0, 0)
    assert close(R.mat_from_axis_angle(np.zeros(3), 1.0), np.eye(3), 0, 0)
    assert close(R.mat_from_quat(zero), np.eye(3), 0, 0)
    ax, ang = R.quat_to_axis_angle(ident)
    assert close(ax, [1, 0, 0], 0, 0) and ang == 0.0
    assert close(R.mat_to_quat(np.full((3, 3), np.nan)), ident, 0, 0)
    for m in (np.zeros((3, 3)), np.ones((3, 3)), np.full((3, 3), np.nan)):
        rot, ok = R.mat_nearest_rotation(m, return_ok=True)
        assert not ok and close(rot, np.eye(3), 0, 0)
    assert np.all(np.isfinite(R.slerp(ident, -ident, 0.5)))  # q and -q: the same rotation, no 0/0
    assert close(R.slerp(ident, -ident, 0.5), ident, 0, 0)
    assert close(R.slerp(ident, [0.0, 1, 0, 0], np.nan), ident, 0, 0)
    assert close(R.quat_pow([0.0, 1, 0, 0], np.inf), ident, 0, 0)
    # non-finite angles and vectors give the identity, as in C
    assert close(R.quat_exp([np.inf, 0, 0]), ident, 0, 0) and close(R.quat_exp([np.nan, 1, 0]), ident, 0, 0)
    assert close(R.quat_from_axis_angle([1.0, 0, 0], np.nan), ident, 0, 0)
    assert close(R.quat_from_rpy([np.nan, 0, 0]), ident, 0, 0)
    assert close(R.mat_from_rpy([0, np.inf, 0]), np.eye(3), 0, 0)
    assert close(R.quat_to_rpy([np.nan, 0, 0, 0]), np.zeros(3), 0, 0)
    # huge and subnormal but finite inputs keep their direction (scaled norms, series without a sqrt)
    assert close(R.quat_normalize([0.0, 3e300, 4e300, 0]), [0, 0.6, 0.8, 0], 0, 1e-16)
    assert close(R.quat_normalize([0.0, 3e-320, 4e-320, 0]), [0, 0.6, 0.8, 0], 0, 1e-3)  # subnormal inputs: few digits
    assert close(R.quat_inv([0.0, 0, 0, 1e200]), [0, 0, 0, -1e-200], 1e-15, 0)
    assert np.all(np.isfinite(R.quat_exp([1e200, 0, 0])))
    assert close(R.quat_exp([1e-310, 0, 0]), [1.0, 5e-311, 0, 0], 1e-15, 0)
    assert close(R.quat_log([1.0, 1e-310, 0, 0]), [2e-310, 0, 0], 1e-15, 0)
    assert close(R.quat_from_axis_angle([1e-300, 0, 0], PI), [0, 1, 0, 0], 0, 1e-16)


def test_bad_shapes_raise():
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\)"):
        R.quat_mul(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match=r"rotvec"):
        R.quat_exp(np.zeros(4))
    with pytest.raises(ValueError, match=r"3, 3"):
        R.mat_to_quat(np.zeros(9))
    with pytest.raises(ValueError):
        R.quat_log(1.0)


# -------------------------------------------------------------------------------------------- QSpline
def smooth_knots(n, rng=None, nonuniform=False):
    rng = np.random.default_rng(3) if rng is None else rng
    times = np.cumsum(rng.uniform(0.05, 0.3, n)) if nonuniform else np.arange(n) * 0.1
    # a smooth, non-commuting motion: yaw ramp, pitch and roll oscillations
    rpy = np.stack([0.4 * np.sin(3 * times), 0.3 * np.cos(2 * times), 1.5 * times], axis=-1)
    return R.quat_from_rpy(rpy), times


def test_qspline_reproduces_constant_rate_exactly():
    """A uniform cubic B-spline reproduces linear functions, so knots exp(w t_k) give exactly exp(w t) with
    body rate w everywhere, the phantom end points included."""
    w = np.array([0.5, -1.2, 2.0])
    times = np.arange(7) * 0.25
    s = R.QSpline(R.quat_exp(times[:, None] * w), times)
    t = np.linspace(0, times[-1], 101)
    q, om = s.eval(t)
    assert np.all(same_rot(q, R.quat_exp(t[:, None] * w)) < 1e-14)
    assert close(om, w, 0, 1e-12)


def test_qspline_interpolates_ends_and_approximates_interior_knots():
    knots, times = smooth_knots(12, nonuniform=True)
    s = R.QSpline(knots, times)
    q = s(times)
    assert same_rot(q[0], knots[0]) < 1e-15 and same_rot(q[-1], knots[-1]) < 1e-15
    # interior: off by about a sixth of the tangents' second difference (the B-spline's (1, 4, 1)/6 average)
    d = R.quat_log(R.quat_mul(R.quat_conj(knots[:-1]), knots[1:]))
    dd = np.linalg.norm(np.diff(d, axis=0), axis=-1)  # |d_(k+1) - d_k| at interior knot k
    err = R.quat_angle_between(q[1:-1], knots[1:-1])
    assert np.all(err <= 0.5 * dd + 1e-3 * np.linalg.norm(d[1:], axis=-1) ** 2), (err, dd)
    assert err.max() > 0  # it does approximate (documented), it does not interpolate the interior


def test_qspline_rate_is_continuous_and_is_the_derivative():
    knots, times = smooth_knots(10, nonuniform=True)
    s = R.QSpline(knots, times)
    h = 1e-7
    # across each interior knot boundary: orientation and angular velocity continuous (C1 of omega -> C2 curve)
    tk = times[1:-1]
    q_lo, w_lo = s.eval(tk - h)
    q_hi, w_hi = s.eval(tk + h)
    assert np.all(R.quat_angle_between(q_lo, q_hi) < 10 * h)
    assert close(w_lo, w_hi, 0, 1e-5)
    # angular acceleration continuous too: one-sided differences of omega agree at the knots
    _, w_lo2 = s.eval(tk - 2e-4)
    _, w_hi2 = s.eval(tk + 2e-4)
    _, w_k = s.eval(tk)
    acc_lo = (w_k - w_lo2) / 2e-4
    acc_hi = (w_hi2 - w_k) / 2e-4
    assert close(acc_lo, acc_hi, 0.02, 0.05)
    # omega is the body-frame derivative: q(t + h) ~ q(t) exp(omega h)
    t = np.linspace(times[0] + 1e-3, times[-1] - 1e-3, 57)
    q, w = s.eval(t)
    qa, qb = s(t - 1e-5), s(t + 1e-5)
    fd = R.quat_log(R.quat_mul(R.quat_conj(qa), qb)) / 2e-5
    assert close(fd, w, 0, 1e-6 * (1 + np.abs(w).max()))


def test_qspline_two_knots_follow_the_geodesic():
    a, b = rand_quats(2, np.random.default_rng(11))
    s = R.QSpline([a, b], [1.0, 3.0])
    q = s(np.linspace(1, 3, 21))
    full = R.quat_angle_between(a, b)
    assert close(R.quat_angle_between(a, q) + R.quat_angle_between(q, b), full, 0, 1e-13)
    assert np.all(np.diff(R.quat_angle_between(a, q)) > 0)  # moves monotonically from a to b


def test_qspline_clamps_and_shapes():
    knots, times = smooth_knots(5)
    s = R.QSpline(knots, times)
    q, w = s.eval([times[0] - 1, times[-1] + 5, np.nan])
    assert close(q[0], knots[0], 0, 1e-16) and close(q[1], knots[-1], 0, 1e-16) and close(q[2], knots[0], 0, 1e-16)
    assert np.all(w == 0)
    assert s(np.zeros((2, 3))).shape == (2, 3, 4) and s(0.1).shape == (4,)
    one = R.QSpline([[0.0, 0, 0, 2.0]], [5.0])  # n = 1: constant, normalized
    assert close(one([0.0, 5.0, 9.0]), [[0, 0, 0, 1]] * 3, 0, 0)
    # the sign of a knot does not matter (the tangents take the shorter arc)
    flipped = knots.copy()
    flipped[2] *= -1
    t = np.linspace(times[0], times[-1], 33)
    assert np.all(same_rot(R.QSpline(flipped, times)(t), s(t)) < 1e-14)


@pytest.mark.parametrize("knots, times, match", [
    (np.zeros((0, 4)), np.zeros(0), "at least one"),
    ([[1.0, 0, 0, 0]] * 3, [0.0, 1.0, 1.0], r"times\[2\]"),
    ([[1.0, 0, 0, 0]] * 3, [0.0, np.nan, 2.0], r"times\[1\] is not finite"),
    ([[1.0, 0, 0, 0], [0.0, 0, 0, 0]], [0.0, 1.0], r"knots\[1\] is zero"),
    ([[1.0, 0, 0, 0], [np.inf, 0, 0, 0]], [0.0, 1.0], r"knots\[1\]"),
    ([[1.0, 0, 0, 0]] * 2, [0.0, 1.0, 2.0], "shape|\\(n, 4\\)"),
])
def test_qspline_bad_input(knots, times, match):
    with pytest.raises(ValueError, match=match):
        R.QSpline(knots, times)


# -------------------------------------------------------------------------------------------- C vs Python
CORE = ROOT / "firmware" / "core"
CORE_SOURCES = ["quat.c", "vec3.c", "mat3.c", "euler.c", "interp.c"]


@pytest.fixture(scope="module")
def core_double(tmp_path_factory):
    """The C core built in double precision (ORIENT_DOUBLE=1) as a shared library, through ctypes: the C twin
    of this module on the same inputs. The float build is held to the vectors by tests/c/test_rotation.c."""
    import ctypes
    import shutil
    import subprocess

    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler on PATH: the C-vs-Python agreement needs one")
    srcs = [CORE / "src" / f for f in CORE_SOURCES]
    missing = [str(p) for p in srcs if not p.exists()]
    if missing:
        pytest.skip(f"C core sources not present: {missing}")
    lib = tmp_path_factory.mktemp("core") / "liborient_core_double.so"
    cmd = [cc, "-std=c99", "-O2", "-shared", "-fPIC", "-DORIENT_DOUBLE=1", f"-I{CORE / 'include'}", "-o",
           str(lib)] + [str(p) for p in srcs] + ["-lm"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, f"building the C core (double) failed:\n{' '.join(cmd)}\n{res.stderr}"
    return ctypes.CDLL(str(lib))


def _ctypes_api(lib):
    import ctypes as C

    class Quat(C.Structure):
        _fields_ = [("w", C.c_double), ("x", C.c_double), ("y", C.c_double), ("z", C.c_double)]

    class Vec3(C.Structure):
        _fields_ = [("x", C.c_double), ("y", C.c_double), ("z", C.c_double)]

    class Mat3(C.Structure):
        _fields_ = [("m", C.c_double * 9)]

    class Spline(C.Structure):
        _fields_ = [("knots", C.POINTER(Quat)), ("times", C.POINTER(C.c_double)), ("n", C.c_size_t)]

    sig = {
        "orient_quat_exp": (Quat, [Vec3]), "orient_quat_log": (Vec3, [Quat]),
        "orient_quat_slerp": (Quat, [Quat, Quat, C.c_double]), "orient_quat_pow": (Quat, [Quat, C.c_double]),
        "orient_quat_to_rpy": (Vec3, [Quat]), "orient_quat_to_zxz": (Vec3, [Quat]),
        "orient_quat_from_rpy": (Quat, [Vec3]), "orient_mat3_to_quat": (Quat, [Mat3]),
        "orient_mat3_nearest_rotation": (Mat3, [Mat3, C.POINTER(C.c_int)]),
        "orient_mat3_orthonormalize": (Mat3, [Mat3]), "orient_quat_angle_between": (C.c_double, [Quat, Quat]),
        "orient_quat_inv": (Quat, [Quat]), "orient_quat_normalize": (Quat, [Quat]),
        "orient_quat_canonical": (Quat, [Quat]), "orient_quat_nlerp": (Quat, [Quat, Quat, C.c_double]),
        "orient_quat_from_axis_angle": (Quat, [Vec3, C.c_double]),
        "orient_quat_to_axis_angle": (None, [Quat, C.POINTER(Vec3), C.POINTER(C.c_double)]),
        "orient_quat_integrate": (Quat, [Quat, Vec3, C.c_double]), "orient_mat3_from_quat": (Mat3, [Quat]),
        "orient_mat3_from_axis_angle": (Mat3, [Vec3, C.c_double]), "orient_quat_from_zxz": (Quat, [Vec3]),
        "orient_qspline_init": (C.c_int, [C.POINTER(Spline), C.POINTER(Quat), C.POINTER(C.c_double), C.c_size_t]),
        "orient_qspline_eval": (Quat, [C.POINTER(Spline), C.c_double, C.POINTER(Vec3)]),
    }
    for name, (res, args) in sig.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args

    def q_in(q):
        return Quat(*map(float, q))

    def v_in(v):
        return Vec3(*map(float, v))

    def m_in(m):
        return Mat3((C.c_double * 9)(*map(float, np.ravel(m))))

    def q_out(q):
        return np.array([q.w, q.x, q.y, q.z])

    def v_out(v):
        return np.array([v.x, v.y, v.z])

    def m_out(m):
        return np.array(m.m[:]).reshape(3, 3)

    return C, Quat, Vec3, Spline, q_in, v_in, m_in, q_out, v_out, m_out


def test_c_core_double_agrees_with_python(core_double):
    lib = core_double
    C, Quat, Vec3, Spline, q_in, v_in, m_in, q_out, v_out, m_out = _ctypes_api(lib)
    rng = np.random.default_rng(5)
    qs = np.concatenate([quats_at_angles(REGIME_ANGLES, rng), -rand_quats(10, rng), [[0.0, 0, 0, 0]]])
    for q in qs:
        assert close(v_out(lib.orient_quat_log(q_in(q))), R.quat_log(q), 1e-13, 1e-15) or \
            same_rot(R.quat_exp(v_out(lib.orient_quat_log(q_in(q)))), R.quat_exp(R.quat_log(q))) < 1e-15, q
        r = R.quat_log(q) * 1.3
        assert close(q_out(lib.orient_quat_exp(v_in(r))), R.quat_exp(r), 1e-14, 1e-15), r
        b = rand_quats(1, rng)[0]
        for t in (0.0, 0.3, 1.0):
            assert same_rot(q_out(lib.orient_quat_slerp(q_in(q), q_in(b), t)), R.slerp(q, b, t)) < 1e-14
        assert same_rot(q_out(lib.orient_quat_pow(q_in(q), 0.7)), R.quat_pow(q, 0.7)) < 1e-14
        assert abs(lib.orient_quat_angle_between(q_in(q), q_in(b)) - R.quat_angle_between(q, b)) < 1e-14
        m = R.mat_from_quat(q)
        assert same_rot(q_out(lib.orient_mat3_to_quat(m_in(m))), R.mat_to_quat(m)) < 1e-15
    # Euler angles through the singularities, compared as rotations and, away from them, as angles
    offs = np.concatenate([[0.0], np.logspace(-16, -1, 16), -np.logspace(-16, -1, 16)])
    for p0 in (PI / 2, -PI / 2, 0.3):
        for rpy in np.stack([np.full_like(offs, 0.7), p0 + offs, np.full_like(offs, -2.1)], axis=-1):
            q = R.quat_from_rpy(rpy)
            assert close(q_out(lib.orient_quat_from_rpy(v_in(rpy))), q, 0, 1e-15)
            c, p = v_out(lib.orient_quat_to_rpy(q_in(q))), R.quat_to_rpy(q)
            assert same_rot(R.quat_from_rpy(c), R.quat_from_rpy(p)) < 4e-15, (rpy, c, p)
            if abs(abs(rpy[1]) - PI / 2) > 1e-6:
                assert close(R._wrap(c - p), 0, 0, 1e-9), (rpy, c, p)
        for b0 in (0.0, PI):
            zxz = np.array([0.4, abs(b0 - 1e-9), 1.3])
            q = R.quat_from_zxz(zxz)
            c, p = v_out(lib.orient_quat_to_zxz(q_in(q))), R.quat_to_zxz(q)
            assert same_rot(R.quat_from_zxz(c), R.quat_from_zxz(p)) < 4e-15
    # matrices: nearest rotation (det < 0 too), singular, orthonormalize
    for m in list(rng.normal(size=(8, 3, 3))) + [np.diag([1.0, 1, 0]), np.zeros((3, 3))]:
        ok = C.c_int(-1)
        c = m_out(lib.orient_mat3_nearest_rotation(m_in(m), C.byref(ok)))
        p, pok = R.mat_nearest_rotation(m, return_ok=True)
        assert bool(ok.value) == bool(pok) and close(c, p, 0, 1e-12), m
        d = R.mat_from_quat(rand_quats(1, rng)[0]) + 1e-4 * rng.normal(size=(3, 3))
        assert close(m_out(lib.orient_mat3_orthonormalize(m_in(d))), R.mat_orthonormalize(d), 0, 1e-14)


@pytest.mark.parametrize("n, nonuniform", [(2, False), (3, True), (9, True), (6, False)])
def test_c_qspline_double_agrees_with_python(core_double, n, nonuniform):
    lib = core_double
    C, Quat, Vec3, Spline, q_in, v_in, m_in, q_out, v_out, m_out = _ctypes_api(lib)
    knots, times = smooth_knots(n, nonuniform=nonuniform)
    knots[1] *= -1  # a sign flip the tangents must absorb
    ck = (Quat * n)(*[q_in(q) for q in knots])
    ct = (C.c_double * n)(*times)
    sp = Spline()
    assert lib.orient_qspline_init(C.byref(sp), ck, ct, n) == 0
    s = R.QSpline(knots, times)
    ts = np.concatenate([np.linspace(times[0] - 0.1, times[-1] + 0.1, 97), times])
    pq, pw = s.eval(ts)
    for t, q, w in zip(ts, pq, pw):
        om = Vec3()
        cq = q_out(lib.orient_qspline_eval(C.byref(sp), float(t), C.byref(om)))
        assert same_rot(cq, q) < 1e-14, t
        assert close(v_out(om), w, 0, 1e-12 * (1 + np.abs(w).max())), t


def test_c_core_double_degenerate_results_match(core_double):
    """Degenerate and non-finite inputs: the Python twin returns what the C core returns (NaN where C does)."""
    lib = core_double
    C, Quat, Vec3, Spline, q_in, v_in, m_in, q_out, v_out, m_out = _ctypes_api(lib)
    nan, inf = math.nan, math.inf
    quats = [[0.0, 0, 0, 0], [nan, 0, 0, 1], [inf, 0, 0, 0], [0.0, -1, 0, 0], [0.0, 0, -0.6, 0.8],
             [-2.0, 0, 0, 0], [0.0, 3e300, 4e300, 0], [1.0, 1e-310, 0, 0], [0.0, 0, 0, -1e-300]]
    vecs = [[0.0, 0, 0], [nan, 0, 0], [inf, 1, 0], [1e-310, 0, 0], [0.0, 0, 1e300]]

    def same(c, p):
        c, p = np.asarray(c, float), np.asarray(p, float)
        with np.errstate(invalid="ignore"):  # inf - inf in the comparison itself
            near = np.abs(c - p) <= 1e-15 * (1 + np.abs(p))
        return bool(np.all((np.isnan(c) == np.isnan(p)) & ((c == p) | np.isnan(c) | near)))

    for q in quats:
        qc = q_in(q)
        for name, py in [("orient_quat_inv", R.quat_inv), ("orient_quat_normalize", R.quat_normalize),
                         ("orient_quat_canonical", R.quat_canonical)]:
            assert same(q_out(getattr(lib, name)(qc)), py(q)), (name, q)
        assert same(v_out(lib.orient_quat_log(qc)), R.quat_log(q)), q
        for name, py in [("orient_quat_to_rpy", R.quat_to_rpy), ("orient_quat_to_zxz", R.quat_to_zxz)]:
            c, p = v_out(getattr(lib, name)(qc)), py(q)  # -pi + ulp and pi are one angle
            assert same(np.isnan(c), np.isnan(p)) and close(R._wrap(np.nan_to_num(c - p)), 0, 0, 1e-15), (name, q)
        assert same(m_out(lib.orient_mat3_from_quat(qc)), R.mat_from_quat(q)), q
        ax, ang = Vec3(), C.c_double()
        lib.orient_quat_to_axis_angle(qc, C.byref(ax), C.byref(ang))
        pax, pang = R.quat_to_axis_angle(q)
        assert same(v_out(ax), pax) and same(ang.value, pang), q
        for t in (0.5, nan):
            assert same(q_out(lib.orient_quat_slerp(qc, q_in([1.0, 0, 0, 0]), t)), R.slerp(q, [1.0, 0, 0, 0], t)), q
            assert same(q_out(lib.orient_quat_pow(qc, t)), R.quat_pow(q, t)), (q, t)
        assert same(q_out(lib.orient_quat_nlerp(qc, q_in([0.0, 1, 0, 0]), 0.5)), R.nlerp(q, [0.0, 1, 0, 0], 0.5)), q
        assert same(lib.orient_quat_angle_between(qc, q_in([1.0, 0, 0, 0])), R.quat_angle_between(q, [1.0, 0, 0, 0]))
    for v in vecs:
        vc = v_in(v)
        assert same(q_out(lib.orient_quat_exp(vc)), R.quat_exp(v)), v
        assert same(q_out(lib.orient_quat_from_rpy(vc)), R.quat_from_rpy(v)), v
        assert same(q_out(lib.orient_quat_from_zxz(vc)), R.quat_from_zxz(v)), v
        for ang in (1.0, nan):
            assert same(q_out(lib.orient_quat_from_axis_angle(vc, ang)), R.quat_from_axis_angle(v, ang)), (v, ang)
            assert same(m_out(lib.orient_mat3_from_axis_angle(vc, ang)), R.mat_from_axis_angle(v, ang)), (v, ang)
        assert same(q_out(lib.orient_quat_integrate(q_in([1.0, 0, 0, 0]), vc, 0.01)),
                    R.quat_integrate([1.0, 0, 0, 0], v, 0.01)), v
    for m in (np.full((3, 3), nan), np.zeros((3, 3)), np.diag([inf, inf, inf]), np.diag([1.0, 1, 0])):
        assert same(q_out(lib.orient_mat3_to_quat(m_in(m))), R.mat_to_quat(m)), m
        assert same(m_out(lib.orient_mat3_orthonormalize(m_in(m))), R.mat_orthonormalize(m)), m
