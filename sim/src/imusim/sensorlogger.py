# SPDX-License-Identifier: MIT
"""Sensor Logger phone recordings (iOS and Android) into one Orient trace: ``imusim import sensorlogger DIR``.

The app's zip export holds one CSV per sensor, each with ``time`` (sensor timestamp, ns since the Unix epoch),
``seconds_elapsed`` (s since the recording started) and the values, here ``z,y,x`` (columns are found by name),
plus ``metadata.csv`` (``platform``: iOS or Android, ...). Units and frames, from the app's documentation
(awesome-sensor-logger: UNITS.md, COORDINATES.md, CROSSPLATFORM.md):

- ``Gyroscope.csv``: rad/s, right-handed about the device axes (x right, y up along the screen, z out of the
  screen), the same on both platforms. Its timestamps are the trace's rows.
- Acceleration, m/s² (calibrated; g = 9.80665 m/s²). On Android ``Accelerometer.csv`` is the acceleration
  *without* gravity and ``TotalAcceleration.csv`` the raw reading *with* gravity: the trace takes
  ``TotalAcceleration.csv`` (else ``Accelerometer.csv + Gravity.csv``). iOS logs only ``Accelerometer.csv``
  (without gravity) and ``Gravity.csv``, and both with the opposite sign on all three axes (iOS reports the inertial
  force: flat on a table its gravity points along -z), so the trace takes ``-(Accelerometer + Gravity)``; with the
  app's "Standardise Units & Frames" setting on, iOS files already follow Android's sign and are only added
  (``standardised=True``; ``metadata.csv`` cannot tell, the app's default is off). The result is the specific force
  of CONVENTIONS.md: about (0, 0, +9.81) flat on a table, screen up.
  The *uncalibrated* iOS accelerometer is in g: ``AccelerometerUncalibrated.csv`` is not used.
- ``Magnetometer.csv``: µT, device axes (the calibrated field).
- ``Orientation.csv`` (the phone's own fusion) is not imported: it is not ground truth, and its reference frame
  differs by platform (iOS: x to true north, yaw counter-clockwise; Android: magnetic north, yaw clockwise), so it
  cannot be written as the trace's body->ENU truth without guessing. The trace says so in its metadata.

Merging: the rows are the gyroscope's samples, ``t`` = (time - the first gyro time) / 1e9 s (the first gyro
time is kept as ``t0_unix_ns``). Each accelerometer / magnetometer sample goes into the row whose time is nearest,
if that is within half the median gyro step; rows with no such sample are left empty ("not measured"). A sample
outside the gyro's time span or farther than that from every row, or a second sample for a row already filled
by a nearer one, is counted in the metadata (``sensorlogger_unplaced``), never dropped without a count. Rows with
a repeated gyro timestamp (the app's buffering can duplicate a reading) keep the first and are counted too.
On iOS, Accelerometer and Gravity come from the same motion update and are paired by equal ``time``.
"""
from __future__ import annotations

import csv
import io
import os
import zipfile
from typing import Dict, Optional, Tuple, Union

import numpy as np

from orient.trace import Trace

from imusim.importers import DatasetError

PathLike = Union[str, "os.PathLike[str]"]


class _Folder:
    """A recording folder or its zip export."""

    def __init__(self, path: str):
        self.path = path
        self.zip: Optional[zipfile.ZipFile] = None
        self.names: Dict[str, str] = {}
        if os.path.isdir(path):
            for n in os.listdir(path):
                self.names[n.lower()] = os.path.join(path, n)
        elif zipfile.is_zipfile(path):
            self.zip = zipfile.ZipFile(path)
            for n in self.zip.namelist():
                if not n.endswith("/"):
                    self.names[n.rsplit("/", 1)[-1].lower()] = n
        elif os.path.exists(path):
            raise DatasetError(f"{path}: not a Sensor Logger recording folder or zip export")
        else:
            raise DatasetError(f"{path}: no such folder")

    def where(self, name: str) -> str:
        real = self.names[name.lower()]
        return f"{self.path}:{real}" if self.zip else real

    def has(self, name: str) -> bool:
        return name.lower() in self.names

    def text(self, name: str) -> str:
        real = self.names[name.lower()]
        try:
            raw = self.zip.read(real) if self.zip else open(real, "rb").read()
        except OSError as e:
            raise DatasetError(f"{self.where(name)}: cannot read: {e.strerror or e}") from None
        try:
            return raw.decode("utf-8-sig")
        except UnicodeDecodeError as e:
            line = raw[:e.start].count(b"\n") + 1
            raise DatasetError(f"{self.where(name)}:{line}: not UTF-8 text") from None


