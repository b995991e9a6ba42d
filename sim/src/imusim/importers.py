# SPDX-License-Identifier: MIT
"""Importers from public IMU datasets into Orient traces (SI units: s, rad/s, m/s², µT; truth body->world ENU).

- BROAD (D. Laidig, M. Caruso, A. Cereatti, T. Seel, "BROAD - A Benchmark for Robust Inertial Orientation
  Estimation", Data 6(7):72, 2021, doi:10.3390/data6070072): ``.hdf5`` with ``imu_gyr`` (rad/s), ``imu_acc`` (m/s²),
  ``imu_mag`` (µT), ``opt_quat`` (scalar first, IMU->ENU, NaN where the cameras lost the markers), ``movement``
  and the attribute ``sampling_rate``. Samples are equally spaced: ``t = i / sampling_rate``.
- x-io Fusion example CSV (``Time (s)``, gyroscope deg/s, accelerometer g, magnetometer µT): converted to rad/s
  and m/s² (1 g = 9.80665 m/s², the standard gravity the recording's accelerometer scale refers to).
- VQF test data ``.npz`` (``gyr`` rad/s, ``acc`` m/s², ``mag`` µT, ``sampling_rate``): already SI, float32 widened.

The untruthed recordings have no truth, so the trace's world frame (ENU) says nothing about them; their body frame
is the sensor's own axes as recorded. (Fusion's own examples estimate in its default NWU earth frame; an Orient
estimate of the same samples is in ENU, so headings differ by 90 degrees from Fusion's and nothing else changes.)
The accelerometer in both reads +1 g on the up-pointing axis at rest, the
specific-force sign the trace format uses, so no axis is flipped.
"""
from __future__ import annotations

import os
from typing import Union

import numpy as np

from orient.trace import Trace

from imusim.sensor import STANDARD_GRAVITY  # m/s² per g (CGPM 1901, the value IMU datasheets use)

__all__ = ["DatasetError", "import_broad", "import_fusion_csv", "import_vqf_npz", "import_file", "STANDARD_GRAVITY"]


BROAD_CITATION = "Laidig et al., BROAD, Data 6(7):72, 2021, doi:10.3390/data6070072, CC BY 4.0"

PathLike = Union[str, "os.PathLike[str]"]


class DatasetError(ValueError):
    """A dataset file that cannot be imported; the message names the file and what is wrong."""


def _n3(name: str, path: str, a: np.ndarray, n: int, width: int = 3) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.shape != (n, width):
        raise DatasetError(f"{path}: '{name}' has shape {a.shape}, expected ({n}, {width})")
    if np.isinf(a).any():
        raise DatasetError(f"{path}: '{name}' holds infinite values (row {int(np.nonzero(np.isinf(a))[0][0])})")
    return a


def import_broad(hdf5_path: PathLike) -> Trace:
    """Read one BROAD trial (``.hdf5``) as a trace with truth and the ``moving`` (movement-phase) column."""
    import h5py  # only this importer needs it

    path = os.fspath(hdf5_path)
    try:
        f = h5py.File(path, "r")
    except (OSError, ValueError) as e:
        raise DatasetError(f"{path}: cannot open as HDF5: {e}") from None
    with f:
        missing = [k for k in ("imu_gyr", "imu_acc", "imu_mag", "opt_quat", "movement") if k not in f]
        if missing:
            raise DatasetError(f"{path}: not a BROAD trial: missing dataset(s) {', '.join(missing)}")
        if "sampling_rate" not in f.attrs:
            raise DatasetError(f"{path}: not a BROAD trial: missing attribute 'sampling_rate'")
        rate = float(np.asarray(f.attrs["sampling_rate"]).reshape(-1)[0])
        if not (np.isfinite(rate) and rate > 0):
            raise DatasetError(f"{path}: sampling_rate {rate!r} is not a positive number")
        gyr = np.asarray(f["imu_gyr"][()])
        n = gyr.shape[0] if gyr.ndim == 2 else -1
        gyr = _n3("imu_gyr", path, gyr, n)
        acc = _n3("imu_acc", path, f["imu_acc"][()], n)
        mag = _n3("imu_mag", path, f["imu_mag"][()], n)
        quat = _n3("opt_quat", path, f["opt_quat"][()], n, 4)
        movement = np.asarray(f["movement"][()])
        if movement.shape != (n,):
            raise DatasetError(f"{path}: 'movement' has shape {movement.shape}, expected ({n},)")
    # A quaternion is lost or present as a whole: a partly-NaN row is unusable truth, so mark the row lost.
    quat[np.isnan(quat).any(axis=1)] = np.nan
    trial = os.path.splitext(os.path.basename(path))[0]
    return Trace(t=np.arange(n) / rate, gyr=gyr, acc=acc, mag=mag, quat=quat, moving=movement.astype(bool),
                 meta={"source": f"BROAD trial {trial} ({BROAD_CITATION})", "rate_hz": repr(rate)})


