# SPDX-License-Identifier: MIT
"""``imusim import sensorlogger DIR``: small hand-made recordings in the Sensor Logger app's layout (one CSV per
sensor, ``time`` in ns, ``seconds_elapsed``, ``z,y,x`` column order, metadata.csv) merged into one trace."""
from __future__ import annotations

import zipfile

import numpy as np
import pytest

from imusim.cli import main as imusim_main
from imusim.importers import DatasetError, import_file
from orient.trace import read_trace

T0 = 1_698_501_144_401_773_000  # ns since the epoch, as the app writes
N = 60


def _csv(path, times, vals, cols=("z", "y", "x")):
    """A sensor file as the app writes it: time, seconds_elapsed, then z, y, x."""
    lines = ["time,seconds_elapsed," + ",".join(cols)]
    for t, v in zip(times, vals):
        d = dict(zip(("x", "y", "z"), v))
        lines.append(f"{t},{(t - T0) / 1e9!r}," + ",".join(repr(float(d[c])) for c in cols))
    path.write_text("\n".join(lines) + "\n")


def _gyro_times():
    jitter = np.array([0, 300_000, -200_000, 100_000, 0, -400_000]).repeat(10)[:N]
    return T0 + 10_000_000 * np.arange(N, dtype=np.int64) + jitter  # 100 Hz, jittered by up to 0.4 ms


def _gyro(i):
    return (0.01 * i, 0.02, -0.001 * i)


def _recording(d, platform):
    d.mkdir()
    gt = _gyro_times()
    g_times = list(gt)
    g_vals = [_gyro(i) for i in range(N)]
    g_times.insert(11, g_times[10])  # a repeated reading (the app's buffering)
    g_vals.insert(11, g_vals[10])
    _csv(d / "Gyroscope.csv", g_times, g_vals)
    # Accelerometer 3 ms after each gyro sample; magnetometer at 50 Hz, 1 ms before, plus one before the start.
    at = gt + 3_000_000
    user = [(0.05, -0.02 + 0.001 * i, 0.01) for i in range(N)]
    grav = [(0.0, 0.0, 9.80665 if platform == "android" else -9.80665)] * N
    _csv(d / "Accelerometer.csv", at, user)
    _csv(d / "Gravity.csv", at, grav)
    if platform == "android":
        _csv(d / "TotalAcceleration.csv", at, [np.add(u, g) + (0.5, 0, 0) for u, g in zip(user, grav)])
    mt = np.concatenate([[T0 - 50_000_000], gt[::2] - 1_000_000])
    _csv(d / "Magnetometer.csv", mt, [(20.0 + k, 1.0, -40.0) for k in range(len(mt))])
    (d / "Orientation.csv").write_text("time,seconds_elapsed,qz,qy,qx,qw,roll,pitch,yaw\n")
    name = "Android" if platform == "android" else "iOS"
    (d / "metadata.csv").write_text(f"version,device name,recording time,platform\n3,test phone,2023-10-28,{name}\n")
    return gt


def test_android_recording_merged_on_gyro_rows(tmp_path, capsys):
    gt = _recording(tmp_path / "rec", "android")
    out = tmp_path / "trace.csv"
    assert imusim_main(["import", "sensorlogger", str(tmp_path / "rec"), "-o", str(out)]) == 0
    tr = read_trace(out)
    assert len(tr) == N  # the repeated gyro reading is counted, not a row
    assert np.array_equal(tr.t, (gt - gt[0]) / 1e9)
    assert tr.meta["t0_unix_ns"] == str(T0) and tr.meta["platform"] == "android"
    assert np.allclose(tr.gyr, [_gyro(i) for i in range(N)], rtol=1e-8)  # z,y,x columns found by name
    # TotalAcceleration.csv (with gravity) is the accelerometer, not Accelerometer.csv (without gravity)
    assert np.allclose(tr.acc, [(0.55, -0.02 + 0.001 * i, 9.81665) for i in range(N)], rtol=1e-8)
    assert np.allclose(tr.mag[::2], [(21.0 + k, 1.0, -40.0) for k in range(N // 2)])
    assert np.isnan(tr.mag[1::2]).all()  # empty cells between the slower magnetometer's samples
    assert tr.meta["sensorlogger_unplaced"] == "magnetometer 1"  # the one sample before the gyro started
    assert tr.meta["sensorlogger_repeated_timestamps"] == "Gyroscope.csv 1"
    assert "Orientation.csv" in tr.meta["note"] and "TotalAcceleration.csv" in tr.source
    assert f"wrote {N} samples" in capsys.readouterr().err


@pytest.mark.parametrize("standardised", [False, True])
def test_ios_acceleration_sign_and_gravity(tmp_path, standardised):
    d = tmp_path / "ios"
    _recording(d, "ios")
    if standardised:  # with "Standardise Units & Frames" the app writes Android's signs
        at = _gyro_times() + 3_000_000
        _csv(d / "Accelerometer.csv", at, [(-0.05, 0.02 - 0.001 * i, -0.01) for i in range(N)])
        _csv(d / "Gravity.csv", at, [(0.0, 0.0, 9.80665)] * N)
    tr = import_file("sensorlogger", d, standardised=standardised)
    # flat on a table, screen up: the trace's specific force is +g on z (CONVENTIONS.md) either way
    assert np.allclose(tr.acc, [(-0.05, 0.02 - 0.001 * i, 9.80665 - 0.01) for i in range(N)], rtol=1e-8)
    assert np.allclose(tr.gyr, [_gyro(i) for i in range(N)], rtol=1e-8)  # gyro: same on both platforms


def test_zip_export(tmp_path):
    _recording(tmp_path / "rec", "android")
    z = tmp_path / "rec.zip"
    with zipfile.ZipFile(z, "w") as f:
        for p in (tmp_path / "rec").iterdir():
            f.write(p, "2023-10-28_13-52-24/" + p.name)
    a = import_file("sensorlogger", tmp_path / "rec")
    b = import_file("sensorlogger", z)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.acc, b.acc) and np.array_equal(a.mag, b.mag, equal_nan=True)


def test_bad_recordings_are_clear_errors(tmp_path, capsys):
    d = tmp_path / "rec"
    _recording(d, "android")
    text = (d / "Gyroscope.csv").read_text().splitlines()
    text[5] = text[5].rsplit(",", 1)[0] + ",abc"
    (d / "Gyroscope.csv").write_text("\n".join(text) + "\n")
    with pytest.raises(DatasetError, match=r"Gyroscope.csv:6: column 'x': 'abc' is not a number"):
        import_file("sensorlogger", d)
    (d / "Gyroscope.csv").unlink()
    assert imusim_main(["import", "sensorlogger", str(d), "-o", str(tmp_path / "o.csv")]) == 2
    assert "no Gyroscope.csv" in capsys.readouterr().err and not (tmp_path / "o.csv").exists()

    e = tmp_path / "noplat"
    _recording(e, "ios")
    (e / "metadata.csv").unlink()
    with pytest.raises(DatasetError, match="does not say the platform"):
        import_file("sensorlogger", e)
    assert len(import_file("sensorlogger", e, platform="ios")) == N
    (e / "Gravity.csv").unlink()
    with pytest.raises(DatasetError, match="Accelerometer.csv and Gravity.csv"):
        import_file("sensorlogger", e, platform="ios")
    with pytest.raises(DatasetError, match="no such folder"):
        import_file("sensorlogger", tmp_path / "missing")
