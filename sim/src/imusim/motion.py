# SPDX-License-Identifier: MIT
"""Motion scenarios with exact ground truth.

A motion is an orientation written as a product of rotations about fixed axes by scalar angle functions with
closed-form derivatives,

    q(t) = q0 (x) exp(th_1(t) a_1) (x) exp(th_2(t) a_2) (x) ... (x) exp(th_n(t) a_n),

so both the orientation and the body-frame angular velocity are exact at any time:

    w_body(t) = sum_i  S_i(t)* (x) (0, a_i) (x) S_i(t) * dth_i/dt,
    S_i = exp(th_{i+1} a_{i+1}) (x) ... (x) exp(th_n a_n)

(differentiate q and use 2 exp(th a)* d/dt exp(th a) = (0, a dth/dt) for a fixed unit axis a). Euler angles
roll-pitch-yaw are the case (z, yaw), (y, pitch), (x, roll) -- R = Rz Ry Rx as in CONVENTIONS.md.
The world linear acceleration (m/s², ENU, without gravity) and an added world magnetic field (µT, a disturbance
window) are closed-form too. The sensor sits at the body origin: no lever-arm terms.
Quaternions are scalar first, body->world ENU; rotation maths from ``orient.rotation``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple

import numpy as np

from orient.rotation import quat_conj, quat_exp, quat_mul, quat_rotate

__all__ = ["Angle", "Const", "Ramp", "Sines", "MinJerk", "VecSines", "MagWindow", "Motion", "SCENARIOS",
           "make_scenario", "scenario_help"]

EX = np.array([1.0, 0.0, 0.0])
EY = np.array([0.0, 1.0, 0.0])
EZ = np.array([0.0, 0.0, 1.0])
TWO_PI = 2.0 * np.pi


class Angle:
    """A scalar angle (rad) of time with its exact derivative (rad/s)."""

    def __call__(self, t: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:  # pragma: no cover - interface
        raise NotImplementedError


@dataclass
class Const(Angle):
    value: float

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return np.full_like(t, self.value), np.zeros_like(t)


@dataclass
class Ramp(Angle):
    """th = start + rate * t (a constant rate)."""

    rate: float
    start: float = 0.0

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        return self.start + self.rate * t, np.full_like(t, self.rate)


@dataclass
class Sines(Angle):
    """th = offset + sum_k amp_k sin(2 pi freq_k t + phase_k)."""

    amp: Sequence[float]
    freq: Sequence[float]
    phase: Sequence[float]
    offset: float = 0.0

    def __call__(self, t):
        t = np.asarray(t, dtype=float)[..., None]
        a, f, p = (np.asarray(x, dtype=float) for x in (self.amp, self.freq, self.phase))
        arg = TWO_PI * f * t + p
        return self.offset + np.sum(a * np.sin(arg), axis=-1), np.sum(a * TWO_PI * f * np.cos(arg), axis=-1)


@dataclass
class MinJerk(Angle):
    """Sum of minimum-jerk moves (start time t0, duration T, angle A): th = A (10 u^3 - 15 u^4 + 6 u^5),
    u = clip((t - t0) / T, 0, 1). Zero rate and acceleration at both ends (Flash & Hogan, J. Neurosci. 5(7), 1985);
    the peak rate is 15/8 A / T at mid-move."""

    moves: List[Tuple[float, float, float]]
    offset: float = 0.0

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        th = np.full_like(t, self.offset)
        rate = np.zeros_like(t)
        for t0, T, A in self.moves:
            u = np.clip((t - t0) / T, 0.0, 1.0)
            th = th + A * u**3 * (10.0 - 15.0 * u + 6.0 * u * u)
            rate = rate + A / T * 30.0 * u * u * (1.0 - u) ** 2
        return th, rate


@dataclass
class VecSines:
    """A world vector sum_k amp_k (3,) sin(2 pi freq_k t + phase_k)."""

    amp: np.ndarray  # (K, 3)
    freq: np.ndarray  # (K,)
    phase: np.ndarray  # (K,)

    def __call__(self, t):
        t = np.asarray(t, dtype=float)[..., None]
        s = np.sin(TWO_PI * np.asarray(self.freq) * t + np.asarray(self.phase))  # (N, K)
        return s @ np.asarray(self.amp, dtype=float)


@dataclass
class MagWindow:
    """An added world field ``field`` (µT) between t_on and t_off with raised-cosine ramps of ``ramp`` seconds."""

    field: np.ndarray
    t_on: float
    t_off: float
    ramp: float = 0.5

    def weight(self, t):
        t = np.asarray(t, dtype=float)
        up = np.clip((t - self.t_on) / self.ramp, 0.0, 1.0)
        down = np.clip((self.t_off - t) / self.ramp, 0.0, 1.0)
        return 0.5 - 0.5 * np.cos(np.pi * np.minimum(up, down))

    def __call__(self, t):
        return self.weight(t)[..., None] * np.asarray(self.field, dtype=float)


@dataclass
class Motion:
    """Closed-form motion: orientation, body rate, world linear acceleration and added world magnetic field."""

    factors: List[Tuple[np.ndarray, Angle]]
    q0: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    lin_acc: Optional[Callable[[np.ndarray], np.ndarray]] = None
    mag_dist: Optional[MagWindow] = None
    description: str = ""

    def _factor_quats(self, t: np.ndarray) -> Tuple[List[np.ndarray], List[np.ndarray]]:
        quats, rates = [], []
        for axis, ang in self.factors:
            th, rate = ang(t)
            quats.append(quat_exp(np.asarray(axis, dtype=float) * th[..., None]))
            rates.append(rate)
        return quats, rates

    def orientation(self, t) -> np.ndarray:
        """Truth quaternions (N, 4), scalar first, body->world ENU, at times t (s)."""
        t = np.asarray(t, dtype=float)
        q = np.broadcast_to(np.asarray(self.q0, dtype=float), t.shape + (4,))
        for fq in self._factor_quats(t)[0]:
            q = quat_mul(q, fq)
        return np.asarray(q)

    def body_rate(self, t) -> np.ndarray:
        """Instantaneous body-frame angular velocity (N, 3), rad/s, at times t."""
        t = np.asarray(t, dtype=float)
        quats, rates = self._factor_quats(t)
        w = np.zeros(t.shape + (3,))
        suffix = np.broadcast_to(np.array([1.0, 0.0, 0.0, 0.0]), t.shape + (4,))
        for (axis, _), fq, rate in reversed(list(zip(self.factors, quats, rates))):
            w = w + quat_rotate(quat_conj(suffix), np.broadcast_to(np.asarray(axis, float), t.shape + (3,))) \
                * rate[..., None]
            suffix = quat_mul(fq, suffix)
        return w

    def acc_world(self, t) -> np.ndarray:
        """World linear acceleration (N, 3), m/s², ENU, gravity not included."""
        t = np.asarray(t, dtype=float)
        return np.zeros(t.shape + (3,)) if self.lin_acc is None else np.asarray(self.lin_acc(t))

    def mag_world_added(self, t) -> np.ndarray:
        """Added world magnetic field (N, 3), µT (a disturbance), zero outside the window."""
        t = np.asarray(t, dtype=float)
        return np.zeros(t.shape + (3,)) if self.mag_dist is None else self.mag_dist(t)


# ---------------------------------------------------------------------------------------------------------------
# Scenarios. Each takes (duration s, numpy Generator, **params) and returns a Motion. Params are floats given on
# the command line as --param key=value; the defaults are in the table below.

def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n == 0.0:
        raise ValueError(f"axis {v.tolist()} has no direction")
    return v / n


def _rpy_factors(roll: float, pitch: float, yaw: float) -> List[Tuple[np.ndarray, Angle]]:
    return [(EZ, Const(yaw)), (EY, Const(pitch)), (EX, Const(roll))]


def _random_q0(rng: np.random.Generator) -> np.ndarray:
    """A random orientation with a tilt up to 30 degrees and any heading (how a board typically lies)."""
    yaw = rng.uniform(-np.pi, np.pi)
    pitch, roll = rng.uniform(-np.pi / 6, np.pi / 6, size=2)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    for axis, a in ((EZ, yaw), (EY, pitch), (EX, roll)):
        q = quat_mul(q, quat_exp(axis * a))
    return q


def _random_sines(rng, n: int, f_lo: float, f_hi: float, peak_rate: float) -> Sines:
    """n sinusoids with log-uniform frequencies whose rate amplitudes add up to peak_rate (rad/s)."""
    freq = np.exp(rng.uniform(np.log(f_lo), np.log(f_hi), size=n))
    share = rng.dirichlet(np.ones(n)) * peak_rate
    return Sines(amp=(share / (TWO_PI * freq)).tolist(), freq=freq.tolist(), phase=rng.uniform(0, TWO_PI, n).tolist())


def _random_acc(rng, n: int, f_lo: float, f_hi: float, peak: float) -> VecSines:
    freq = np.exp(rng.uniform(np.log(f_lo), np.log(f_hi), size=n))
    amp = rng.normal(size=(n, 3))
    amp *= peak / np.sum(np.linalg.norm(amp, axis=1))
    return VecSines(amp=amp, freq=freq, phase=rng.uniform(0, TWO_PI, n))


def _moves(rng, duration: float, first_rest: float, move_s: Tuple[float, float], rest_s: Tuple[float, float],
           max_angle: float, n_axes: int = 3) -> List[List[Tuple[float, float, float]]]:
    """Minimum-jerk moves on n_axes angles, all moving together, separated by rests."""
    per_axis: List[List[Tuple[float, float, float]]] = [[] for _ in range(n_axes)]
    t = first_rest
    while True:
        T = rng.uniform(*move_s)
        if t + T > duration - 0.5:
            break
        for k in range(n_axes):
            per_axis[k].append((t, T, rng.uniform(-max_angle, max_angle)))
        t += T + rng.uniform(*rest_s)
    return per_axis


def scenario_static(duration, rng, roll_deg=10.0, pitch_deg=-5.0, yaw_deg=30.0):
    """At rest at a fixed roll/pitch/yaw (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    return Motion(_rpy_factors(*np.deg2rad([roll_deg, pitch_deg, yaw_deg])), description="static")


def scenario_constant_rate(duration, rng, dps=500.0, ax=1.0, ay=0.0, az=0.0):
    """Constant body rate of dps about the body axis (ax, ay, az), from a random orientation."""
    axis = _unit([ax, ay, az])
    return Motion([(axis, Ramp(np.deg2rad(dps)))], q0=_random_q0(rng),
                  description=f"constant body rate {dps:g} dps about {axis.round(4).tolist()}")


def scenario_coning(duration, rng, cone_deg=10.0, freq_hz=2.0):
    """Classic coning: the body z axis sweeps a cone of half-angle cone_deg at freq_hz.

    q(t) = exp(W t z) exp(b x) exp(-W t z), W = 2 pi freq_hz, b = cone_deg."""
    W = TWO_PI * freq_hz
    return Motion([(EZ, Ramp(W)), (EX, Const(np.deg2rad(cone_deg))), (EZ, Ramp(-W))],
                  description=f"coning {cone_deg:g} deg at {freq_hz:g} Hz")


def scenario_random(duration, rng, max_dps=200.0):
    """Random smooth rotation (sums of 0.05-1.5 Hz sinusoids on yaw, pitch, roll), rates up to about max_dps."""
    per_axis = np.deg2rad(max_dps) / np.sqrt(3.0)
    return Motion([(EZ, _random_sines(rng, 3, 0.05, 1.5, per_axis)), (EY, _random_sines(rng, 3, 0.05, 1.5, per_axis)),
                   (EX, _random_sines(rng, 3, 0.05, 1.5, per_axis))], q0=_random_q0(rng),
                  description=f"random smooth rotation, rates up to about {max_dps:g} dps")


def scenario_handheld(duration, rng, max_dps=120.0, acc=3.0):
    """Held in a hand: slow heading wander, tilting, 4-10 Hz tremor, hand translations (0.3-3 Hz)."""
    r = np.deg2rad(max_dps)
    yaw = _random_sines(rng, 3, 0.03, 0.5, 0.5 * r)
    pitch = _random_sines(rng, 3, 0.1, 1.5, 0.25 * r)
    tremor = _random_sines(rng, 2, 4.0, 10.0, np.deg2rad(5.0))  # physiological tremor band
    pitch = Sines(list(pitch.amp) + list(tremor.amp), list(pitch.freq) + list(tremor.freq),
                  list(pitch.phase) + list(tremor.phase))
    roll = _random_sines(rng, 3, 0.1, 1.5, 0.25 * r)
    return Motion([(EZ, yaw), (EY, pitch), (EX, roll)], q0=_random_q0(rng), lin_acc=_random_acc(rng, 4, 0.3, 3.0, acc),
                  description="handheld motion with linear accelerations")


def scenario_walking(duration, rng, step_hz=1.8, turn_every=10.0):
    """Walking with the sensor on the trunk: vertical bounce at step rate (about 2 m/s²), lateral sway at half
    the step rate, small pitch/roll oscillation, 90-degree turns every ``turn_every`` s (min-jerk, 2 s)."""
    f = step_hz
    turns = [(t0, 2.0, float(rng.choice([-1.0, 1.0])) * np.pi / 2) for t0 in np.arange(turn_every / 2, duration - 2.0,
                                                                                             turn_every)]
    yaw = MinJerk(turns, offset=rng.uniform(-np.pi, np.pi))
    pitch = Sines([np.deg2rad(3.0), np.deg2rad(1.0)], [f, 2 * f], rng.uniform(0, TWO_PI, 2).tolist())
    roll = Sines([np.deg2rad(4.0)], [f / 2], [rng.uniform(0, TWO_PI)])
    acc = VecSines(amp=np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 0.8], [0.8, 0.0, 0.0], [0.0, 0.6, 0.0]]),
                   freq=np.array([f, 2 * f, f / 2, f]), phase=rng.uniform(0, TWO_PI, 4))
    return Motion([(EZ, yaw), (EY, pitch), (EX, roll)], lin_acc=acc, description=f"walking at {f:g} steps/s")


