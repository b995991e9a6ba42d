# SPDX-License-Identifier: MIT
"""MCAP output (Foxglove, PlotJuggler): ``orient convert LOG -o out.mcap`` and ``orient log --format mcap``.

Messages are JSON (message encoding ``json``) with JSON-Schema schemas (schema encoding ``jsonschema``); the
message contents are built by orient.convert (one mapping for every bridge). Channels:

    /tf               foxglove.FrameTransform   world <- imu_link, the orientation (Foxglove's well-known schema)
    /orient/pose      foxglove.PoseInFrame      the same orientation as a pose in the world frame
    /orient/imu       orient.Imu                sensor_msgs/msg/Imu layout, covariance from the std columns
    /orient/mag       orient.MagneticField      sensor_msgs/msg/MagneticField layout, tesla (rows with mx..mz)
    /orient/estimate  orient.Estimate           Euler angles, gyro bias, std, flags (and their names), mode
    /orient/status    orient.DeviceStatus       STATUS frames (orient log --format mcap only: a log CSV has none)

Every message's log time and publish time is the row's ``t`` in ns; a metadata record ``orient`` holds the log's
``#`` lines (source, frame). The file is written as ``OUT.part`` and renamed at the end, like orient log does.
"""
from __future__ import annotations

import json
import os
import time
from typing import Dict, Optional

from orient import convert as C

