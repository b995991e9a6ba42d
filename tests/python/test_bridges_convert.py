# SPDX-License-Identifier: MIT
"""``orient convert``: a log recorded by ``orient log`` from a device stream, written as MCAP and as a ROS 2 bag,
read back with the ``mcap`` reader and ``rosbags``' reader; every row must arrive with its values."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from orient import protocol as P
from orient.cli import main
from orient.evalfiles import read_estimate
from orient.rotation import quat_from_rpy

N = 240


def _stream(n=N, dt_us=5000, t0_us=2_000_000):
    """SAMPLE + ORIENTATION per instant, magnetometer every 3rd, no samples on every 7th instant (orientation only),
    a STATUS now and then."""
    enc = P.Encoder(0)
    out = bytearray()
    for i in range(n):
        t = t0_us + i * dt_us
        q = quat_from_rpy(np.array([0.3 * np.sin(i / 40), -0.2, 0.02 * i - 2.0]))
        if i % 7:
            out += enc.sample(t, (0.01 * i, 0.02, -0.03), (0.1, 0.2 + 1e-3 * i, 9.81),
                              (20.0, 1.0 + 0.1 * i, -40.0) if i % 3 == 0 else None)
        out += enc.orientation(t, q, bias=(1e-3, -2e-3, 3e-4), std=(0.01 + 1e-4 * i, 0.1), flags=0x11 | (i % 2) << 1)
        if i % 100 == 0:
            out += enc.status(t, uptime_ms=t // 1000)
    return bytes(out)


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("conv")
    cap = d / "cap.bin"
    cap.write_bytes(_stream())
    out = d / "log.csv"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 0
    return out


def _cols(path):
    est = read_estimate(str(path))
    assert len(est.t) == N
    return est.columns


def test_mcap_every_row_arrives(log_csv, tmp_path, capsys):
    reader_mod = pytest.importorskip("mcap.reader", reason="the 'mcap' package is not installed (pip install mcap)")
    c = _cols(log_csv)
    out = tmp_path / "out.mcap"
    assert main(["convert", str(log_csv), "-o", str(out)]) == 0  # format from the suffix
    assert not (tmp_path / "out.mcap.part").exists()
    assert "240 rows" in capsys.readouterr().err
    by_topic = {}
    with open(out, "rb") as f:
        r = reader_mod.make_reader(f)
        summary = r.get_summary()
        schemas = {s.id: s for s in summary.schemas.values()}
        for schema, channel, message in r.iter_messages(log_time_order=False):
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            json.loads(schema.data)
            by_topic.setdefault(channel.topic, []).append((message.log_time, schema.name, json.loads(message.data)))
        meta = list(r.iter_metadata())
    assert {s.name for s in schemas.values()} >= {"foxglove.FrameTransform", "orient.Imu"}
    assert meta and meta[0].name == "orient" and "orient log of" in meta[0].metadata["source"]
    t_ns = np.round(c["t"] * 1e9).astype(np.int64)
    tf = by_topic["/tf"]
    assert len(tf) == N and [m[1] for m in tf] == ["foxglove.FrameTransform"] * N
    assert [m[0] for m in tf] == t_ns.tolist()
    rot = np.array([[m[2]["rotation"][k] for k in "wxyz"] for m in tf])
    q = np.stack([c[k] for k in ("qw", "qx", "qy", "qz")], axis=1)
    assert np.array_equal(rot, q)
    assert all(m[2]["parent_frame_id"] == "world" and m[2]["child_frame_id"] == "imu_link" for m in tf)
    assert all(m[2]["timestamp"]["sec"] * 10**9 + m[2]["timestamp"]["nsec"] == t for m, t in zip(tf, t_ns))
    pose = by_topic["/orient/pose"]
    assert len(pose) == N and np.array_equal(
        np.array([[m[2]["pose"]["orientation"][k] for k in "wxyz"] for m in pose]), q)

    imu = by_topic["/orient/imu"]
    assert len(imu) == N
    for i, (_, _, m) in enumerate(imu):
        si, sh = c["std_incl"][i], c["std_heading"][i]
        assert m["orientation_covariance"] == [si * si / 2, 0, 0, 0, si * si / 2, 0, 0, 0, sh * sh]
        assert m["header"]["frame_id"] == "imu_link"
        if i % 7:
            assert [m["angular_velocity"][k] for k in "xyz"] == [c["gx"][i], c["gy"][i], c["gz"][i]]
            assert [m["linear_acceleration"][k] for k in "xyz"] == [c["ax"][i], c["ay"][i], c["az"][i]]
            assert m["angular_velocity_covariance"] == [0.0] * 9
        else:  # no SAMPLE at this instant: not provided (REP-145)
            assert m["angular_velocity_covariance"][0] == -1 and m["linear_acceleration_covariance"][0] == -1
    mag_rows = [i for i in range(N) if i % 7 and i % 3 == 0]
    mag = by_topic["/orient/mag"]
    assert len(mag) == len(mag_rows)
    for i, (lt, _, m) in zip(mag_rows, mag):
        assert lt == t_ns[i]
        assert np.allclose([m["magnetic_field"][k] for k in "xyz"],
                           [c["mx"][i] * 1e-6, c["my"][i] * 1e-6, c["mz"][i] * 1e-6], rtol=1e-15)
    est = by_topic["/orient/estimate"]
    assert len(est) == N
    for i, (_, _, m) in enumerate(est):
        assert m["flags"] == int(c["flags"][i]) and m["mode"] == int(c["mode"][i]) and m["seq"] == int(c["seq"][i])
        assert ("rest" in m["flag_names"]) == bool(i % 2) and "mag_used" in m["flag_names"]
        assert m["yaw"] == c["yaw"][i] and m["bias"]["y"] == c["bias_gy"][i] and m["host_time"] == c["host_time"][i]
    assert "/orient/status" not in by_topic  # a log CSV holds no STATUS frames


def test_ros2_bag_reads_back(log_csv, tmp_path):
    pytest.importorskip("rosbags", reason="the 'rosbags' package is not installed (pip install rosbags)")
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    c = _cols(log_csv)
    bag = tmp_path / "bag"
    assert main(["convert", str(log_csv), "-o", str(bag), "--format", "ros2"]) == 0
    assert not (tmp_path / "bag.part").exists()
    ts = get_typestore(Stores.ROS2_HUMBLE)
    got = {}
    with Reader(bag) as r:
        for conn, t, raw in r.messages():
            got.setdefault(conn.topic, []).append((conn.msgtype, t, ts.deserialize_cdr(raw, conn.msgtype)))
    imu = got["/imu/data"]
    assert len(imu) == N and {m[0] for m in imu} == {"sensor_msgs/msg/Imu"}
    t_ns = np.round(c["t"] * 1e9).astype(np.int64)
    for i, (_, t, m) in enumerate(imu):
        assert t == t_ns[i] and m.header.stamp.sec * 10**9 + m.header.stamp.nanosec == t_ns[i]
        assert m.header.frame_id == "imu_link"
        assert [m.orientation.w, m.orientation.x, m.orientation.y, m.orientation.z] == \
            [c["qw"][i], c["qx"][i], c["qy"][i], c["qz"][i]]
        si, sh = c["std_incl"][i], c["std_heading"][i]
        assert np.array_equal(m.orientation_covariance, [si * si / 2, 0, 0, 0, si * si / 2, 0, 0, 0, sh * sh])
        if i % 7:
            assert [m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z] == \
                [c["gx"][i], c["gy"][i], c["gz"][i]]
            assert [m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z] == \
                [c["ax"][i], c["ay"][i], c["az"][i]]
        else:
            assert m.angular_velocity_covariance[0] == -1 and m.linear_acceleration_covariance[0] == -1
    mag_rows = [i for i in range(N) if i % 7 and i % 3 == 0]
    mag = got["/imu/mag"]
    assert len(mag) == len(mag_rows) and {m[0] for m in mag} == {"sensor_msgs/msg/MagneticField"}
    for i, (_, t, m) in zip(mag_rows, mag):
        assert t == t_ns[i]
        assert math.isclose(m.magnetic_field.y, c["my"][i] * 1e-6, rel_tol=1e-15)  # tesla
        assert 1e-6 < abs(m.magnetic_field.z) < 1e-4
    tf = got["/tf"]
    assert len(tf) == N
    tr = tf[5][2].transforms[0]
    assert tr.header.frame_id == "world" and tr.child_frame_id == "imu_link" and tr.transform.rotation.w == c["qw"][5]


def test_replay_output_converts(tmp_path):
    """orientd --replay output (bx.., incl_std, heading_std) is a log too; rows without std get zero covariance."""
    pytest.importorskip("mcap.reader", reason="the 'mcap' package is not installed")
    from mcap.reader import make_reader

    src = tmp_path / "replay.csv"
    src.write_text("t,qw,qx,qy,qz,bx,by,bz,incl_std,heading_std,flags\n"
                   "0.01,1,0,0,0,0,0,0,0.02,0.3,1\n0.02,0.7071067811865476,0.7071067811865476,0,0,0,0,0,,,1\n")
    out = tmp_path / "r.mcap"
    assert main(["convert", str(src), "-o", str(out), "--format", "mcap"]) == 0
    with open(out, "rb") as f:
        msgs = [(ch.topic, json.loads(m.data)) for _, ch, m in make_reader(f).iter_messages()]
    imu = [m for topic, m in msgs if topic == "/orient/imu"]
    assert len(imu) == 2 and math.isclose(imu[0]["orientation_covariance"][8], 0.09)
    assert imu[1]["orientation_covariance"] == [0.0] * 9 and imu[1]["angular_velocity_covariance"][0] == -1
    assert not [m for topic, m in msgs if topic == "/orient/mag"]


@pytest.mark.parametrize("text, where", [
    ("t,qw,qx,qy,qz\n0.1,1,0,0,0\n0.2,2,0,0,0\n", "log.csv:3: quaternion norm 2"),
    ("t,qw,qx,qy,qz,gx,gy,gz\n0.1,1,0,0,0,1,,2\n", "log.csv:2: columns gx,gy,gz are partly empty"),
    ("t,qw,qx,qy,qz\n0.1,1,0,0,0\n0.1,1,0,0,0\n", "log.csv:3: t does not increase"),
    ("t,qw,qx,qy,qz\n-0.1,1,0,0,0\n", "log.csv:2: t = -0.1 s is negative"),
    ("gx,gy\n1,2\n", "header lacks column(s) t, qw"),
])
def test_bad_log_is_a_clear_error(tmp_path, capsys, text, where):
    src = tmp_path / "log.csv"
    src.write_text(text)
    assert main(["convert", str(src), "-o", str(tmp_path / "o.mcap")]) == 1
    err = capsys.readouterr().err
    assert where in err and "Traceback" not in err
    assert not (tmp_path / "o.mcap").exists() and not (tmp_path / "o.mcap.part").exists()


def test_output_format_needed(tmp_path, capsys):
    src = tmp_path / "log.csv"
    src.write_text("t,qw,qx,qy,qz\n0.1,1,0,0,0\n")
    assert main(["convert", str(src), "-o", str(tmp_path / "out.bin")]) == 1
    assert "--format" in capsys.readouterr().err
    bag = tmp_path / "bag"
    bag.mkdir()
    if pytest.importorskip("rosbags"):
        assert main(["convert", str(src), "-o", str(bag), "--format", "ros2"]) == 1
        assert "exists" in capsys.readouterr().err


def test_log_format_mcap_live(log_csv, tmp_path, capsys):
    """orient log straight to MCAP: the same rows as the CSV log of the same stream, plus the STATUS frames."""
    pytest.importorskip("mcap.reader", reason="the 'mcap' package is not installed")
    from mcap.reader import make_reader

    cap = tmp_path / "cap.bin"
    cap.write_bytes(_stream())
    out = tmp_path / "live.mcap"
    assert main(["log", "-i", str(cap), "-o", str(out), "-q"]) == 0  # format from the suffix
    assert not (tmp_path / "live.mcap.part").exists()
    assert "240 rows in" in capsys.readouterr().err
    assert main(["log", "-i", str(cap), "-o", str(out), "-q", "--format", "mcap"]) == 1  # exists: refused
    c = _cols(log_csv)
    by_topic = {}
    with open(out, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages():
            by_topic.setdefault(ch.topic, []).append(json.loads(m.data))
    assert len(by_topic["/tf"]) == N and len(by_topic["/orient/estimate"]) == N
    q = np.stack([c[k] for k in ("qw", "qx", "qy", "qz")], axis=1)
    # the live file has the frames' float32 values exactly, the CSV 9 significant digits of them
    assert np.allclose([[m["rotation"][k] for k in "wxyz"] for m in by_topic["/tf"]], q, rtol=1e-8, atol=1e-9)
    assert [m["seq"] for m in by_topic["/orient/estimate"]] == [int(s) for s in c["seq"]]
    assert [m["segment"] for m in by_topic["/orient/estimate"]] == [0] * N
    status = by_topic["/orient/status"]
    assert [s["uptime_ms"] for s in status] == [2000, 2500, 3000]
    assert all(s["timestamp"]["sec"] * 1000 + s["timestamp"]["nsec"] // 10**6 == s["uptime_ms"] for s in status)
