# SPDX-License-Identifier: MIT
"""``imusim fit``: a sensor preset whose noise matches a recording at rest.

Per axis, from the Allan curve (imusim.allan): the noise density N (the -1/2 line at tau = 1 s) and the bias
random walk K (the +1/2 tail, 0 where the record does not reach it) as the table shows them; and the generator's
bias-instability level B_sim such that white noise, random walk and flicker add up to the measured curve around
its minimum: (0.664 B_sim)² = median over tau_min/3 .. 3 tau_min of sigma²(tau) - N²/tau - K² tau/3 (IEEE Std
952-1997 C: the three terms' Allan variances add), with the flicker floor placed at tau_min/10 .. 10 tau_min. So the
curve of a trace generated from the preset has about the same minimum (min/0.664, the printed bias instability)
as the recording. Pure white noise leaves no residual, so B_sim is then about 0.
The magnetometer's per-sample noise is the standard deviation of each axis at rest (after removing a straight-line
trend) and its rate the fraction of samples that carry a value times the trace rate. Ranges, quantization and
tolerances come from ``base`` when given, else the fitted sensor has none (ideal apart from its noise).
"""
from __future__ import annotations

import math
from typing import Any, Dict, Optional

import numpy as np

from imusim.allan import BI_FACTOR, analyse_trace
from imusim.sensor import load_preset, validate_preset

__all__ = ["fit_preset"]


def _detrended_std(t: np.ndarray, x: np.ndarray) -> float:
    a = np.vstack([t - t.mean(), np.ones_like(t)]).T
    coef, *_ = np.linalg.lstsq(a, x, rcond=None)
    return float(np.std(x - a @ coef))


def fit_preset(trace, base: Optional[str] = None, name: Optional[str] = None) -> Dict[str, Any]:
    """A preset dict (JSON-ready) fitted to ``trace`` recorded at rest."""
    res = analyse_trace(trace)
    if base:
        p = load_preset(base)
        for tri in ("gyro", "accel", "mag"):
            for k in ("noise_density", "noise_rms", "bias_rw", "bias_instability", "bias_instability_tau", "note"):
                p.get(tri, {}).pop(k, None)
    else:
        p = {"gyro": {"bias": [0.0] * 3, "scale": [0.0] * 3, "misalignment": np.eye(3).tolist()},
             "accel": {"bias": [0.0] * 3, "scale": [0.0] * 3, "misalignment": np.eye(3).tolist()},
             "mag": {"hard_iron": [0.0] * 3, "soft_iron": np.eye(3).tolist()}}
    src = trace.source or "unknown source"
    p["name"] = name or f"fit:{src}"[:60]
    p["source"] = (f"imusim fit of {len(trace)} samples at rest ({src}); noise from the Allan deviation"
                   + (f", ranges and tolerances from preset {base}" if base else ""))
    for key in ("gyro", "accel"):
        fits = res[key + "_fit"]
        spec = p.setdefault(key, {})
        spec["noise_density"] = [f.noise_density for f in fits]
        spec["bias_rw"] = [f.bias_rw if math.isfinite(f.bias_rw) else 0.0 for f in fits]
        tau, adev = np.asarray(res["tau"]), np.asarray(res[key])
        b_sim, taus = [], []
        for i, f in enumerate(fits):
            k = f.bias_rw if math.isfinite(f.bias_rw) else 0.0
            near = (tau >= f.tau_min / 3.0) & (tau <= 3.0 * f.tau_min)
            resid = adev[near, i] ** 2 - f.noise_density**2 / tau[near] - k * k * tau[near] / 3.0
            b_sim.append(math.sqrt(max(0.0, float(np.median(resid)))) / BI_FACTOR)
            taus.append(f.tau_min)
        spec["bias_instability"] = b_sim
        t_mid = float(np.exp(np.mean(np.log(taus))))
        spec["bias_instability_tau"] = [t_mid / 10.0, t_mid * 10.0]
        spec["note"] = ("noise_density: the -1/2 Allan line at tau = 1 s; bias_rw: the +1/2 tail (0 where not "
                        "reached); bias_instability: flicker level that, with the other two, gives the measured "
                        "Allan minimum (printed bias instabilities: "
                        + ", ".join(f"{f.bias_instability:.3g}" for f in fits) + ")")
    if trace.mag is not None and np.isfinite(trace.mag).all(axis=1).sum() >= 10:
        ok = np.isfinite(trace.mag).all(axis=1)
        spec = p.setdefault("mag", {})
        spec.pop("noise_density", None)
        spec["noise_rms"] = [_detrended_std(trace.t[ok], trace.mag[ok, i]) for i in range(3)]
        frac = float(ok.mean())
        rate = frac * res["rate_hz"]
        if frac < 0.95:
            spec["rate_hz"] = rate
        else:
            spec.pop("rate_hz", None)
        spec["note"] = "noise_rms: per-axis standard deviation at rest (linear trend removed)"
    return validate_preset(p, "fitted preset")