_FUSION_COLUMNS = ("Time (s)", "Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)",
                   "Accelerometer X (g)", "Accelerometer Y (g)", "Accelerometer Z (g)",
                   "Magnetometer X (uT)", "Magnetometer Y (uT)", "Magnetometer Z (uT)")


def import_fusion_csv(csv_path: PathLike) -> Trace:
    """Read an x-io Fusion example CSV (deg/s, g, µT) as a trace in rad/s, m/s², µT (no truth)."""
    path = os.fspath(csv_path)
    try:
        with open(path, encoding="utf-8-sig") as f:
            header = f.readline().rstrip("\r\n")
            cols = [c.strip() for c in header.split(",")]
            idx = []
            for want in _FUSION_COLUMNS:
                if want not in cols:
                    raise DatasetError(f"{path}:1: not a Fusion sensor CSV: no column '{want}'")
                idx.append(cols.index(want))
            try:
                data = np.loadtxt(f, delimiter=",", ndmin=2, usecols=idx)
            except ValueError as e:
                raise DatasetError(f"{path}: {e}") from None
    except OSError as e:
        raise DatasetError(f"{path}: cannot read: {e.strerror or e}") from None
    if data.shape[0] == 0:
        raise DatasetError(f"{path}: no samples")
    t = data[:, 0]
    bad = np.nonzero(~(np.diff(t) > 0))[0]
    if bad.size:
        raise DatasetError(f"{path}:{int(bad[0]) + 3}: time {t[bad[0] + 1]!r} does not increase")
    gyr = np.deg2rad(data[:, 1:4])
    acc = data[:, 4:7] * STANDARD_GRAVITY
    mag = data[:, 7:10]
    rate = 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else float("nan")
    return Trace(t=t, gyr=gyr, acc=acc, mag=mag,
                 meta={"source": f"x-io Fusion example {os.path.basename(path)} (MIT license), converted from "
                                 "deg/s and g; body = sensor axes as recorded, no truth",
                       "rate_hz": f"{rate:.9g}"})


def import_vqf_npz(npz_path: PathLike) -> Trace:
    """Read the VQF test-data ``.npz`` (gyr rad/s, acc m/s², mag µT, sampling_rate) as a trace (no truth)."""
    path = os.fspath(npz_path)
    try:
        d = np.load(path)
    except (OSError, ValueError) as e:
        raise DatasetError(f"{path}: cannot read as .npz: {e}") from None
    with d:
        missing = [k for k in ("gyr", "acc", "sampling_rate") if k not in d]
        if missing:
            raise DatasetError(f"{path}: not VQF IMU data: missing array(s) {', '.join(missing)}")
        rate = float(np.asarray(d["sampling_rate"]).reshape(-1)[0])
        if not (np.isfinite(rate) and rate > 0):
            raise DatasetError(f"{path}: sampling_rate {rate!r} is not a positive number")
        gyr = np.asarray(d["gyr"])
        n = gyr.shape[0] if gyr.ndim == 2 else -1
        gyr = _n3("gyr", path, gyr, n)
        acc = _n3("acc", path, d["acc"], n)
        mag = _n3("mag", path, d["mag"], n) if "mag" in d else None
    return Trace(t=np.arange(n) / rate, gyr=gyr, acc=acc, mag=mag,
                 meta={"source": f"VQF test data {os.path.basename(path)} (MIT license); body = sensor axes, "
                                 "no truth", "rate_hz": repr(rate)})


def import_sensorlogger(path: PathLike, **options) -> Trace:
    """A Sensor Logger phone recording (folder or zip export): see imusim.sensorlogger."""
    from imusim.sensorlogger import import_sensorlogger as _import

    return _import(path, **options)


IMPORTERS = {"broad": import_broad, "fusion": import_fusion_csv, "vqf": import_vqf_npz,
             "sensorlogger": import_sensorlogger}


def import_file(kind: str, path: PathLike, **options) -> Trace:
    """Import ``path`` with the importer named ``kind`` (one of :data:`IMPORTERS`); ``options`` go to it."""
    try:
        fn = IMPORTERS[kind]
    except KeyError:
        raise DatasetError(f"unknown dataset kind {kind!r}; known: {', '.join(IMPORTERS)}") from None
    return fn(path, **options)
