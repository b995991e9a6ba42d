# SPDX-License-Identifier: MIT
"""``orient convert LOG -o OUT``: an orient log (or ``orientd --replay`` output) as MCAP or a ROS 2 bag.

This module holds what every bridge shares (docs/BRIDGES.md): reading a log into rows, and the one mapping from a
row to messages -- the orientation as a transform, an IMU message in ``sensor_msgs/msg/Imu`` layout with its
covariance from the std columns, the magnetic field in tesla, and the estimator state. ``orient.mcapio`` writes
them to MCAP (JSON), ``orient.ros2bag`` to a ROS 2 bag (CDR), ``orient.mqtt`` publishes the rows as JSON.

Frames (REP-103): the world frame is ENU (x east, y north, z up; CONVENTIONS.md), called ``world`` by default; the
body frame is the sensor's axes after the device's mounting correction, called ``imu_link`` by default. The
quaternion rotates body vectors into the world, so it is the transform world <- imu_link (parent ``world``, child
``imu_link``), the same as ROS's ``orientation`` field of an IMU message whose ``frame_id`` is the body.

Covariances (REP-145 and the comments of sensor_msgs/msg/Imu): the orientation covariance is diagonal in the world
frame, ``diag(std_incl^2 / 2, std_incl^2 / 2, std_heading^2)`` (rad^2, about x, y, z): ``std_incl`` is the RMS of
the tilt error's magnitude, both horizontal axes together (``orient_ahrs_uncertainty``), so each axis has half.
A row without an orientation (or without a gyro / accelerometer sample) gets -1 in element 0 of that covariance
("not provided"); a row with an orientation but no std columns gets all zeros ("covariance unknown"), as do the
angular velocity and linear acceleration, which the log does not qualify with a noise figure.

Time stamps are the log's ``t`` (the device clock, s; ``orientd --replay`` writes the trace's own time), as
seconds and nanoseconds; ``host_time`` (the host's receive time, s since the epoch) travels in the estimate message.
"""
from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from orient.evalfiles import EstimateError, read_estimate

FORMATS = ("mcap", "ros2")
WORLD_FRAME = "world"
BODY_FRAME = "imu_link"
MICROTESLA = 1e-6  # T per uT: the log is in uT (CONVENTIONS.md), ROS and the MCAP message in tesla

# Estimator flags (firmware/core/include/orient/ahrs.h, ORIENT_AHRS_*), by bit.
FLAG_NAMES = ("initialized", "rest", "acc_rejected", "mag_rejected", "mag_used", "gap", "bad_input")
MODE_NAMES = {0: "gyro", 1: "6d", 2: "9d"}

# Row keys (the orient log's column names, orient.log.COLUMNS) and the names orientd --replay uses for them.
ALIASES = {"bx": "bias_gx", "by": "bias_gy", "bz": "bias_gz", "incl_std": "std_incl", "heading_std": "std_heading"}
ROW_KEYS = ("t", "host_time", "seq", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw", "bias_gx", "bias_gy", "bias_gz",
            "std_incl", "std_heading", "flags", "mode", "gx", "gy", "gz", "ax", "ay", "az", "mx", "my", "mz")

EXTRA_KEYS = ("device_t", "host_mono", "segment", "invalid")  # kept where the log has them


class ConvertError(ValueError):
    """A log that cannot be converted, or a bad output; the message names the file (and line) and the problem."""


@dataclass
class Log:
    """A log's columns by row key (NaN where empty; missing columns all NaN), its ``#`` metadata and file lines."""

    path: str
    cols: Dict[str, np.ndarray]
    meta: Dict[str, str]
    first_line: int  # file line of row 0

    def __len__(self) -> int:
        return int(self.cols["t"].shape[0])

    def row(self, i: int) -> Dict[str, float]:
        return {k: float(v[i]) for k, v in self.cols.items()}

    def rows(self):
        keys = list(self.cols)
        arrays = [self.cols[k].tolist() for k in keys]
        for values in zip(*arrays):
            yield dict(zip(keys, values))


def read_log(path: str) -> Log:
    """Read an orient log CSV or orientd --replay output (columns by name, see orient.log) for the bridges."""
    try:
        est = read_estimate(path)
    except EstimateError as e:
        raise ConvertError(str(e)) from None
    meta: Dict[str, str] = {}
    header_line = 1
    with open(path, "r", encoding="utf-8-sig", newline="") as f:
        for k, line in enumerate(f, start=1):
            if line.startswith("#"):
                key, sep, value = line[1:].partition(":")
                if sep:
                    meta.setdefault(key.strip(), value.strip())
                continue
            if line.strip():
                header_line = k
                break
    n = len(est.t)
    cols: Dict[str, np.ndarray] = {}
    for name, a in est.columns.items():
        cols.setdefault(ALIASES.get(name, name), a)
    out = {k: (cols[k] if k in cols else np.full(n, math.nan)) for k in ROW_KEYS}
    out.update({k: cols[k] for k in EXTRA_KEYS if k in cols})
    log = Log(os.fspath(path), out, meta, header_line + 1)
    _check(log)
    return log


