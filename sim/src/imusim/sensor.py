# SPDX-License-Identifier: MIT
"""Per-axis sensor error model and presets for real parts.

For each triad (gyroscope, accelerometer, magnetometer) the output at sample k is

    y_k = sat(quant( T x_k + b + r_k + f_k + n_k ))

- x_k: the true body-frame quantity (rad/s, m/s², µT);
- T = diag(1 + s) M: scale-factor errors s and axis misalignment / cross-axis sensitivity M (I with small
  off-diagonal terms); for the magnetometer T is the soft-iron matrix (symmetric, near I);
- b: constant bias (the magnetometer's hard iron);
- r_k: bias random walk, r_k = r_{k-1} + K sqrt(dt) w_k (Allan deviation K sqrt(tau/3), IEEE Std 952-1997 Annex C);
- f_k: bias instability (flicker, 1/f) of level B, made as a sum of first-order Gauss-Markov processes with
  correlation times spread evenly in log over ``bias_instability_tau`` = [lo, hi] s (two per decade, equal
  variances: their spectra add up to about 1/f between 1/(2 pi hi) and 1/(2 pi lo)), scaled so the Allan deviation
  is flat at 0.664 B between about 3 lo and hi / 3 (IEEE Std 952-1997 C.3: flicker gives sigma = 0.664 B);
- n_k: white noise of standard deviation N sqrt(fs), where N is the noise density (units/sqrt(Hz)) read as the
  Allan coefficient: the Allan deviation of the output is N / sqrt(tau), so N is read at tau = 1 s. (Taking N
  as a one-sided spectral level instead would give N sqrt(fs/2) per sample; the Allan reading is used because it
  is what `imusim allan` measures and `imusim fit` writes back.) A magnetometer may give its noise as
  ``noise_rms`` per sample instead;
- quant: rounding to the LSB; sat: the 16-bit output range, [-32768, 32767] LSB (``full_scale`` = 32768 LSB,
  from the datasheet sensitivity, so e.g. the MPU-9250's "+-2000 dps" at 16.4 LSB/dps saturates at 1998 dps).

Every parameter may be a scalar (all axes) or a 3-vector (per axis). Units in presets are SI (rad/s, m/s², µT,
s); the datasheet figures they come from are given in each preset's ``source`` in the datasheet's own units.
Unspecified realisations (bias, scale, misalignment, hard/soft iron) are drawn uniformly within the preset's
tolerances from the seeded generator; given ones (``bias``, ``scale``, ``misalignment``, ``hard_iron``,
``soft_iron``) are used as they are.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, Tuple

import numpy as np

__all__ = ["Triad", "PRESETS", "load_preset", "realize_triad", "noise_free_preset", "STANDARD_GRAVITY",
           "preset_help", "validate_preset"]

STANDARD_GRAVITY = 9.80665
BI_FACTOR = math.sqrt(2.0 * math.log(2.0) / math.pi)  # 0.664: Allan floor of flicker noise per unit B
DEFAULT_FLICKER_TAU = (1.0, 1000.0)  # s: where a MEMS gyro's flicker floor typically lies
DEG = math.pi / 180.0
UG = 1e-6 * STANDARD_GRAVITY  # m/s² per µg
GAUSS_UT = 100.0  # µT per gauss

TRIADS = ("gyro", "accel", "mag")
_TRIAD_KEYS = {"full_scale", "lsb", "noise_density", "noise_rms", "bias", "bias_tol", "bias_rw", "scale",
               "scale_tol", "misalignment", "cross_axis_tol", "hard_iron", "hard_iron_tol", "soft_iron",
               "soft_iron_tol", "rate_hz", "bias_instability", "bias_instability_tau", "note"}
_TOP_KEYS = {"name", "source", "gyro", "accel", "mag", "timing"}
_TIMING_KEYS = {"jitter_s", "drop_prob"}


def _mpu9250() -> Dict[str, Any]:
    return {
        "name": "mpu9250",
        "source": ("InvenSense PS-MPU-9250A-01 rev 1.1: sec. 3.1 gyro FS_SEL=3 +-2000 dps (16.4 LSB/dps), "
                   "sensitivity tolerance +-3%, cross-axis +-2%, initial ZRO +-5 dps, rate noise 0.01 dps/rtHz; "
                   "sec. 3.2 accel AFS_SEL=2 +-8 g (4096 LSB/g), tolerance +-3%, cross-axis +-2%, zero-g +-60 mg "
                   "(80 mg z), noise 300 ug/rtHz; sec. 3.3 magnetometer (AK8963) +-4800 uT, 16-bit 0.15 uT/LSB, "
                   "continuous mode 2 = 100 Hz. Bias random walk, magnetometer noise and hard/soft iron are not "
                   "in the datasheet: assumed typical values (say so when quoting results)."),
        "gyro": {"full_scale": 32768.0 * DEG / 16.4, "lsb": DEG / 16.4, "noise_density": 0.01 * DEG,
                 "bias_tol": 5.0 * DEG, "bias_rw": 2e-5, "scale_tol": 0.03, "cross_axis_tol": 0.02},
        "accel": {"full_scale": 8.0 * STANDARD_GRAVITY, "lsb": 8.0 * STANDARD_GRAVITY / 32768.0,
                  "noise_density": 300.0 * UG, "bias_tol": [0.060 * STANDARD_GRAVITY, 0.060 * STANDARD_GRAVITY,
                                                            0.080 * STANDARD_GRAVITY],
                  "bias_rw": 1e-4, "scale_tol": 0.03, "cross_axis_tol": 0.02},
        "mag": {"full_scale": 4912.0, "lsb": 0.15, "noise_rms": 0.3, "rate_hz": 100.0, "hard_iron_tol": 20.0,
                "soft_iron_tol": 0.03},
        "timing": {"jitter_s": 0.0, "drop_prob": 0.0},
    }


def _lsm6dso_lis3mdl() -> Dict[str, Any]:
    return {
        "name": "lsm6dso",
        "source": ("ST DS12140 (LSM6DSO) Table 2: gyro +-2000 dps (70 mdps/LSB), zero-rate level +-1 dps, rate "
                   "noise density 3.8 mdps/rtHz (high-performance mode); accel +-8 g (0.244 mg/LSB), zero-g "
                   "offset +-20 mg, noise density 70 ug/rtHz (high-performance mode). ST DocID024204 (LIS3MDL) "
                   "Table 3: +-4 gauss (6842 LSB/gauss), RMS noise 3.2 mgauss x/y, 4.1 mgauss z (ultra-high-"
                   "performance), ODR 80 Hz. Sensitivity/cross-axis tolerances (+-1%), bias random walk and "
                   "hard/soft iron are assumed typical values, not datasheet figures."),
        "gyro": {"full_scale": 32768.0 * 70e-3 * DEG, "lsb": 70e-3 * DEG,
                 "noise_density": 3.8e-3 * DEG, "bias_tol": 1.0 * DEG, "bias_rw": 1e-5, "scale_tol": 0.01,
                 "cross_axis_tol": 0.01},
        "accel": {"full_scale": 32768.0 * 0.244e-3 * STANDARD_GRAVITY, "lsb": 0.244e-3 * STANDARD_GRAVITY,
                  "noise_density": 70.0 * UG, "bias_tol": 0.020 * STANDARD_GRAVITY, "bias_rw": 5e-5,
                  "scale_tol": 0.01, "cross_axis_tol": 0.01},
        "mag": {"full_scale": 32768.0 * GAUSS_UT / 6842.0, "lsb": GAUSS_UT / 6842.0, "noise_rms": [0.32, 0.32, 0.41],
                "rate_hz": 80.0, "hard_iron_tol": 20.0, "soft_iron_tol": 0.03},
        "timing": {"jitter_s": 0.0, "drop_prob": 0.0},
    }


def noise_free_preset() -> Dict[str, Any]:
    """An ideal sensor: no noise, bias, scale or axis errors, no quantization or saturation, magnetometer at the
    full rate. For integration tests (truth and signals agree to float rounding)."""
    ideal = {"full_scale": math.inf, "lsb": 0.0, "noise_density": 0.0, "bias": [0.0, 0.0, 0.0], "bias_rw": 0.0,
             "scale": [0.0, 0.0, 0.0], "misalignment": np.eye(3).tolist()}
    return {"name": "noise_free", "source": "ideal sensor (imusim noise_free preset)", "gyro": dict(ideal),
            "accel": dict(ideal),
            "mag": {"full_scale": math.inf, "lsb": 0.0, "noise_rms": 0.0, "hard_iron": [0.0, 0.0, 0.0],
                    "soft_iron": np.eye(3).tolist()},
            "timing": {"jitter_s": 0.0, "drop_prob": 0.0}}


# What is left of a gyro's turn-on bias after a board's calibration, for the estimator to track (0.9, -1.1, 0.6 deg/s).
CALIBRATED_GYRO_BIAS = [0.015, -0.02, 0.01]


def _mpu9250_calibrated() -> Dict[str, Any]:
    """The MPU-9250 after a board's calibration (orientd --gyro-offset/--acc-matrix/--mag-offset ...): no scale,
    misalignment, accelerometer bias or hard/soft iron errors; noise, quantization, saturation and a residual gyro
    bias (CALIBRATED_GYRO_BIAS) remain."""
    p = _mpu9250()
    p["gyro"].update(bias=list(CALIBRATED_GYRO_BIAS), scale=[0.0, 0.0, 0.0], misalignment=np.eye(3).tolist())
    p["accel"].update(bias=[0.0, 0.0, 0.0], scale=[0.0, 0.0, 0.0], misalignment=np.eye(3).tolist())
    p["mag"].update(hard_iron=[0.0, 0.0, 0.0], soft_iron=np.eye(3).tolist())
    p["name"] = "mpu9250-calibrated"
    return p


def _phone() -> Dict[str, Any]:
    """A phone-class IMU as an app reads it (cf. the Inria smartphone trials, ../shared/datasets/inria): the raw,
    uncalibrated gyro with a turn-on bias of several deg/s, an accelerometer and magnetometer already calibrated by
    the phone (accelerometer bias and hard/soft iron removed: no filter can tell them from the truth), the
    magnetometer at 50 Hz."""
    return {
        "name": "phone",
        "source": ("Bosch BST-BMI160-DS000 rev 0.9 (a common phone IMU) Table 1: gyro +-2000 dps (16.4 LSB/dps), "
                   "output noise 0.007 dps/rtHz, sensitivity tolerance +-1% (assumed with cross-axis), accel +-8 g "
                   "(4096 LSB/g), noise 180 ug/rtHz. The turn-on gyro bias (+-5 dps) follows the several deg/s the "
                   "Inria phones show uncalibrated (BMI160 ZRO: +-3 dps); the magnetometer (a phone's AK09911-"
                   "class part: 0.6 uT/LSB) is taken calibrated, 0.5 uT RMS noise, 50 Hz. Bias random walk assumed."),
        "gyro": {"full_scale": 32768.0 * DEG / 16.4, "lsb": DEG / 16.4, "noise_density": 0.007 * DEG,
                 "bias_tol": 5.0 * DEG, "bias_rw": 2e-5, "scale_tol": 0.01, "cross_axis_tol": 0.01},
        "accel": {"full_scale": 8.0 * STANDARD_GRAVITY, "lsb": 8.0 * STANDARD_GRAVITY / 32768.0,
                  "noise_density": 180.0 * UG, "bias": [0.0, 0.0, 0.0], "bias_rw": 1e-4, "scale": [0.0, 0.0, 0.0],
                  "misalignment": np.eye(3).tolist()},
        "mag": {"full_scale": 4912.0, "lsb": 0.6, "noise_rms": 0.5, "rate_hz": 50.0, "hard_iron": [0.0, 0.0, 0.0],
                "soft_iron": np.eye(3).tolist()},
        "timing": {"jitter_s": 0.0, "drop_prob": 0.0},
    }


PRESETS = {"mpu9250": _mpu9250, "mpu9250-calibrated": _mpu9250_calibrated, "lsm6dso": _lsm6dso_lis3mdl,
           "noise_free": noise_free_preset, "phone": _phone}
# The LSM6DSO preset's magnetometer is a LIS3MDL (the external magnetometer of the simulated LSM6DSO device).
PRESETS["lsm6dso+lis3mdl"] = _lsm6dso_lis3mdl


_SUMMARY = {
    "mpu9250": "InvenSense MPU-9250: +-2000 dps, +-8 g, AK8963 magnetometer at 100 Hz (PS-MPU-9250A-01)",
    "mpu9250-calibrated": "the MPU-9250 after calibration: noise, quantization and a residual gyro bias only",
    "lsm6dso": "ST LSM6DSO +-2000 dps, +-8 g (DS12140) with a LIS3MDL magnetometer at 80 Hz (DocID024204)",
    "lsm6dso+lis3mdl": "the same as lsm6dso",
    "noise_free": "an ideal sensor: no noise, bias, scale, axis errors, quantization or saturation",
    "phone": "a phone-class IMU (BMI160-like): raw gyro with a turn-on bias up to 5 dps, calibrated mag at 50 Hz",
}


def preset_help() -> str:
    return "\n".join(f"  {name:16s} {_SUMMARY.get(name, name)}" for name in PRESETS)


def validate_preset(p: Dict[str, Any], where: str = "preset") -> Dict[str, Any]:
    """Check keys and shapes; a ValueError names the bad entry."""
    if not isinstance(p, dict):
        raise ValueError(f"{where}: a preset is a JSON object")
    bad = set(p) - _TOP_KEYS
    if bad:
        raise ValueError(f"{where}: unknown key(s) {', '.join(sorted(bad))}; allowed: {', '.join(sorted(_TOP_KEYS))}")
    for tri in TRIADS:
        spec = p.get(tri, {})
        if not isinstance(spec, dict):
            raise ValueError(f"{where}: '{tri}' must be an object")
        bad = set(spec) - _TRIAD_KEYS
        if bad:
            raise ValueError(f"{where}: '{tri}' has unknown key(s) {', '.join(sorted(bad))}")
        for k, v in spec.items():
            if k == "note":
                continue
            a = np.asarray(v, dtype=float) if v is not None else None
            if a is None:
                continue
            want = ([(3, 3)] if k in ("misalignment", "soft_iron") else [(2,)] if k == "bias_instability_tau"
                    else [(), (3,)])
            if a.shape not in want:
                raise ValueError(f"{where}: '{tri}.{k}' has shape {a.shape}, expected {' or '.join(map(str, want))}")
            if np.isnan(a).any() or (k != "full_scale" and np.isinf(a).any()):
                raise ValueError(f"{where}: '{tri}.{k}' must be finite")
            if k in ("full_scale", "lsb", "noise_density", "noise_rms", "bias_tol", "bias_rw", "scale_tol",
                     "cross_axis_tol", "hard_iron_tol", "soft_iron_tol", "rate_hz", "bias_instability") \
                    and (a < 0).any():
                raise ValueError(f"{where}: '{tri}.{k}' must not be negative")
        bt = spec.get("bias_instability_tau")
        if bt is not None and not (0 < float(bt[0]) < float(bt[1])):
            raise ValueError(f"{where}: '{tri}.bias_instability_tau' must be [lo, hi] s with 0 < lo < hi")
        if "rate_hz" in spec and spec["rate_hz"] is not None and float(spec["rate_hz"]) <= 0:
            raise ValueError(f"{where}: '{tri}.rate_hz' must be positive")
    timing = p.get("timing", {})
    bad = set(timing) - _TIMING_KEYS
    if bad:
        raise ValueError(f"{where}: 'timing' has unknown key(s) {', '.join(sorted(bad))}")
    if not 0.0 <= float(timing.get("drop_prob", 0.0)) < 1.0:
        raise ValueError(f"{where}: 'timing.drop_prob' must be in [0, 1)")
    if float(timing.get("jitter_s", 0.0)) < 0:
        raise ValueError(f"{where}: 'timing.jitter_s' must not be negative")
    return p


def load_preset(name_or_path: str) -> Dict[str, Any]:
    """A preset by name (see PRESETS) or from a JSON file (as written by ``imusim fit``)."""
    if name_or_path in PRESETS:
        return PRESETS[name_or_path]()
    if os.path.exists(name_or_path) or name_or_path.endswith(".json"):
        try:
            with open(name_or_path, encoding="utf-8") as f:
                p = json.load(f)
        except OSError as e:
            raise ValueError(f"{name_or_path}: cannot read preset: {e.strerror or e}") from None
        except json.JSONDecodeError as e:
            raise ValueError(f"{name_or_path}:{e.lineno}: not valid JSON: {e.msg}") from None
        return validate_preset(p, name_or_path)
    raise ValueError(f"unknown preset {name_or_path!r}: not a file, and not one of {', '.join(PRESETS)}")


@dataclass
class Triad:
    """A realised triad error model (what one simulated sensor instance does)."""

    matrix: np.ndarray  # (3, 3): diag(1+s) M, or the soft-iron matrix
    bias: np.ndarray  # (3,) constant bias / hard iron
    noise_std: np.ndarray  # (3,) white-noise standard deviation per sample
    bias_rw: np.ndarray  # (3,) random-walk density K
    lsb: float
    full_scale: float
    flicker: np.ndarray = field(default_factory=lambda: np.zeros(3))  # (3,) bias instability B
    flicker_tau: Tuple[float, float] = DEFAULT_FLICKER_TAU

    def apply(self, x: np.ndarray, rng: np.random.Generator, dt: float) -> np.ndarray:
        """Sensor output for true values x (N, 3) sampled every dt seconds (nominal)."""
        n = x.shape[0]
        y = x @ self.matrix.T + self.bias
        if np.any(self.bias_rw > 0):
            y = y + np.cumsum(rng.normal(size=(n, 3)) * (self.bias_rw * math.sqrt(dt)), axis=0)
        if np.any(self.noise_std > 0):
            y = y + rng.normal(size=(n, 3)) * self.noise_std
        if np.any(self.flicker > 0):
            y = y + flicker_noise(n, dt, self.flicker, self.flicker_tau, rng)
        if self.lsb > 0:
            counts = np.rint(y / self.lsb)
            lim = self.full_scale / self.lsb if math.isfinite(self.full_scale) else math.inf
            # 16-bit two's complement output: full scale is 32768 LSB, the top code one LSB short of it.
            y = np.clip(counts, -math.ceil(lim - 1e-9), math.ceil(lim - 1e-9) - 1) * self.lsb
        elif math.isfinite(self.full_scale):
            y = np.clip(y, -self.full_scale, self.full_scale)
        return y

    def to_json(self) -> Dict[str, Any]:
        """The realised values, 9 significant digits (one trace metadata line; the C reader takes 4096 bytes)."""
        def r(a):
            return np.vectorize(lambda v: float(f"{v:.9g}"))(np.asarray(a, dtype=float)).tolist()

        return {"matrix": r(self.matrix), "bias": r(self.bias), "noise_std": r(self.noise_std),
                "bias_rw": r(self.bias_rw), "bias_instability": r(self.flicker),
                "bias_instability_tau": r(self.flicker_tau), "lsb": r(self.lsb),
                "full_scale": r(self.full_scale) if math.isfinite(self.full_scale) else "inf"}


def _vec(v, default: float = 0.0) -> np.ndarray:
    if v is None:
        v = default
    return np.broadcast_to(np.asarray(v, dtype=float), (3,)).copy()


def realize_triad(kind: str, spec: Dict[str, Any], rng: np.random.Generator, rate_hz: float) -> Triad:
    """Draw one sensor instance from a preset's triad spec; ``rate_hz`` is this triad's output rate."""
    if "noise_rms" in spec and spec["noise_rms"] is not None:
        noise = _vec(spec["noise_rms"])
    else:
        noise = _vec(spec.get("noise_density", 0.0)) * math.sqrt(rate_hz)
    # Draw every tolerance even when an explicit value overrides it, so one override does not reshuffle the rest.
    if kind == "mag":
        hi = rng.uniform(-1.0, 1.0, 3) * _vec(spec.get("hard_iron_tol", 0.0))
        tol = float(spec.get("soft_iron_tol", 0.0))
        d = rng.uniform(-1.0, 1.0, 3) * tol
        off = rng.uniform(-1.0, 1.0, 3) * tol / 2.0
        si = np.diag(1.0 + d)
        si[0, 1] = si[1, 0] = off[0]
        si[0, 2] = si[2, 0] = off[1]
        si[1, 2] = si[2, 1] = off[2]
        bias = _vec(spec["hard_iron"]) if spec.get("hard_iron") is not None else hi
        matrix = np.asarray(spec["soft_iron"], dtype=float) if spec.get("soft_iron") is not None else si
    else:
        b = rng.uniform(-1.0, 1.0, 3) * _vec(spec.get("bias_tol", 0.0))
        s = rng.uniform(-1.0, 1.0, 3) * _vec(spec.get("scale_tol", 0.0))
        m = np.eye(3) + (rng.uniform(-1.0, 1.0, (3, 3)) * float(spec.get("cross_axis_tol", 0.0))) * (1 - np.eye(3))
        bias = _vec(spec["bias"]) if spec.get("bias") is not None else b
        scale = _vec(spec["scale"]) if spec.get("scale") is not None else s
        mis = np.asarray(spec["misalignment"], dtype=float) if spec.get("misalignment") is not None else m
        matrix = np.diag(1.0 + scale) @ mis
    fs = spec.get("full_scale", math.inf)
    tau = spec.get("bias_instability_tau") or DEFAULT_FLICKER_TAU
    return Triad(matrix=matrix, bias=bias, noise_std=noise, bias_rw=_vec(spec.get("bias_rw", 0.0)),
                 lsb=float(spec.get("lsb", 0.0) or 0.0), full_scale=math.inf if fs in (None, "inf") else float(fs),
                 flicker=_vec(spec.get("bias_instability", 0.0)), flicker_tau=(float(tau[0]), float(tau[1])))


def _gm_components(tau: Tuple[float, float]) -> np.ndarray:
    lo, hi = tau
    return np.logspace(math.log10(lo), math.log10(hi), max(2, int(round(2 * math.log10(hi / lo))) + 1))


def gm_allan_variance(var: float, T: float, tau: np.ndarray) -> np.ndarray:
    """Allan variance of a first-order Gauss-Markov process (variance var, correlation time T) at cluster times tau:
    Var(mean over tau) - Cov(adjacent means) = 2 var T/tau (1 - T/tau (1 - e)) - var T²/tau² (1 - e)²,
    e = exp(-tau/T)."""
    tau = np.asarray(tau, dtype=float)
    e = np.exp(-tau / T)
    return 2.0 * var * T / tau * (1.0 - T / tau * (1.0 - e)) - var * (T / tau) ** 2 * (1.0 - e) ** 2


def flicker_allan_deviation(B: float, tau_range: Tuple[float, float], tau: np.ndarray) -> np.ndarray:
    """The Allan deviation of the flicker term of level B (what :func:`flicker_noise` makes), at cluster times tau."""
    comps = _gm_components(tau_range)
    return np.sqrt(sum(gm_allan_variance(1.0, T, tau) for T in comps)) * (B * BI_FACTOR / _flicker_level(tau_range))


def _flicker_level(tau_range: Tuple[float, float]) -> float:
    """Mean Allan deviation of the unit-variance component sum over the flat part, [3 lo, hi / 3] in log."""
    lo, hi = tau_range
    a, b = (3.0 * lo, hi / 3.0) if 3.0 * lo < hi / 3.0 else (math.sqrt(lo * hi),) * 2
    grid = np.logspace(math.log10(a), math.log10(b), 25)
    return float(np.mean(np.sqrt(sum(gm_allan_variance(1.0, T, grid) for T in _gm_components(tau_range)))))


def flicker_noise(n: int, dt: float, B: np.ndarray, tau_range: Tuple[float, float],
                  rng: np.random.Generator) -> np.ndarray:
    """(n, 3) bias-instability samples: per axis a sum of stationary Gauss-Markov processes (see module doc)."""
    from scipy.signal import lfilter

    comps = _gm_components(tau_range)
    s = np.asarray(B, dtype=float) * BI_FACTOR / _flicker_level(tau_range)  # per-component standard deviation
    out = np.zeros((n, 3))
    for T in comps:
        phi = math.exp(-dt / T)
        e = rng.normal(size=(n, 3)) * (s * math.sqrt(1.0 - phi * phi))
        e[0] = rng.normal(size=3) * s  # start in the stationary distribution
        out += lfilter([1.0], [1.0, -phi], e, axis=0)
    return out
