# SPDX-License-Identifier: MIT
"""orient.evaluate (BROAD error metrics) against hand-computed cases.

With e = q_est (x) q_truth^-1 (world frame), an error e = qz(a) (x) qx(b) = (ca cb, ca sb, sa sb, sa cb)
(ca = cos(a/2), ...) has heading error 2 atan(|sa cb| / |ca cb|) = |a| and inclination error
2 acos(sqrt((ca cb)^2 + (sa cb)^2)) = |b| exactly, and total error 2 acos(|ca cb|).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from orient import evaluate
from orient.rotation import quat_from_axis_angle, quat_mul

RNG = np.random.default_rng(42)


def rand_quats(n):
    q = RNG.normal(size=(n, 4))
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def qz(a):
    return quat_from_axis_angle([0.0, 0.0, 1.0], a)


def qx(a):
    return quat_from_axis_angle([1.0, 0.0, 0.0], a)


def test_pure_heading_error():
    truth = rand_quats(50)
    a = math.radians(7.0)
    est = quat_mul(qz(a), truth)  # a yaw error about world up, whatever the orientation
    err = evaluate.errors(est, truth)
    assert np.allclose(err.heading, a, atol=1e-12)
    assert np.allclose(err.total, a, atol=1e-12)
    assert np.allclose(err.inclination, 0.0, atol=1e-7)  # acos near 1: ~sqrt(eps) resolution
    s = evaluate.score(est, truth)
    assert s.samples == 50 and s.heading_deg == pytest.approx(7.0, abs=1e-9)
    assert s.inclination_deg == pytest.approx(0.0, abs=1e-5)


def test_pure_inclination_error():
    truth = rand_quats(50)
    b = math.radians(4.0)
    est = quat_mul(quat_from_axis_angle([0.6, -0.8, 0.0], b), truth)  # tilt about a horizontal world axis
    err = evaluate.errors(est, truth)
    assert np.allclose(err.inclination, b, atol=1e-12)
    assert np.allclose(err.total, b, atol=1e-12)
    assert np.allclose(err.heading, 0.0, atol=1e-12)
    s = evaluate.score(est, truth)
    assert s.inclination_deg == pytest.approx(4.0, abs=1e-9) and s.heading_deg == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("a_deg, b_deg", [(10.0, 20.0), (-35.0, 5.0), (170.0, 60.0), (0.5, -89.0)])
def test_heading_and_inclination_split(a_deg, b_deg):
    a, b = math.radians(a_deg), math.radians(b_deg)
    truth = rand_quats(5)
    est = quat_mul(quat_mul(qz(a), qx(b)), truth)
    err = evaluate.errors(est, truth)
    assert np.allclose(err.heading, abs(a), atol=1e-12)
    assert np.allclose(err.inclination, abs(b), atol=1e-12)
    assert np.allclose(err.total, 2 * math.acos(abs(math.cos(a / 2) * math.cos(b / 2))), atol=1e-12)
    # q and -q are one orientation: the sign of either input does not matter
    err2 = evaluate.errors(-est, truth)
    assert np.allclose(err2.total, err.total) and np.allclose(err2.heading, err.heading)


def test_half_turn_heading():
    # e = (0, 0, 0, 1): 180 deg about up; w = 0 is handled (atan of infinity), not NaN
    truth = rand_quats(3)
    err = evaluate.errors(quat_mul(np.array([0.0, 0, 0, 1]), truth), truth)
    assert np.allclose(err.heading, math.pi) and np.allclose(err.total, math.pi)
    assert np.allclose(err.inclination, 0.0, atol=1e-7)


def test_rms_over_samples():
    truth = rand_quats(2)
    est = np.stack([quat_mul(qz(math.radians(1.0)), truth[0]), quat_mul(qz(math.radians(-3.0)), truth[1])])
    s = evaluate.score(est, truth)
    assert s.heading_deg == pytest.approx(math.sqrt((1 + 9) / 2), abs=1e-9)
    assert s.total_deg == pytest.approx(math.sqrt(5), abs=1e-9)


def test_missing_truth_is_not_scored():
    truth = rand_quats(4)
    est = np.stack([quat_mul(qz(math.radians(d)), q) for d, q in zip([2.0, 50.0, 2.0, 50.0], truth)])
    truth[1] = np.nan  # the reference system lost track where the big errors are
    truth[3, 2] = np.nan
    err = evaluate.errors(est, truth)
    assert np.isnan(err.total[1]) and np.isnan(err.heading[3])
    s = evaluate.score(est, truth)
    assert s.samples == 2 and s.heading_deg == pytest.approx(2.0, abs=1e-9)
    est[0] = np.nan  # a missing estimate is not scored either
    assert evaluate.score(est, truth).samples == 1


def test_moving_mask():
    truth = rand_quats(6)
    degs = [1.0, 1.0, 10.0, 10.0, 1.0, 10.0]
    est = np.stack([quat_mul(qz(math.radians(d)), q) for d, q in zip(degs, truth)])
    moving = np.array([0, 0, 1, 1, 0, 1])
    s = evaluate.score(est, truth, moving)
    assert s.samples == 3 and s.heading_deg == pytest.approx(10.0, abs=1e-9)
    s_all = evaluate.score(est, truth)
    assert s_all.samples == 6 and s_all.heading_deg == pytest.approx(math.sqrt((3 + 300) / 6), abs=1e-9)
    truth[2] = np.nan  # mask and missing truth combine
    assert evaluate.score(est, truth, moving.astype(bool)).samples == 2


def test_bad_input_is_a_clear_error():
    q = rand_quats(3)
    with pytest.raises(ValueError, match="must both be"):
        evaluate.errors(q, q[:2])
    with pytest.raises(ValueError, match="must both be"):
        evaluate.errors(q[:, :3], q[:, :3])
    with pytest.raises(ValueError, match="moving has shape"):
        evaluate.score(q, q, np.ones(2))
    with pytest.raises(ValueError, match="no samples to score"):
        evaluate.score(q, np.full_like(q, np.nan))
    with pytest.raises(ValueError, match="no samples to score"):
        evaluate.score(q, q, np.zeros(3))


def test_half_turn_tilt_has_no_heading_error():
    err = evaluate.errors(np.array([[0.0, 1, 0, 0]]), np.array([[1.0, 0, 0, 0]]))
    assert err.inclination[0] == pytest.approx(math.pi) and err.heading[0] == pytest.approx(0.0, abs=1e-12)