def scenario_translation(duration, rng, acc=5.0, max_dps=30.0):
    """Slow rotation with strong linear accelerations (0.3-2 Hz, peak about acc m/s²), as in BROAD's translation
    trials."""
    base = scenario_random(duration, rng, max_dps=max_dps)
    base.lin_acc = _random_acc(rng, 4, 0.3, 2.0, acc)
    base.description = f"slow rotation with linear accelerations up to about {acc:g} m/s²"
    return base


def scenario_rest(duration, rng, max_deg=90.0, first_rest=3.0):
    """Moves of 1-3 s separated by rests of 1-4 s (and a rest at the start): bias estimation and rest detection."""
    axes = _moves(rng, duration, first_rest, (1.0, 3.0), (1.0, 4.0), np.deg2rad(max_deg))
    return Motion([(EZ, MinJerk(axes[0])), (EY, MinJerk(axes[1])), (EX, MinJerk(axes[2]))], q0=_random_q0(rng),
                  description="moves separated by rest periods")


def scenario_fast_turns(duration, rng, peak_dps=1000.0, angle_deg=180.0):
    """Fast turns of angle_deg peaking at peak_dps (min-jerk: T = 15/8 A / peak), mostly about z, with rests."""
    A = np.deg2rad(angle_deg)
    T = 1.875 * A / np.deg2rad(peak_dps)
    turns, tilts = [], []
    t = 1.0
    while t + T < duration - 0.5:
        turns.append((t, T, float(rng.choice([-1.0, 1.0])) * A))
        tilts.append((t, T, rng.uniform(-0.2, 0.2) * A))
        t += T + rng.uniform(0.5, 1.5)
    return Motion([(EZ, MinJerk(turns)), (EX, MinJerk(tilts))], q0=_random_q0(rng),
                  description=f"fast {angle_deg:g}-degree turns peaking at {peak_dps:g} dps")


