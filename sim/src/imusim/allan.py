# SPDX-License-Identifier: MIT
"""Overlapping Allan deviation and the noise figures read from it (IEEE Std 952-1997, Annex C).

For a rate signal y sampled every tau0 seconds, with theta = cumulative sum of y * tau0, the overlapping Allan
variance at cluster time tau = m tau0 is

    sigma^2(tau) = sum_k (theta_{k+2m} - 2 theta_{k+m} + theta_k)^2 / (2 tau^2 (N - 2m)),  k = 0 .. N-2m-1.

Read from the curve:
- noise density N (angle/velocity random walk, units/sqrt(Hz)): the line of slope -1/2 fitted to the part of the
  curve where the local slope is near -1/2 (between -0.75 and -0.25, at tau <= tau_min / 10 where that leaves
  5 points, else tau_min / 3, else anywhere before the minimum), read at tau = 1 s;
- bias instability B = min(sigma) / 0.664 (sqrt(2 ln 2 / pi) = 0.664, the flicker-floor factor), the minimum
  taken over tau <= record / 20 (points with at least 20 independent clusters);
- bias random walk K (units/s/sqrt(Hz)): the line of slope +1/2 through the rising tail (local slope between 0.25 and
  0.75, after the minimum), read at tau = 3 s; NaN when the record is too short to show it.
The record must be at rest (constant true rate and specific force); gaps in the timestamps are ignored (the
samples are taken as equally spaced at the median step), so use a recording without dropped samples.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, List, Optional

import numpy as np

from imusim.sensor import BI_FACTOR, STANDARD_GRAVITY

__all__ = ["allan_deviation", "NoiseFit", "fit_noise", "analyse_trace", "BI_FACTOR"]



def allan_deviation(y: np.ndarray, tau0: float, points_per_decade: int = 10, min_clusters: int = 9,
                    progress: Optional[Callable[[int, Optional[int]], None]] = None):
    """Overlapping Allan deviation of y (N,) or (N, k) sampled every tau0 s.

    Returns (tau (M,), adev (M,) or (M, k)), for log-spaced cluster sizes m with at least ``min_clusters``
    independent clusters (N / m >= min_clusters) so the longest tau is not pure estimator noise.
    ``progress(done, total)`` is called after each tau.
    """
    y = np.asarray(y, dtype=float)
    squeeze = y.ndim == 1
    if squeeze:
        y = y[:, None]
    n = y.shape[0]
    if n < 3 * min_clusters:
        raise ValueError(f"{n} samples are too few for an Allan deviation (need at least {3 * min_clusters})")
    if not np.isfinite(y).all():
        raise ValueError("the signal has missing (NaN) or infinite samples; the Allan deviation needs every sample")
    if not (math.isfinite(tau0) and tau0 > 0):
        raise ValueError(f"sample period {tau0!r} must be positive")
    m_max = n // min_clusters
    ms = np.unique(np.round(np.logspace(0, math.log10(max(m_max, 1)), int(points_per_decade * math.log10(max(
        m_max, 2))) + 1)).astype(int))
    ms = ms[(ms >= 1) & (ms <= (n - 1) // 2)]
    # Subtract the mean first: a constant does not change the Allan variance but would cost float precision.
    theta = np.concatenate([np.zeros((1, y.shape[1])), np.cumsum((y - y.mean(axis=0)) * tau0, axis=0)])
    adev = np.empty((ms.size, y.shape[1]))
    for i, m in enumerate(ms):
        d = theta[2 * m:] - 2.0 * theta[m:-m] + theta[: -2 * m]
        tau = m * tau0
        adev[i] = np.sqrt(np.sum(d * d, axis=0) / (2.0 * tau * tau * d.shape[0]))
        if progress is not None:
            progress(i + 1, ms.size)
    taus = ms * tau0
    return taus, (adev[:, 0] if squeeze else adev)


@dataclass
class NoiseFit:
    """Figures read from one axis's Allan curve (units of the signal: rad/s or m/s²)."""

    noise_density: float  # units/sqrt(Hz), at tau = 1 s of the -1/2 line
    bias_instability: float  # units, min(adev) / 0.664
    tau_min: float  # s, where the minimum is
    bias_rw: float  # units/s/sqrt(Hz) (NaN if not seen)
    fit_points: int  # points used for the -1/2 fit
    floor_reached: bool = True  # False when the curve still falls at the longest tau: B is then an upper bound


