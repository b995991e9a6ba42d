# SPDX-License-Identifier: MIT
"""Trace generation: a motion (with exact truth) seen through a sensor model, sampled at a rate.

Gyro output model (``gyro_model``):
- ``"average"`` (default): each sample is the rate a real MEMS gyro's decimation filter reports over the sample
  interval, taken as the constant body rate that carries the previous sample's truth onto this one:
  w_k = log(q_{k-1}^-1 (x) q_k) / (t_k - t_{k-1}). Integrating noise-free output with the exponential map,
  q_k = q_{k-1} (x) exp(w_k dt_k), reproduces the truth exactly (to float rounding) at every rate. The first
  sample's interval is [t_0 - 1/rate, t_0].
- ``"instant"``: the instantaneous body rate at the sample time (integration then has the usual error of the
  sample rate, e.g. coning error).
Accelerometer and magnetometer samples are instantaneous values at the sample time:
f = R^T (a_world + g_up) with g_up = (0, 0, 9.80665) m/s² (what a resting accelerometer reads in ENU), and
m = R^T (B_earth + B_disturbance), B_earth = (0, 20, -45) µT by default (north and down-pointing dip; about the
field in central Europe). Truth is exact at each sample time t_k (the ``t`` column).

Timing: nominal t_k = k / rate; ``jitter_s`` adds zero-mean Gaussian jitter to each actual sample time (clipped to
+-0.3 / rate so time always increases); the sensor samples the motion at the jittered time, which the ``t``
column reports. ``drop_prob`` removes rows at random (the gyro value of a row after a gap still covers only its
own sample interval: the samples in the gap are lost, as with a FIFO overflow). A magnetometer with its own
``rate_hz`` lower than the gyro's fills its columns only on the samples where a new magnetometer value is ready,
leaving them empty (NaN) in between.

Random streams are independent per component (motion, gyro, accel, mag, timing, drops), derived from one seed
with numpy's SeedSequence, so the same seed gives the same trace and changing one option does not reshuffle the
others.
"""
from __future__ import annotations

import json
import math
from typing import Any, Callable, Dict, Optional, Sequence, Union

import numpy as np

from orient.rotation import quat_conj, quat_log, quat_mul, quat_rotate
from orient.trace import Trace

from imusim.motion import Motion, make_scenario
from imusim.sensor import STANDARD_GRAVITY, load_preset, noise_free_preset, realize_triad, validate_preset

__all__ = ["generate", "G_UP", "EARTH_FIELD", "GYRO_MODELS"]

G_UP = np.array([0.0, 0.0, STANDARD_GRAVITY])
EARTH_FIELD = (0.0, 20.0, -45.0)
GYRO_MODELS = ("average", "instant")