def scenario_vibration(duration, rng, acc=5.0, freq_hz=120.0, ang_deg=0.05):
    """Slow rotation with machine vibration: linear acc amplitude ``acc`` at freq_hz and 1.7 freq_hz, and an angular
    vibration of ang_deg. Above the Nyquist rate of the chosen sample rate this aliases, as on a real sensor
    without a matching low-pass."""
    base = scenario_random(duration, rng, max_dps=30.0)
    a = np.deg2rad(ang_deg)
    vib = VecSines(amp=rng.normal(size=(2, 3)) * acc / np.sqrt(3.0), freq=np.array([freq_hz, 1.7 * freq_hz]),
                   phase=rng.uniform(0, TWO_PI, 2))
    base.factors.append((_unit(rng.normal(size=3)), Sines([a], [freq_hz], [0.0])))
    base.lin_acc = vib
    base.description = f"slow rotation with {acc:g} m/s² vibration at {freq_hz:g} Hz"
    return base


def scenario_mag_disturbance(duration, rng, field_ut=40.0, start_frac=0.4, end_frac=0.6):
    """Slow random rotation with an added field of field_ut µT (fixed world direction) from start_frac to end_frac
    of the duration (a magnet or steel nearby)."""
    base = scenario_random(duration, rng, max_dps=60.0)
    base.mag_dist = MagWindow(field=_unit(rng.normal(size=3)) * field_ut, t_on=start_frac * duration,
                              t_off=end_frac * duration, ramp=min(0.5, 0.05 * duration))
    base.description = (f"slow rotation with a {field_ut:g} µT magnetic disturbance from "
                        f"{start_frac * duration:g} s to {end_frac * duration:g} s")
    return base