def _check(log: Log) -> None:
    c = log.cols
    q = np.stack([c["qw"], c["qx"], c["qy"], c["qz"]], axis=1)
    have = ~np.isnan(q).any(axis=1)
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(have & ~(np.abs(norm - 1.0) <= 1e-3))
    if bad.size:
        k = int(bad[0])
        raise ConvertError(f"{log.path}:{log.first_line + k}: quaternion norm {norm[k]:.6g} is not 1: not a rotation")
    neg = np.flatnonzero(c["t"] < 0)
    if neg.size:
        k = int(neg[0])
        raise ConvertError(f"{log.path}:{log.first_line + k}: t = {c['t'][k]:.9g} s is negative; MCAP and ROS time "
                           "stamps start at 0")
    for group in (("gx", "gy", "gz"), ("ax", "ay", "az"), ("mx", "my", "mz"), ("std_incl", "std_heading")):
        v = np.stack([c[k] for k in group], axis=1)
        nan = np.isnan(v)
        part = np.flatnonzero(nan.any(axis=1) & ~nan.all(axis=1))
        if part.size:
            k = int(part[0])
            raise ConvertError(f"{log.path}:{log.first_line + k}: columns {','.join(group)} are partly empty")
        inf = np.flatnonzero(np.isinf(v).any(axis=1))
        if inf.size:
            raise ConvertError(f"{log.path}:{log.first_line + int(inf[0])}: columns {','.join(group)}: infinite value")


# ----------------------------------------------------------------------------------------------------------------
# One mapping from a row to messages (plain dicts, JSON-ready), shared by MCAP, ROS 2 and MQTT.

def _has(r: Dict[str, float], *keys: str) -> bool:
    return all(k in r and r[k] is not None and not math.isnan(r[k]) for k in keys)


def stamp(t: float) -> Dict[str, int]:
    """Seconds as ``{"sec", "nsec"}`` (rounded to the nanosecond, t >= 0)."""
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def time_ns(t: float) -> int:
    return int(round(t * 1e9))


def has_orientation(r: Dict[str, float]) -> bool:
    return _has(r, "qw", "qx", "qy", "qz")


def has_sample(r: Dict[str, float]) -> bool:
    return _has(r, "gx", "gy", "gz") or _has(r, "ax", "ay", "az") or _has(r, "mx", "my", "mz")


def _vec(r, keys) -> Dict[str, float]:
    return {"x": r[keys[0]], "y": r[keys[1]], "z": r[keys[2]]}


def orientation_covariance(r: Dict[str, float]) -> List[float]:
    if not has_orientation(r):
        return [-1.0] + [0.0] * 8
    if not _has(r, "std_incl", "std_heading"):
        return [0.0] * 9
    # std_incl is the RMS of the tilt error's magnitude (both horizontal axes together): half its square per axis
    si2, sh2 = r["std_incl"] ** 2 / 2, r["std_heading"] ** 2
    return [si2, 0.0, 0.0, 0.0, si2, 0.0, 0.0, 0.0, sh2]