def generate(scenario: Union[str, Motion], preset: Union[str, Dict[str, Any]] = "mpu9250", rate_hz: float = 100.0,
             duration_s: float = 10.0, seed: int = 0, *, gyro_model: str = "average", noise_free: bool = False,
             jitter_s: Optional[float] = None, drop_prob: Optional[float] = None, mag_rate_hz: Optional[float] = None,
             earth_field: Sequence[float] = EARTH_FIELD, params: Optional[Dict[str, float]] = None,
             gyro_bias: Optional[Sequence[float]] = None,
             progress: Optional[Callable[[int, Optional[int]], None]] = None) -> Trace:
    """Generate a trace with exact truth.

    ``scenario`` is a name from :data:`imusim.motion.SCENARIOS` (with ``params``) or a :class:`Motion`;
    ``preset`` a name from :data:`imusim.sensor.PRESETS`, a JSON path or a preset dict; ``noise_free`` replaces
    the preset's sensor errors by an ideal sensor (keeping the magnetometer rate and the timing options given
    here). ``jitter_s``, ``drop_prob``, ``mag_rate_hz`` and ``gyro_bias`` (rad/s, 3 values: the constant gyro bias,
    instead of one drawn within the preset's tolerance) override the preset. ``progress(done, total)`` is called
    as the stages (motion, gyro, accelerometer, magnetometer) finish.
    """
    stage = (lambda k: progress(k, 4)) if progress is not None else (lambda k: None)  # noqa: E731
    try:
        rate_hz, duration_s = float(rate_hz), float(duration_s)
    except (TypeError, ValueError):
        raise ValueError(f"rate {rate_hz!r} and duration {duration_s!r} must be numbers") from None
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ValueError(f"rate must be a positive number of Hz, got {rate_hz!r}")
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration must be positive, got {duration_s!r}")
    if gyro_model not in GYRO_MODELS:
        raise ValueError(f"gyro model {gyro_model!r}: choose one of {', '.join(GYRO_MODELS)}")
    n = int(round(duration_s * rate_hz))
    if n < 2:
        raise ValueError(f"{duration_s} s at {rate_hz} Hz gives {n} sample(s); need at least 2")
    if n > 50_000_000:
        raise ValueError(f"{n} samples is too many for one trace (limit 5e7)")
    p = load_preset(preset) if isinstance(preset, str) else validate_preset(dict(preset))
    part = p.get("name", "custom")
    if noise_free:
        ideal = noise_free_preset()
        ideal["mag"]["rate_hz"] = p.get("mag", {}).get("rate_hz")
        p = ideal
    if gyro_bias is not None:
        gb = np.asarray(gyro_bias, dtype=float)
        if gb.shape != (3,) or not np.isfinite(gb).all():
            raise ValueError(f"gyro bias must be 3 finite numbers (rad/s), got {gyro_bias!r}")
        p = dict(p)
        p["gyro"] = dict(p.get("gyro", {}), bias=gb.tolist())
    timing = dict(p.get("timing", {}))
    jitter = float(timing.get("jitter_s", 0.0) if jitter_s is None else jitter_s)
    drop = float(timing.get("drop_prob", 0.0) if drop_prob is None else drop_prob)
    if not 0.0 <= drop < 1.0:
        raise ValueError(f"drop probability must be in [0, 1), got {drop}")
    if jitter < 0 or not math.isfinite(jitter):
        raise ValueError(f"jitter must be a non-negative number of seconds, got {jitter}")
    mrate = p.get("mag", {}).get("rate_hz") if mag_rate_hz is None else mag_rate_hz
    mrate = None if mrate is None else float(mrate)
    if mrate is not None and not (math.isfinite(mrate) and mrate > 0):
        raise ValueError(f"magnetometer rate must be positive, got {mrate}")
    if mrate is not None and mrate >= rate_hz:
        mrate = None  # a magnetometer at or above the gyro rate has a value at every sample

    ss = np.random.SeedSequence(int(seed))
    r_motion, r_gyro, r_acc, r_mag, r_time, r_drop = (np.random.default_rng(s) for s in ss.spawn(6))
    if isinstance(scenario, Motion):
        motion, name = scenario, "custom motion"
    else:
        motion, name = make_scenario(scenario, duration_s, r_motion, **(params or {})), scenario

    dt = 1.0 / rate_hz
    t = np.arange(n) * dt
    if jitter > 0:
        t = t + np.clip(r_time.normal(size=n) * jitter, -0.3 * dt, 0.3 * dt)
    q = motion.orientation(t)
    if gyro_model == "average":
        t_prev = t[0] - dt
        q_prev = np.concatenate([motion.orientation(np.array([t_prev])), q[:-1]], axis=0)
        steps = np.diff(np.concatenate([[t_prev], t]))
        rel = quat_mul(quat_conj(q_prev), q)
        # The rotation between samples must stay well below 180 degrees for the interval rate to be unique.
        ang = 2.0 * np.arccos(np.clip(np.abs(rel[:, 0]), 0.0, 1.0))
        if np.max(ang) > 0.9 * math.pi:
            raise ValueError(f"the motion turns up to {math.degrees(np.max(ang)):.0f} degrees between samples at "
                             f"{rate_hz:g} Hz: raise the rate (the interval rate is ambiguous near 180 degrees)")
        w_true = quat_log(rel) / steps[:, None]
    else:
        w_true = motion.body_rate(t)
    stage(1)
    qc = quat_conj(q)
    f_true = quat_rotate(qc, motion.acc_world(t) + G_UP)
    b_world = np.asarray(earth_field, dtype=float)
    if b_world.shape != (3,) or not np.isfinite(b_world).all():
        raise ValueError(f"earth field must be 3 finite numbers (µT), got {earth_field!r}")
    m_true = quat_rotate(qc, b_world + motion.mag_world_added(t))

    tri = {"gyro": realize_triad("gyro", p.get("gyro", {}), r_gyro, rate_hz),
           "accel": realize_triad("accel", p.get("accel", {}), r_acc, rate_hz)}
    gyr = tri["gyro"].apply(w_true, r_gyro, dt)
    stage(2)
    acc = tri["accel"].apply(f_true, r_acc, dt)
    stage(3)
    fresh = np.ones(n, dtype=bool)
    if mrate is not None:
        # A new magnetometer value at sample k when a magnetometer period boundary falls in (t_{k-1}, t_k]
        # (on the nominal clock): the field at t_k; in between the columns are empty.
        tick = np.floor(np.arange(n) * dt * mrate + 1e-9)
        fresh[1:] = np.diff(tick) > 0
    tri["mag"] = realize_triad("mag", p.get("mag", {}), r_mag, rate_hz if mrate is None else mrate)
    mag = np.full((n, 3), np.nan)
    # Noise and bias walk per magnetometer sample, at the magnetometer's own period.
    mag[fresh] = tri["mag"].apply(m_true[fresh], r_mag, dt if mrate is None else 1.0 / mrate)
    stage(4)

    keep = np.ones(n, dtype=bool)
    if drop > 0:
        keep[1:] = r_drop.random(n - 1) >= drop
    sensor_json = {k: v.to_json() for k, v in tri.items()}
    meta = {
        "source": (f"imusim generate {name} preset {part}{' noise_free' if noise_free else ''} rate {rate_hz:g} Hz "
                   f"duration {duration_s:g} s seed {int(seed)} gyro_model {gyro_model}"),
        "rate_hz": f"{rate_hz:.9g}",
        "scenario": motion.description,
        "gyro_model": gyro_model,
        "earth_field_uT": ",".join(f"{v:g}" for v in b_world),
        "mag_rate_hz": f"{(mrate or rate_hz):g}",
        "jitter_s": f"{jitter:g}",
        "drop_prob": f"{drop:g}",
        "dropped": str(int(n - keep.sum())),
        "sensor": json.dumps(sensor_json, separators=(",", ":")),
    }
    if motion.mag_dist is not None:
        meta["mag_disturbance_s"] = f"{motion.mag_dist.t_on:g},{motion.mag_dist.t_off:g}"
    return Trace(t=t[keep], gyr=gyr[keep], acc=acc[keep], mag=mag[keep], quat=q[keep],
                 moving=np.ones(int(keep.sum()), dtype=bool), meta=meta)