SCENARIOS: Dict[str, Callable[..., Motion]] = {
    "static": scenario_static,
    "constant_rate": scenario_constant_rate,
    "coning": scenario_coning,
    "random": scenario_random,
    "handheld": scenario_handheld,
    "walking": scenario_walking,
    "translation": scenario_translation,
    "rest": scenario_rest,
    "fast_turns": scenario_fast_turns,
    "vibration": scenario_vibration,
    "mag_disturbance": scenario_mag_disturbance,
}


def make_scenario(name: str, duration: float, rng: np.random.Generator, **params: float) -> Motion:
    """Build scenario ``name`` with float parameters; unknown names or parameters are a ValueError."""
    import inspect

    try:
        fn = SCENARIOS[name]
    except KeyError:
        raise ValueError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
    allowed = [p for p in inspect.signature(fn).parameters if p not in ("duration", "rng")]
    bad = [k for k in params if k not in allowed]
    if bad:
        raise ValueError(f"scenario {name!r} has no parameter {', '.join(bad)}; "
                         f"it takes {', '.join(allowed) or 'none'}")
    return fn(duration, rng, **{k: float(v) for k, v in params.items()})


def scenario_help() -> str:
    """One line per scenario: name, first docstring line or description, parameters with defaults."""
    import inspect

    lines = []
    for name, fn in SCENARIOS.items():
        ps = [f"{p.name}={p.default:g}" for p in inspect.signature(fn).parameters.values()
              if p.name not in ("duration", "rng")]
        doc = " ".join((fn.__doc__ or "").split("\n\n")[0].split())
        first = doc.split(". ")[0].rstrip(".") if doc else name.replace("_", " ")
        lines.append(f"  {name:16s} {first}"
                     + (f" [{', '.join(ps)}]" if ps else ""))
    return "\n".join(lines)