def fit_noise(tau: np.ndarray, adev: np.ndarray, record_s: Optional[float] = None) -> NoiseFit:
    """Read noise density, bias instability and bias random walk from one Allan curve.

    ``record_s``, the record's length, keeps the minimum search to tau <= record_s / 20 (at least 20 independent
    clusters, about +-16% per point): the few-cluster points at the end scatter low often enough to bias the
    minimum (and so B) down."""
    tau = np.asarray(tau, dtype=float)
    adev = np.asarray(adev, dtype=float)
    if tau.size < 3:
        raise ValueError("an Allan curve needs at least 3 points")
    lt, la = np.log10(tau), np.log10(np.maximum(adev, 1e-300))
    slope = np.gradient(la, lt)
    usable = tau <= record_s / 20.0 if record_s else np.ones(tau.size, dtype=bool)
    if usable.sum() < 3:
        usable[:] = True
    i_min = int(np.argmin(np.where(usable, adev, np.inf)))
    white = np.nonzero((slope <= -0.25) & (slope >= -0.75) & (np.arange(tau.size) <= max(i_min, 1)))[0]
    # Keep well clear of the minimum, where bias terms already lift the curve: tau <= tau_min / 10 (or / 3).
    for frac in (0.1, 1.0 / 3.0):
        early = white[tau[white] <= frac * tau[i_min]]
        if early.size >= 5:
            white = early
            break
    if white.size == 0:
        # No clear -1/2 region (e.g. quantization-dominated): use the first point, which white noise dominates most.
        white = np.array([0])
    # Fixed slope -1/2: log N = mean(log sigma + log(tau) / 2) over the region; read at tau = 1 s.
    n_density = float(10 ** np.mean(la[white] + 0.5 * lt[white]))
    rw = np.nonzero((slope >= 0.25) & (slope <= 0.75) & (np.arange(tau.size) > i_min))[0]
    k = float(10 ** np.mean(la[rw] - 0.5 * lt[rw] + 0.5 * math.log10(3.0))) if rw.size >= 2 else math.nan
    return NoiseFit(noise_density=n_density, bias_instability=float(adev[i_min] / BI_FACTOR),
                    tau_min=float(tau[i_min]), bias_rw=k, fit_points=int(white.size),
                    floor_reached=bool(i_min < int(np.nonzero(usable)[0][-1])))


def analyse_trace(trace, progress: Optional[Callable[[int, Optional[int]], None]] = None) -> Dict[str, object]:
    """Allan curves and fits for the gyro and accelerometer axes of a trace at rest.

    Returns {"tau": (M,), "gyro": (M, 3), "accel": (M, 3), "gyro_fit": [NoiseFit]*3, "accel_fit": [...],
    "rate_hz": float, "warnings": [str]}. ``progress(done, total)`` counts the taus of both sensors.
    """
    t = np.asarray(trace.t)
    if len(t) < 30:
        raise ValueError(f"{len(t)} samples are too few for an Allan analysis")
    steps = np.diff(t)
    tau0 = float(np.median(steps))
    warnings: List[str] = []
    gaps = int(np.sum(steps > 1.5 * tau0))
    if gaps:
        warnings.append(f"{gaps} gap(s) in the timestamps (dropped samples?): taken as equally spaced")
    jit = float(np.std(steps) / tau0)
    if jit > 0.05:
        warnings.append(f"timestamp jitter {100 * jit:.0f}% of the step: taken as equally spaced")
    out: Dict[str, object] = {"rate_hz": 1.0 / tau0, "warnings": warnings}
    ok = np.isfinite(trace.gyr).all(axis=1) & np.isfinite(trace.acc).all(axis=1)
    if not ok.all():
        warnings.append(f"{int((~ok).sum())} sample(s) without a gyro or accelerometer value left out")
    for key, data in (("gyro", trace.gyr), ("accel", trace.acc)):
        flat = [ax for ax, col in zip("xyz", data[ok].T) if np.ptp(col) == 0.0]
        if flat:
            raise ValueError(f"{key} {', '.join(flat)}: the signal is constant (a noise-free or stuck sensor): "
                             "no noise to analyse")
        base = 0 if key == "gyro" else 1
        tau, adev = allan_deviation(data[ok], tau0, progress=None if progress is None else (
            lambda i, m, b=base: progress(b * m + i, 2 * m)))
        out["tau"] = tau
        out[key] = adev
        out[key + "_fit"] = [fit_noise(tau, adev[:, i], record_s=int(ok.sum()) * tau0) for i in range(3)]
    acc_mean = np.nanmean(trace.acc, axis=0)
    if abs(np.linalg.norm(acc_mean) - STANDARD_GRAVITY) > 1.0:
        warnings.append(f"mean specific force {np.linalg.norm(acc_mean):.2f} m/s² is far from 1 g: not at rest?")
    if np.nanmax(np.abs(trace.gyr - np.nanmean(trace.gyr, axis=0))) > 0.5:
        warnings.append("gyro varies by more than 0.5 rad/s: not at rest? the figures mean little")
    return out