def imu_message(r: Dict[str, float], frame_id: str = BODY_FRAME) -> Dict:
    """The row in sensor_msgs/msg/Imu layout (quaternion x,y,z,w as ROS orders its fields)."""
    q = {"x": r["qx"], "y": r["qy"], "z": r["qz"], "w": r["qw"]} if has_orientation(r) else \
        {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
    gyr = _has(r, "gx", "gy", "gz")
    acc = _has(r, "ax", "ay", "az")
    zero = {"x": 0.0, "y": 0.0, "z": 0.0}
    return {
        "header": {"stamp": stamp(r["t"]), "frame_id": frame_id},
        "orientation": q,
        "orientation_covariance": orientation_covariance(r),
        "angular_velocity": _vec(r, ("gx", "gy", "gz")) if gyr else zero,
        "angular_velocity_covariance": [0.0] * 9 if gyr else [-1.0] + [0.0] * 8,
        "linear_acceleration": _vec(r, ("ax", "ay", "az")) if acc else zero,
        "linear_acceleration_covariance": [0.0] * 9 if acc else [-1.0] + [0.0] * 8,
    }


def mag_message(r: Dict[str, float], frame_id: str = BODY_FRAME) -> Optional[Dict]:
    """The row's magnetometer sample in sensor_msgs/msg/MagneticField layout, in tesla; None without one."""
    if not _has(r, "mx", "my", "mz"):
        return None
    return {"header": {"stamp": stamp(r["t"]), "frame_id": frame_id},
            "magnetic_field": {"x": r["mx"] * MICROTESLA, "y": r["my"] * MICROTESLA, "z": r["mz"] * MICROTESLA},
            "magnetic_field_covariance": [0.0] * 9}


def transform_message(r: Dict[str, float], world: str = WORLD_FRAME, body: str = BODY_FRAME) -> Optional[Dict]:
    """foxglove.FrameTransform of the row's orientation (world <- body); None without one."""
    if not has_orientation(r):
        return None
    return {"timestamp": stamp(r["t"]), "parent_frame_id": world, "child_frame_id": body,
            "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
            "rotation": {"x": r["qx"], "y": r["qy"], "z": r["qz"], "w": r["qw"]}}


def pose_message(r: Dict[str, float], world: str = WORLD_FRAME) -> Optional[Dict]:
    """foxglove.PoseInFrame: the body's orientation in the world frame (for Foxglove's 3D panel)."""
    if not has_orientation(r):
        return None
    return {"timestamp": stamp(r["t"]), "frame_id": world,
            "pose": {"position": {"x": 0.0, "y": 0.0, "z": 0.0},
                     "orientation": {"x": r["qx"], "y": r["qy"], "z": r["qz"], "w": r["qw"]}}}


def _num(r, k) -> Optional[float]:
    return r[k] if _has(r, k) else None


def flag_names(flags: int) -> List[str]:
    return [name for bit, name in enumerate(FLAG_NAMES) if flags & (1 << bit)]


def estimate_message(r: Dict[str, float]) -> Optional[Dict]:
    """The estimator state of the row: Euler angles, gyro bias, std, flags (with names) and mode; None without it."""
    if not has_orientation(r):
        return None
    flags = int(r["flags"]) if _has(r, "flags") else None
    mode = int(r["mode"]) if _has(r, "mode") else None
    return {
        "timestamp": stamp(r["t"]),
        "t": r["t"],
        "host_time": _num(r, "host_time"),
        "seq": int(r["seq"]) if _has(r, "seq") else None,
        "q": {"w": r["qw"], "x": r["qx"], "y": r["qy"], "z": r["qz"]},
        "roll": _num(r, "roll"), "pitch": _num(r, "pitch"), "yaw": _num(r, "yaw"),
        "bias": _vec(r, ("bias_gx", "bias_gy", "bias_gz")) if _has(r, "bias_gx", "bias_gy", "bias_gz") else None,
        "std_incl": _num(r, "std_incl"), "std_heading": _num(r, "std_heading"),
        "flags": flags, "flag_names": flag_names(flags) if flags is not None else None,
        "mode": mode, "mode_name": MODE_NAMES.get(mode) if mode is not None else None,
        "segment": int(r["segment"]) if _has(r, "segment") else None,
        "device_t": _num(r, "device_t"),
    }


INT_KEYS = ("seq", "flags", "mode", "segment", "invalid")


def row_payload(r: Dict[str, float]) -> Dict:
    """The row as one flat JSON object: every log column by name (orient.log.COLUMNS order), null where empty
    (the MQTT payload)."""
    out: Dict = {"type": "row"}
    for k, v in r.items():
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            out[k] = None
        elif k in INT_KEYS:
            out[k] = int(v)
        else:
            out[k] = float(v)
    return out


def status_payload(host_t: float, s) -> Dict:
    """A STATUS frame (orient.protocol.Status) as JSON: every field by name, plus host receive time."""
    out: Dict = {"type": "status", "t": s.t_us / 1e6, "host_time": host_t, "seq": s.seq}
    for k in ("uptime_ms", "sample_rate_hz", "output_rate_hz", "samples", "dropped_samples", "missed_interrupts",
              "tx_dropped_frames", "cmd_crc_errors", "cmd_rejected", "bus_errors", "est_flags", "mode",
              "streaming"):
        v = getattr(s, k)
        out[k] = v if not isinstance(v, float) or math.isfinite(v) else None  # JSON has no NaN
    out["est_flag_names"] = flag_names(int(s.est_flags))
    out["fw_version"] = ".".join(str(int(v)) for v in s.fw_version)
    return out


def block_rows(block):
    """The rows of an orient.log RowBlock (``columns``, ``values`` N x len(columns), NaN = empty) as row dicts."""
    cols = list(block.columns)
    for values in block.values.tolist():
        yield dict(zip(cols, values))


# ----------------------------------------------------------------------------------------------------------------

def output_format(out: str, fmt: Optional[str]) -> str:
    if fmt:
        return fmt
    if out.lower().endswith(".mcap"):
        return "mcap"
    raise ConvertError(f"cannot tell the format of {out!r} from its name: give --format mcap (an .mcap file) or "
                       "--format ros2 (a bag folder)")


def run_convert(src: str, out: str, fmt: Optional[str] = None, world: str = WORLD_FRAME,
                body: str = BODY_FRAME) -> int:
    try:
        fmt = output_format(out, fmt)
        log = read_log(src)
        if fmt == "mcap":
            from orient.mcapio import write_mcap

            counts = write_mcap(log, out, world, body)
        else:
            from orient.ros2bag import write_bag

            counts = write_bag(log, out, world, body)
    except ConvertError as e:
        print(f"orient convert: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"orient convert: {e.filename or out}: {e.strerror or e}", file=sys.stderr)
        return 1
    what = ", ".join(f"{n} on {topic}" for topic, n in counts.items())
    print(f"orient convert: {len(log)} rows of {src} -> {out} ({fmt}): {what}", file=sys.stderr)
    return 0