_TIME = {"type": "object", "title": "time", "properties": {
    "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_VEC3 = {"type": "object", "title": "foxglove.Vector3",
         "properties": {k: {"type": "number"} for k in ("x", "y", "z")}}
_QUAT = {"type": "object", "title": "foxglove.Quaternion",
         "properties": {k: {"type": "number"} for k in ("x", "y", "z", "w")}}
_COV = {"type": "array", "items": {"type": "number"}, "minItems": 9, "maxItems": 9,
        "description": "3x3 row-major; element 0 = -1: not provided; all zero: unknown (REP-145)"}
_HEADER = {"type": "object", "properties": {"stamp": _TIME, "frame_id": {"type": "string"}}}
_NUM_OR_NULL = {"type": ["number", "null"]}

SCHEMAS: Dict[str, Dict] = {
    "foxglove.FrameTransform": {
        "title": "foxglove.FrameTransform", "description": "A transform between two reference frames in 3D space",
        "type": "object", "properties": {
            "timestamp": _TIME, "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
            "translation": _VEC3, "rotation": _QUAT}},
    "foxglove.PoseInFrame": {
        "title": "foxglove.PoseInFrame",
        "description": "A timestamped pose for an object or reference frame in 3D space",
        "type": "object", "properties": {
            "timestamp": _TIME, "frame_id": {"type": "string"},
            "pose": {"type": "object", "title": "foxglove.Pose",
                     "properties": {"position": _VEC3, "orientation": _QUAT}}}},
    "orient.Imu": {
        "title": "orient.Imu", "description": "sensor_msgs/msg/Imu layout: orientation body->world ENU, rad/s, m/s^2",
        "type": "object", "properties": {
            "header": _HEADER, "orientation": _QUAT, "orientation_covariance": _COV, "angular_velocity": _VEC3,
            "angular_velocity_covariance": _COV, "linear_acceleration": _VEC3,
            "linear_acceleration_covariance": _COV}},
    "orient.MagneticField": {
        "title": "orient.MagneticField", "description": "sensor_msgs/msg/MagneticField layout, tesla, body frame",
        "type": "object", "properties": {"header": _HEADER, "magnetic_field": _VEC3,
                                         "magnetic_field_covariance": _COV}},
    "orient.Estimate": {
        "title": "orient.Estimate", "description": "Orient estimator state of one log row (orient.log columns)",
        "type": "object", "properties": {
            "timestamp": _TIME, "t": {"type": "number"}, "host_time": _NUM_OR_NULL,
            "seq": {"type": ["integer", "null"]},
            "q": {"type": "object", "properties": {k: {"type": "number"} for k in ("w", "x", "y", "z")}},
            "roll": _NUM_OR_NULL, "pitch": _NUM_OR_NULL, "yaw": _NUM_OR_NULL,
            "bias": {"type": ["object", "null"], "properties": {k: {"type": "number"} for k in ("x", "y", "z")}},
            "std_incl": _NUM_OR_NULL, "std_heading": _NUM_OR_NULL,
            "flags": {"type": ["integer", "null"]}, "flag_names": {"type": ["array", "null"],
                                                                   "items": {"type": "string"}},
            "mode": {"type": ["integer", "null"]}, "mode_name": {"type": ["string", "null"]},
            "segment": {"type": ["integer", "null"]}, "device_t": _NUM_OR_NULL}},
    "orient.DeviceStatus": {
        "title": "orient.DeviceStatus", "description": "An Orient STATUS frame (docs/PROTOCOL.md)",
        "type": "object", "properties": {
            "timestamp": _TIME, "t": {"type": "number"}, "host_time": {"type": "number"},
            **{k: {"type": "number"} for k in ("uptime_ms", "sample_rate_hz", "output_rate_hz", "samples",
                                               "dropped_samples", "missed_interrupts", "tx_dropped_frames",
                                               "cmd_crc_errors", "cmd_rejected", "bus_errors", "est_flags",
                                               "mode", "streaming")},
            "est_flag_names": {"type": "array", "items": {"type": "string"}}, "fw_version": {"type": "string"}}},
}

TOPICS = {"/tf": "foxglove.FrameTransform", "/orient/pose": "foxglove.PoseInFrame", "/orient/imu": "orient.Imu",
          "/orient/mag": "orient.MagneticField", "/orient/estimate": "orient.Estimate",
          "/orient/status": "orient.DeviceStatus"}


def _mcap():
    try:
        from mcap.writer import Writer
    except ImportError:
        raise C.ConvertError("MCAP output needs the 'mcap' package: pip install mcap "
                             "(or pip install 'orient-imu[bridges]')") from None
    return Writer


class McapSink:
    """Rows (orient.convert row dicts) and STATUS frames into an MCAP file written as ``path.part``."""

    def __init__(self, path: str, world: str = C.WORLD_FRAME, body: str = C.BODY_FRAME,
                 meta: Optional[Dict[str, str]] = None, chunk_size: int = 1 << 20, exclusive: bool = False):
        Writer = _mcap()
        self.path = path
        self.part = path + ".part"
        self.world, self.body = world, body
        self.f = open(self.part, "xb" if exclusive else "wb")
        self.w = Writer(self.f, chunk_size=chunk_size)
        self.w.start(profile="", library="orient")
        self.schema_ids: Dict[str, int] = {}
        self.channel_ids: Dict[str, int] = {}
        self.counts: Dict[str, int] = {t: 0 for t in TOPICS}
        if meta:
            self.w.add_metadata("orient", {str(k): str(v) for k, v in meta.items()})

    def _channel(self, topic: str) -> int:
        cid = self.channel_ids.get(topic)
        if cid is None:
            name = TOPICS[topic]
            sid = self.schema_ids.get(name)
            if sid is None:
                sid = self.w.register_schema(name=name, encoding="jsonschema",
                                             data=json.dumps(SCHEMAS[name]).encode())
                self.schema_ids[name] = sid
            cid = self.w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
            self.channel_ids[topic] = cid
        return cid

    def _put(self, topic: str, t_ns: int, msg: Optional[Dict]) -> None:
        if msg is None:
            return
        n = self.counts[topic]
        self.w.add_message(self._channel(topic), log_time=t_ns, publish_time=t_ns, sequence=n,
                           data=json.dumps(msg, allow_nan=False, separators=(",", ":")).encode())
        self.counts[topic] = n + 1

    def row(self, r: Dict[str, float]) -> None:
        t_ns = C.time_ns(r["t"])
        self._put("/tf", t_ns, C.transform_message(r, self.world, self.body))
        self._put("/orient/pose", t_ns, C.pose_message(r, self.world))
        if C.has_orientation(r) or C._has(r, "gx", "gy", "gz") or C._has(r, "ax", "ay", "az"):
            self._put("/orient/imu", t_ns, C.imu_message(r, self.body))
        self._put("/orient/mag", t_ns, C.mag_message(r, self.body))
        self._put("/orient/estimate", t_ns, C.estimate_message(r))

    def status(self, host_t: float, s) -> None:
        msg = C.status_payload(host_t, s)
        msg.pop("type")
        msg.pop("seq")
        msg["timestamp"] = C.stamp(msg["t"])
        self._put("/orient/status", C.time_ns(msg["t"]), msg)

    def finish(self) -> None:
        self.w.finish()
        self.f.flush()
        self.f.close()
        os.replace(self.part, self.path)

    def abandon(self) -> None:
        try:
            self.f.close()
        finally:
            if os.path.exists(self.part):
                os.unlink(self.part)


def write_mcap(log: "C.Log", path: str, world: str = C.WORLD_FRAME, body: str = C.BODY_FRAME) -> Dict[str, int]:
    """Write every row of ``log`` to ``path``; returns the message count per topic (topics with messages)."""
    meta = dict(log.meta)
    meta["converted_from"] = log.path
    sink = McapSink(path, world, body, meta)
    try:
        for r in log.rows():
            sink.row(r)
        sink.finish()
    except BaseException:
        sink.abandon()
        raise
    return {t: n for t, n in sink.counts.items() if n}


class McapLogWriter:
    """``orient log --format mcap``: in place of orient.log.LogWriter (``write(block)``, ``flush``, ``close``,
    ``rows``, ``rows_on_disk``, ``error``, ``final_path``, ``last_flush``), and STATUS frames too (``status``).
    The same output rules: FILE must not exist (unless ``force``), ``FILE.part`` is created new; chunks of 64 KiB
    reach the disk as they fill; ``close`` writes the summary and renames ``FILE.part`` to ``FILE``."""

    def __init__(self, path: str, source: str, force: bool = False, world: str = C.WORLD_FRAME,
                 body: str = C.BODY_FRAME):
        from orient.log import OutputError, check_output

        check_output(path, force)
        part = path + ".part"
        if os.path.lexists(part):
            if not force:
                raise OutputError(f"{part} exists (a log that was cut short, or one running now); remove it, or "
                                  "give --force to replace it")
            os.unlink(part)
        now = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        self.sink = McapSink(path, world, body, {"source": f"orient log of {source} started {now}", "frame": "ENU",
                                                 "quaternion": "the device's own estimate, not ground truth"},
                             chunk_size=1 << 16, exclusive=True)
        self.path = path
        self.final_path = path
        self.part = self.sink.part
        self.rows = 0
        self.rows_on_disk = 0
        self.error: Optional[str] = None
        self.last_flush = time.monotonic()

    def _failed(self, what: str, e: OSError) -> None:
        self.error = self.error or f"{what} {self.part} failed: {e.strerror or e}; the log stops here"

    def write(self, block) -> None:
        if self.error:
            return
        try:
            for r in C.block_rows(block):
                self.sink.row(r)
                self.rows += 1
        except OSError as e:
            self._failed("writing", e)

    def status(self, host_t: float, s) -> None:
        if not self.error:
            try:
                self.sink.status(host_t, s)
            except OSError as e:
                self._failed("writing", e)

    def flush(self) -> None:
        self.last_flush = time.monotonic()
        try:
            self.sink.f.flush()
        except OSError as e:
            self._failed("writing", e)

    def close(self) -> None:
        try:
            self.sink.finish()
            self.rows_on_disk = self.rows
        except OSError as e:
            self.final_path = self.part
            self._failed("finishing", e)