def format_table(result: Dict[str, object]) -> str:
    """A table of the figures with units, per axis."""
    rows = [f"{'sensor':6s} {'axis':4s} {'noise density':>52s}   {'bias instability':>30s}   {'tau_min':>8s}"
            f"   {'bias random walk':>24s}"]
    conv = {"gyro": (math.degrees(1.0), "dps/rtHz", math.degrees(1.0) * 3600.0, "deg/h"),
            "accel": (1e6 / STANDARD_GRAVITY, "ug/rtHz", 1e6 / STANDARD_GRAVITY, "ug")}
    si = {"gyro": ("rad/s/rtHz", "rad/s", "rad/s2/rtHz"), "accel": ("m/s2/rtHz", "m/s2", "m/s3/rtHz")}
    for key in ("gyro", "accel"):
        fits: List[NoiseFit] = result[key + "_fit"]  # type: ignore[assignment]
        c_n, u_n, c_b, u_b = conv[key]
        for ax, f in zip("xyz", fits):
            rw = f"{f.bias_rw:.3g} {si[key][2]}" if math.isfinite(f.bias_rw) else "not reached"
            # ARW in deg/sqrt(h) and VRW in m/s/sqrt(h): the same figure per sqrt(hour) (x 60), as IMU vendors quote it
            rw_txt = (f"ARW {math.degrees(f.noise_density) * 60.0:.3g} deg/rth" if key == "gyro"
                      else f"VRW {f.noise_density * 60.0:.3g} m/s/rth")
            n_txt = f"{f.noise_density:.4g} {si[key][0]} ({f.noise_density * c_n:.3g} {u_n}, {rw_txt})"
            le = "" if f.floor_reached else "<="  # the record ends before the curve turns: an upper bound
            b_txt = f"{le}{f.bias_instability:.3g} {si[key][1]} ({f.bias_instability * c_b:.3g} {u_b})"
            rows.append(f"{key:6s} {ax:4s} {n_txt:>52s}   {b_txt:>30s}   {f.tau_min:6.3g} s   {rw:>24s}")
    return "\n".join(rows)


def plot_allan(result: Dict[str, object], path: str, title: Optional[str] = None) -> None:
    """Log-log Allan deviation of the gyro and accelerometer axes, with the -1/2 fit lines, to an image file."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tau = np.asarray(result["tau"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, key, unit in ((axes[0], "gyro", "rad/s"), (axes[1], "accel", "m/s²")):
        adev = np.asarray(result[key])
        for i, name in enumerate("xyz"):
            f: NoiseFit = result[key + "_fit"][i]  # type: ignore[index]
            (line,) = ax.loglog(tau, adev[:, i], label=f"{name}: N={f.noise_density:.3g}, B={f.bias_instability:.3g}")
            ax.loglog(tau, f.noise_density / np.sqrt(tau), "--", color=line.get_color(), lw=0.8)
        ax.set_xlabel("tau (s)")
        ax.set_ylabel(f"Allan deviation ({unit})")
        ax.set_title(f"{key}: N at tau=1 s of the -1/2 line; B = min/0.664")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