def _read_sensor(folder: _Folder, name: str, cols=("x", "y", "z")) -> Tuple[np.ndarray, np.ndarray, int]:
    """``time`` (int64 ns) and the value columns (float, N x len(cols)) of one sensor file, sorted by time, with
    exact repeats of a timestamp removed (returns how many)."""
    where = folder.where(name)
    rows = list(csv.reader(io.StringIO(folder.text(name))))
    if not rows:
        raise DatasetError(f"{where}: empty file (expected a header row with time,seconds_elapsed,z,y,x)")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in ("time",) + tuple(cols) if c not in header]
    if missing:
        raise DatasetError(f"{where}:1: no column {', '.join(repr(m) for m in missing)} (header: {','.join(header)})")
    it = header.index("time")
    iv = [header.index(c) for c in cols]
    times = []
    vals = []
    for k, row in enumerate(rows[1:], start=2):
        if not row or all(not f.strip() for f in row):
            continue
        if len(row) != len(header):
            raise DatasetError(f"{where}:{k}: {len(row)} fields, the header has {len(header)}")
        try:
            times.append(int(row[it].strip()))
        except ValueError:
            try:  # some exports write the ns timestamp as a float
                tv = float(row[it])
                if not np.isfinite(tv):
                    raise ValueError
                times.append(int(round(tv)))
            except ValueError:
                raise DatasetError(f"{where}:{k}: column 'time': {row[it]!r} is not a timestamp in ns") from None
        v = []
        for c, j in zip(cols, iv):
            try:
                x = float(row[j])
            except ValueError:
                raise DatasetError(f"{where}:{k}: column {c!r}: {row[j]!r} is not a number") from None
            if not np.isfinite(x):
                raise DatasetError(f"{where}:{k}: column {c!r}: {row[j]!r} is not finite")
            v.append(x)
        vals.append(v)
    t = np.array(times, dtype=np.int64)
    a = np.array(vals, dtype=np.float64).reshape(-1, len(cols))
    order = np.argsort(t, kind="stable")
    t, a = t[order], a[order]
    keep = np.ones(len(t), dtype=bool)
    keep[1:] = np.diff(t) != 0
    return t[keep], a[keep], int((~keep).sum())


def _platform(folder: _Folder, platform: Optional[str]) -> str:
    if platform is None and folder.has("metadata.csv"):
        rows = list(csv.DictReader(io.StringIO(folder.text("metadata.csv"))))
        if rows:
            for k, v in rows[0].items():
                if k and k.strip().lower() == "platform" and v:
                    platform = v
    if platform is None:
        raise DatasetError(f"{folder.path}: metadata.csv does not say the platform (iOS or Android); its "
                           "acceleration sign depends on it: give platform='ios' or 'android'")
    p = platform.strip().lower()
    if p not in ("ios", "android"):
        raise DatasetError(f"{folder.path}: unknown platform {platform!r} (expected iOS or Android)")
    return p


def _place(rows_t: np.ndarray, tol_ns: float, t: np.ndarray, v: np.ndarray, out: np.ndarray) -> int:
    """Put each sample (t, v) into the nearest row of ``rows_t`` within ``tol_ns``, the nearest sample winning a
    row; returns how many samples found no row."""
    if len(t) == 0:
        return 0
    j = np.searchsorted(rows_t, t)
    lo = np.clip(j - 1, 0, len(rows_t) - 1)
    hi = np.clip(j, 0, len(rows_t) - 1)
    dlo = np.abs(t - rows_t[lo])
    dhi = np.abs(rows_t[hi] - t)
    idx = np.where(dhi < dlo, hi, lo)
    d = np.minimum(dlo, dhi).astype(np.float64)
    ok = d <= tol_ns
    best = np.full(len(rows_t), np.inf)
    owner = np.full(len(rows_t), -1, dtype=np.int64)
    for k in np.flatnonzero(ok):  # nearest sample per row wins (ties: the earlier one)
        r = idx[k]
        if d[k] < best[r]:
            best[r] = d[k]
            owner[r] = k
    filled = owner >= 0
    out[filled] = v[owner[filled]]
    return int(len(t) - filled.sum())


