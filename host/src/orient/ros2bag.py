# SPDX-License-Identifier: MIT
"""ROS 2 bag output: ``orient convert LOG -o BAG_DIR --format ros2``, written with ``rosbags`` (no ROS install).

Topics (message contents from orient.convert, the mapping every bridge shares):

    /imu/data  sensor_msgs/msg/Imu            orientation (world ENU <- imu_link), its covariance from the std
                                              columns, angular velocity (rad/s), linear acceleration (m/s^2)
    /imu/mag   sensor_msgs/msg/MagneticField  tesla (the log's uT x 1e-6), rows with a magnetometer sample
    /tf        tf2_msgs/msg/TFMessage         world -> imu_link, rows with an orientation

``frame_id`` is ``imu_link`` (the sensor's body axes) and the world is ENU (REP-103); the topic names follow
the imu_tools convention. The bag is ROS 2 Humble's message definitions in the sqlite3 storage (bag version 8),
written under BAG_DIR.part/ and moved to BAG_DIR at the end; BAG_DIR must not exist yet.
"""
from __future__ import annotations

import os
import shutil
from typing import Dict

from orient import convert as C

IMU_TOPIC = "/imu/data"
MAG_TOPIC = "/imu/mag"
TF_TOPIC = "/tf"


def _rosbags():
    try:
        from rosbags.rosbag2 import Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise C.ConvertError("ROS 2 bag output needs the 'rosbags' package: pip install rosbags (or "
                             "'orient-imu[bridges]')") from None
    return Writer, get_typestore(Stores.ROS2_HUMBLE)


def write_bag(log: "C.Log", path: str, world: str = C.WORLD_FRAME, body: str = C.BODY_FRAME) -> Dict[str, int]:
    Writer, ts = _rosbags()
    path = os.fspath(path).rstrip("/") or path
    if os.path.exists(path):
        raise C.ConvertError(f"{path} exists; a ROS 2 bag is a new folder (remove it or choose another name)")
    # Written as BAG_DIR.part/NAME (so that the storage file keeps the bag's own name), moved to BAG_DIR at the end.
    tmp = path + ".part"
    if os.path.exists(tmp):
        shutil.rmtree(tmp)
    os.makedirs(tmp)
    part = os.path.join(tmp, os.path.basename(path) or "bag")
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    Vector3, Quaternion = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    Imu, MagneticField = T["sensor_msgs/msg/Imu"], T["sensor_msgs/msg/MagneticField"]
    Transform, TransformStamped = T["geometry_msgs/msg/Transform"], T["geometry_msgs/msg/TransformStamped"]
    TFMessage = T["tf2_msgs/msg/TFMessage"]
    import numpy as np

    def header(h):
        return Header(stamp=Time(sec=h["stamp"]["sec"], nanosec=h["stamp"]["nsec"]), frame_id=h["frame_id"])

    def v3(d):
        return Vector3(x=d["x"], y=d["y"], z=d["z"])

    def quat(d):
        return Quaternion(x=d["x"], y=d["y"], z=d["z"], w=d["w"])

    def cov(c):
        return np.array(c, dtype=np.float64)

    counts = {IMU_TOPIC: 0, MAG_TOPIC: 0, TF_TOPIC: 0}
    try:
        with Writer(part, version=8) as w:
            conns = {IMU_TOPIC: w.add_connection(IMU_TOPIC, Imu.__msgtype__, typestore=ts),
                     MAG_TOPIC: w.add_connection(MAG_TOPIC, MagneticField.__msgtype__, typestore=ts),
                     TF_TOPIC: w.add_connection(TF_TOPIC, TFMessage.__msgtype__, typestore=ts)}

            def put(topic, t_ns, msg):
                w.write(conns[topic], t_ns, ts.serialize_cdr(msg, msg.__msgtype__))
                counts[topic] += 1

            for r in log.rows():
                t_ns = C.time_ns(r["t"])
                if C.has_orientation(r) or C._has(r, "gx", "gy", "gz") or C._has(r, "ax", "ay", "az"):
                    m = C.imu_message(r, body)
                    put(IMU_TOPIC, t_ns, Imu(
                        header=header(m["header"]), orientation=quat(m["orientation"]),
                        orientation_covariance=cov(m["orientation_covariance"]),
                        angular_velocity=v3(m["angular_velocity"]),
                        angular_velocity_covariance=cov(m["angular_velocity_covariance"]),
                        linear_acceleration=v3(m["linear_acceleration"]),
                        linear_acceleration_covariance=cov(m["linear_acceleration_covariance"])))
                m = C.mag_message(r, body)
                if m is not None:
                    put(MAG_TOPIC, t_ns, MagneticField(header=header(m["header"]),
                                                       magnetic_field=v3(m["magnetic_field"]),
                                                       magnetic_field_covariance=cov(m["magnetic_field_covariance"])))
                m = C.transform_message(r, world, body)
                if m is not None:
                    h = {"stamp": m["timestamp"], "frame_id": world}
                    put(TF_TOPIC, t_ns, TFMessage(transforms=[TransformStamped(
                        header=header(h), child_frame_id=body,
                        transform=Transform(translation=v3(m["translation"]), rotation=quat(m["rotation"])))]))
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    os.replace(part, path)
    os.rmdir(tmp)
    return {t: n for t, n in counts.items() if n}
