# SPDX-License-Identifier: MIT
"""Orientation error against ground truth, exactly as the BROAD benchmark scores it.

D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD - A Benchmark for Robust Inertial Orientation Estimation",
Data 6(7):72, 2021, doi:10.3390/data6070072.

Per sample, the error quaternion is ``e = q_est (x) q_truth^-1`` in the world (ENU) frame, and
  total error        2 acos(|e_w|)
  heading error      2 atan(|e_z / e_w|)
  inclination error  2 acos(sqrt(e_w^2 + e_z^2))
Each is an RMS in degrees over the scored samples (``moving`` true, where given) whose truth is finite.
There is no heading alignment: a 9D estimate must already be referenced to magnetic north. For a 6D
estimate only the inclination error is meaningful.

Quaternions are scalar first (w, x, y, z), body->world ENU (../shared/CONVENTIONS.md).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from orient.rotation import quat_conj, quat_mul


@dataclass(frozen=True)
class Errors:
    """Per-sample errors in radians (NaN where the truth or estimate is missing)."""

    total: np.ndarray
    heading: np.ndarray
    inclination: np.ndarray


@dataclass(frozen=True)
class Scores:
    """RMS errors in degrees over the scored samples, and how many samples were scored."""

    total_deg: float
    heading_deg: float
    inclination_deg: float
    samples: int


ERROR_BLOCK = 1 << 16
"""Rows per block in :func:`errors` (its temporaries are a few times this, whatever N is)."""


def errors(q_est: np.ndarray, q_truth: np.ndarray) -> Errors:
    """Total, heading and inclination error (rad) between estimates and truth, both (N, 4) scalar first.

    Rows where either quaternion is not finite give NaN. Computed in blocks of ``ERROR_BLOCK`` rows, so the memory
    needed beyond the inputs is the three (N,) results.
    """
    q_est = np.asarray(q_est, dtype=float)
    q_truth = np.asarray(q_truth, dtype=float)
    if q_est.shape != q_truth.shape or q_est.shape[-1] != 4:
        raise ValueError(f"estimate {q_est.shape} and truth {q_truth.shape} must both be (N, 4)")
    if q_est.ndim != 2:
        e = _errors_block(q_est, q_truth)
        return Errors(*e)
    n = q_est.shape[0]
    out = [np.empty(n) for _ in range(3)]
    for k in range(0, n, ERROR_BLOCK):
        for o, v in zip(out, _errors_block(q_est[k:k + ERROR_BLOCK], q_truth[k:k + ERROR_BLOCK])):
            o[k:k + ERROR_BLOCK] = v
    return Errors(*out)


def _errors_block(q_est: np.ndarray, q_truth: np.ndarray) -> tuple:
    e = quat_mul(q_est, quat_conj(q_truth))
    with np.errstate(divide="ignore", invalid="ignore"):
        e = e / np.linalg.norm(e, axis=-1, keepdims=True)
        ew = np.abs(e[..., 0])
        ez = e[..., 3]
        total = 2.0 * np.arccos(np.clip(ew, 0.0, 1.0))
        # atan2 keeps ew == 0 well defined: a pure half-turn tilt (ez == 0) has no heading error.
        heading = 2.0 * np.arctan2(np.abs(ez), ew)
        inclination = 2.0 * np.arccos(np.clip(np.sqrt(e[..., 0] ** 2 + ez**2), 0.0, 1.0))
    return total, heading, inclination


def score(q_est: np.ndarray, q_truth: np.ndarray, moving: np.ndarray | None = None) -> Scores:
    """BROAD RMS scores in degrees over samples where ``moving`` is true and both quaternions are finite."""
    err = errors(q_est, q_truth)
    mask = np.all(np.isfinite(q_truth), axis=-1) & np.all(np.isfinite(q_est), axis=-1)
    if moving is not None:
        moving = np.asarray(moving)
        if moving.shape != mask.shape:
            raise ValueError(f"moving has shape {moving.shape}, expected {mask.shape}")
        mask &= moving.astype(bool)
    return score_errors(err, mask)


def score_errors(err: Errors, mask: np.ndarray) -> Scores:
    """BROAD RMS scores in degrees of per-sample errors over the samples where ``mask`` is true."""
    n = int(mask.sum())
    if n == 0:
        raise ValueError("no samples to score: truth is missing (or nothing is marked moving) everywhere")

    def rms(x: np.ndarray) -> float:
        return float(np.degrees(np.sqrt(np.mean(x[mask] ** 2))))

    return Scores(rms(err.total), rms(err.heading), rms(err.inclination), n)