def import_sensorlogger(path: PathLike, platform: Optional[str] = None, standardised: bool = False) -> Trace:
    """Read a Sensor Logger recording (folder or zip export) as one trace; see the module docs for the mapping."""
    folder = _Folder(os.fspath(path))
    if not folder.has("Gyroscope.csv"):
        raise DatasetError(f"{folder.path}: no Gyroscope.csv (the trace's rows are the gyroscope's samples)")
    plat = _platform(folder, platform)
    gt, gyr, gdup = _read_sensor(folder, "Gyroscope.csv")
    if len(gt) == 0:
        raise DatasetError(f"{folder.where('Gyroscope.csv')}: no samples")
    n = len(gt)
    step = float(np.median(np.diff(gt))) if n > 1 else 1e7
    tol = 0.5 * step
    unplaced: Dict[str, int] = {}
    dups: Dict[str, int] = {"Gyroscope.csv": gdup} if gdup else {}
    notes = []

    if plat == "android" and folder.has("TotalAcceleration.csv"):
        at, acc_v, d = _read_sensor(folder, "TotalAcceleration.csv")
        acc_src = "TotalAcceleration.csv (Android, with gravity)"
        if d:
            dups["TotalAcceleration.csv"] = d
    elif folder.has("Accelerometer.csv") and folder.has("Gravity.csv"):
        ut, uv, d1 = _read_sensor(folder, "Accelerometer.csv")
        vt, vv, d2 = _read_sensor(folder, "Gravity.csv")
        for name, d in (("Accelerometer.csv", d1), ("Gravity.csv", d2)):
            if d:
                dups[name] = d
        common, iu, iv = np.intersect1d(ut, vt, assume_unique=True, return_indices=True)
        lone = len(ut) + len(vt) - 2 * len(common)
        if len(common) < 0.5 * min(len(ut), len(vt)):
            raise DatasetError(f"{folder.path}: Accelerometer.csv and Gravity.csv share only {len(common)} of "
                               f"{len(ut)} / {len(vt)} timestamps; they cannot be added sample by sample")
        if lone:
            unplaced["Accelerometer.csv+Gravity.csv unpaired"] = lone
        at = common
        acc_v = uv[iu] + vv[iv]
        if plat == "ios" and not standardised:
            acc_v = -acc_v
            acc_src = "-(Accelerometer.csv + Gravity.csv) (iOS sign: inertial force)"
        else:
            acc_src = "Accelerometer.csv + Gravity.csv" + (" (iOS, standardised frames)" if plat == "ios" else "")
    else:
        need = "TotalAcceleration.csv, or " if plat == "android" else ""
        raise DatasetError(f"{folder.path}: no accelerometer with gravity: needs {need}Accelerometer.csv and "
                           "Gravity.csv")
    acc = np.full((n, 3), np.nan)
    u = _place(gt, tol, at, acc_v, acc)
    if u:
        unplaced["accelerometer"] = u
    mag = None
    if folder.has("Magnetometer.csv"):
        mt, mv, d = _read_sensor(folder, "Magnetometer.csv")
        if d:
            dups["Magnetometer.csv"] = d
        mag = np.full((n, 3), np.nan)
        u = _place(gt, tol, mt, mv, mag)
        if u:
            unplaced["magnetometer"] = u
    if folder.has("Orientation.csv"):
        notes.append("Orientation.csv (the phone's own fusion, platform-specific reference frame) not imported")
    t = (gt - gt[0]).astype(np.float64) / 1e9
    meta = {
        "source": f"Sensor Logger recording {os.path.basename(folder.path.rstrip('/'))} ({plat}); gyroscope "
                  f"Gyroscope.csv, accelerometer {acc_src}, magnetometer "
                  f"{'Magnetometer.csv' if mag is not None else 'none'}; body = the phone's axes (x right, y up the "
                  "screen, z out of it); no truth",
        "rate_hz": f"{1e9 / step:.9g}",
        "t0_unix_ns": str(int(gt[0])),
        "platform": plat,
    }
    if unplaced:
        meta["sensorlogger_unplaced"] = ", ".join(f"{k} {v}" for k, v in unplaced.items())
    if dups:
        meta["sensorlogger_repeated_timestamps"] = ", ".join(f"{k} {v}" for k, v in dups.items())
    if notes:
        meta["note"] = "; ".join(notes)
    return Trace(t=t, gyr=gyr, acc=acc, mag=mag, meta=meta)
