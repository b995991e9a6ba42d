# SPDX-License-Identifier: MIT
"""The Orient estimator, in-process: the C core that ``orientd`` runs, called from Python through ctypes.

    est = orient.Estimator(mode="9d", tau_acc=3.0)      # settings by name, as ``orientd --replay --set NAME=VALUE``
    q = est.update_batch(t, gyr, acc, mag)             # (N,) s, (N,3) rad/s, m/s^2, uT -> (N,4) w,x,y,z
    est.bias, est.incl_std, est.heading_std, est.flags  # of the samples of the last update_batch

    q = orient.estimate(t, gyr, acc, mag, mode="9d")   # the one-call form

The per-sample rule is the core's ``orient_batch_run`` (firmware/core/include/orient/batch.h), the same code as
``orientd --replay``, so the results equal what it prints for the same samples (../shared/CONVENTIONS.md,
"Replay contract"): a NaN row (any NaN in it) is "not measured at this sample"; a sample without a gyro reading
is not integrated and repeats the estimate, flagged ``BAD_INPUT``; quaternions are scalar first, body->world ENU.

The library is found in this order: ``$ORIENT_LIB`` (a path to the library file), ``$ORIENT_BUILD_DIR``
(a CMake build of Orient: target ``orient_capi``), the library built into this package by ``pip install`` from
a source checkout (``orient/_capi*.so``), and ``<checkout>/build`` when the package runs from a checkout.
:func:`library_path` says which one is used; :class:`EstimatorUnavailable` says what is missing and how to fix it.
"""
from __future__ import annotations

import ctypes
import importlib.machinery
import os
import sys
import threading
from pathlib import Path
from typing import Any, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from orient.protocol import FLAG_NAMES
from orient.protocol import MODES as _MODE_BY_ID

__all__ = ["Estimator", "estimate", "EstimatorUnavailable", "library_path", "MODES", "FLAGS"]

MODES = tuple(_MODE_BY_ID[i] for i in sorted(_MODE_BY_ID))  # orient_mode order: gyro, 6d, 9d (orient/ahrs.h)

# The ORIENT_AHRS_* status bits (orient/ahrs.h), by name: bit i is orient.protocol.FLAG_NAMES[i], the one list of
# them on the Python side (tests/python/test_python_api.py checks them against the header).
FLAGS = {name.upper(): 1 << i for i, name in enumerate(FLAG_NAMES)}

_LIBNAMES = {"darwin": "liborient_capi.dylib", "win32": "orient_capi.dll"}
LIBNAME = _LIBNAMES.get(sys.platform, "liborient_capi.so")


class EstimatorUnavailable(RuntimeError):
    """The C core library could not be found or loaded; the message says what was tried and how to get it."""


def _candidates() -> List[Tuple[str, Path]]:
    """(where it came from, path) in search order; $ORIENT_LIB, when set, is the only candidate."""
    lib = os.environ.get("ORIENT_LIB")
    if lib:
        return [("$ORIENT_LIB", Path(lib))]
    out: List[Tuple[str, Path]] = []
    build = os.environ.get("ORIENT_BUILD_DIR")
    if build:
        out.append(("$ORIENT_BUILD_DIR", Path(build) / LIBNAME))
    here = Path(__file__).resolve().parent
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        out.append(("this package", here / f"_capi{suffix}"))
    root = here.parents[2]  # <checkout>/host/src/orient -> <checkout>
    if (root / "firmware" / "core" / "include" / "orient" / "batch.h").is_file():
        out.append(("the source checkout", root / "build" / LIBNAME))
    return out


_lock = threading.Lock()
_lib: Optional[ctypes.CDLL] = None
_lib_path: Optional[Path] = None


def _declare(lib: ctypes.CDLL) -> None:
    c = ctypes
    vp, sz = c.c_void_p, c.c_size_t
    lib.orient_batch_state_size.restype = sz
    lib.orient_batch_state_size.argtypes = []
    lib.orient_batch_settings_size.restype = sz
    lib.orient_batch_settings_size.argtypes = []
    lib.orient_batch_default_settings.restype = None
    lib.orient_batch_default_settings.argtypes = [vp]
    lib.orient_batch_init.restype = None
    lib.orient_batch_init.argtypes = [vp, vp, c.c_int]
    lib.orient_batch_set_quat.restype = c.c_int
    lib.orient_batch_set_quat.argtypes = [vp, vp]
    lib.orient_batch_run.restype = None
    lib.orient_batch_run.argtypes = [vp, sz, vp, vp, vp, vp, vp, vp, vp, vp, vp]
    lib.orientd_ahrs_param_set.restype = c.c_int
    lib.orientd_ahrs_param_set.argtypes = [vp, c.c_char_p, c.c_char_p, sz]
    lib.orientd_ahrs_param_names.restype = c.c_char_p
    lib.orientd_ahrs_param_names.argtypes = []
    lib.orient_offline_work_size.restype = sz  # orient/offline.h
    lib.orient_offline_work_size.argtypes = [sz, c.c_int]
    lib.orient_offline_run.restype = c.c_int
    lib.orient_offline_run.argtypes = [vp, c.c_int, sz, vp, vp, vp, vp, vp, vp, vp, vp, vp, sz]


def _load() -> ctypes.CDLL:
    global _lib, _lib_path
    with _lock:
        if _lib is not None:
            return _lib
        tried = []
        for origin, path in _candidates():
            if not path.is_file():
                tried.append(f"{path} ({origin}: not there)")
                continue
            try:
                lib = ctypes.CDLL(str(path))
                _declare(lib)
            except (OSError, AttributeError) as e:
                # an explicit choice that does not load is an error, not a reason to take another library
                raise EstimatorUnavailable(f"orient.Estimator: {path} ({origin}) is not a usable Orient core "
                                           f"library: {e}") from None
            _lib, _lib_path = lib, path
            return lib
        raise EstimatorUnavailable(
            "orient.Estimator needs the Orient C core as a shared library and none was found; looked for: "
            + "; ".join(tried) + ". To get it: reinstall from an Orient source checkout on a machine with a C "
            "compiler (pip install ./host builds it), or build it with CMake (cmake -S . -B build && cmake --build "
            "build --target orient_capi) and set ORIENT_BUILD_DIR=build, or set ORIENT_LIB to the library file.")


def library_path() -> Path:
    """The path of the C core library in use (loading it if needed); raises :class:`EstimatorUnavailable`."""
    _load()
    assert _lib_path is not None
    return _lib_path


def _setting_text(name: str, value: Any) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))  # shortest exact decimal: the C side reads the same double
    raise TypeError(f"orient.Estimator: setting {name}={value!r}: not a number or bool")


def _vectors(name: str, a: Any, n: int, width: int) -> Optional[np.ndarray]:
    if a is None:
        return None
    x = np.ascontiguousarray(a, dtype=np.float64)
    if x.shape != (n, width):
        raise ValueError(f"{name} must have shape ({n}, {width}) (one row per t), not {x.shape}")
    nan = np.isnan(x)
    partial = nan.any(axis=1) & ~nan.all(axis=1)
    if partial.any():
        i = int(np.flatnonzero(partial)[0])
        raise ValueError(f"{name}[{i}] = {x[i].tolist()} is partly NaN: a sensor's axes are measured together "
                         "(a row is all NaN where not measured)")
    return x


class Estimator:
    """The Orient attitude estimator (the C core, in-process).

    ``mode`` is ``"gyro"`` (integrate the gyroscope), ``"6d"`` (+ accelerometer) or ``"9d"`` (+ magnetometer).
    ``settings`` are the estimator's settings by name (the fields of ``orient_ahrs_settings``, the names that
    ``orientd --replay --set NAME=VALUE`` takes; an unknown name or out-of-range value is a ``ValueError`` that
    lists the known names). ``q0`` (w, x, y, z) sets the starting orientation (gyro mode starts from identity
    otherwise).

    :meth:`update_batch` runs samples and returns their quaternions; calls continue from one another (a long
    recording may come in pieces). After each call ``bias`` (N,3) rad/s, ``incl_std`` and ``heading_std`` (N,)
    rad, and ``flags`` (N,) (bits in :data:`FLAGS`) describe that call's samples.
    """

    def __init__(self, mode: str = "9d", *, q0: Optional[Sequence[float]] = None, **settings: Any) -> None:
        if mode not in MODES:
            raise ValueError(f"orient.Estimator: mode must be one of {', '.join(MODES)}, not {mode!r}")
        lib = _load()
        self._lib = lib
        self.mode = mode
        self.settings: Mapping[str, Any] = dict(settings)
        self._settings = ctypes.create_string_buffer(lib.orient_batch_settings_size())
        lib.orient_batch_default_settings(self._settings)
        err = ctypes.create_string_buffer(1200)
        for name, value in settings.items():
            text = f"{name}={_setting_text(name, value)}"
            if lib.orientd_ahrs_param_set(self._settings, text.encode("ascii"), err, len(err)) != 0:
                msg = err.value.decode("utf-8", "replace")
                for prefix in ("--set: ", "--set "):
                    if msg.startswith(prefix):
                        msg = msg[len(prefix):]
                raise ValueError(f"orient.Estimator: setting {msg}")
        self._state = ctypes.create_string_buffer(lib.orient_batch_state_size())
        lib.orient_batch_init(self._state, self._settings, MODES.index(mode))
        if q0 is not None:
            q = np.ascontiguousarray(q0, dtype=np.float64)
            if q.shape != (4,) or lib.orient_batch_set_quat(self._state, q.ctypes.data) != 0:
                raise ValueError(f"orient.Estimator: q0 must be 4 finite numbers (w, x, y, z) of non-zero norm, "
                                 f"not {q0!r}")
        self._t_last: Optional[float] = None
        self.bias = np.zeros((0, 3))
        self.incl_std = np.zeros(0)
        self.heading_std = np.zeros(0)
        self.flags = np.zeros(0, dtype=np.uint32)

    @staticmethod
    def setting_names() -> List[str]:
        """The settings that ``Estimator(**settings)`` takes."""
        return _load().orientd_ahrs_param_names().decode("ascii").split()

    def update_batch(self, t: Any, gyr: Any, acc: Any = None, mag: Any = None) -> np.ndarray:
        """Run the estimator over N samples; returns their (N,4) quaternions (w, x, y, z), body->world ENU.

        ``t`` (N,) s, finite and strictly increasing (also across calls); ``gyr`` (N,3) rad/s, ``acc`` (N,3) m/s^2,
        ``mag`` (N,3) uT (any consistent unit); ``acc``/``mag`` None = never measured, a NaN row = not measured at
        that sample. Shapes that do not match, a partly-NaN row or a bad ``t`` are a ``ValueError`` naming the row.
        """
        tt, g, a, m, n = self._inputs(t, gyr, acc, mag, self._t_last)
        q = np.empty((n, 4))
        bias = np.empty((n, 3))
        std = np.empty((n, 2))
        flags = np.empty(n, dtype=np.uint32)
        if n:
            self._lib.orient_batch_run(self._state, n, tt.ctypes.data, g.ctypes.data,
                                       None if a is None else a.ctypes.data, None if m is None else m.ctypes.data,
                                       None, q.ctypes.data, bias.ctypes.data, std.ctypes.data, flags.ctypes.data)
            self._t_last = float(tt[-1])
        self.bias, self.incl_std, self.heading_std, self.flags = bias, std[:, 0], std[:, 1], flags
        return q

    def offline_batch(self, t: Any, gyr: Any, acc: Any = None, mag: Any = None) -> np.ndarray:
        """The offline (forward-backward) estimate of a whole recording: every row may use the samples after it
        (the core's ``orient_offline_run``, firmware/core/include/orient/offline.h; what ``orientd --replay
        --offline`` prints). Arguments, checks and outputs (``bias``, ``incl_std``, ``heading_std``, ``flags``) as
        :meth:`update_batch`; modes 6d and 9d. It does not continue from, or change, the state of earlier
        :meth:`update_batch` calls: the recording is run whole.
        """
        if self.mode == "gyro":
            raise ValueError("orient.Estimator: the offline estimate needs mode 6d or 9d (gyro mode has no reference)")
        tt, g, a, m, n = self._inputs(t, gyr, acc, mag, None)
        q = np.empty((n, 4))
        bias = np.empty((n, 3))
        std = np.empty((n, 2))
        flags = np.empty(n, dtype=np.uint32)
        if n:
            mode = MODES.index(self.mode)
            ws = int(self._lib.orient_offline_work_size(n, mode))
            work = np.empty(max(ws // 8, 1))
            rc = self._lib.orient_offline_run(self._settings, mode, n, tt.ctypes.data, g.ctypes.data,
                                              None if a is None else a.ctypes.data,
                                              None if m is None else m.ctypes.data, q.ctypes.data, bias.ctypes.data,
                                              std.ctypes.data, flags.ctypes.data, work.ctypes.data, ws)
            if rc != 0:
                raise RuntimeError(f"orient.Estimator: orient_offline_run failed ({rc}) for {n} samples")
        self.bias, self.incl_std, self.heading_std, self.flags = bias, std[:, 0], std[:, 1], flags
        return q

    @staticmethod
    def _inputs(t: Any, gyr: Any, acc: Any, mag: Any, t_last: Optional[float]):
        """The arrays as the core takes them (contiguous float64), checked (see :meth:`update_batch`)."""
        tt = np.ascontiguousarray(t, dtype=np.float64)
        if tt.ndim != 1:
            raise ValueError(f"t must be one-dimensional (N,), not shape {tt.shape}")
        n = int(tt.shape[0])
        g = _vectors("gyr", gyr, n, 3)
        if g is None:
            raise ValueError("gyr is required (an (N, 3) array; NaN rows where not measured)")
        a = _vectors("acc", acc, n, 3)
        m = _vectors("mag", mag, n, 3)
        if n:
            bad = ~np.isfinite(tt)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise ValueError(f"t[{i}] = {float(tt[i])!r} is not finite (every sample needs a time)")
            step = np.diff(tt)
            if (step <= 0).any():
                i = int(np.flatnonzero(step <= 0)[0]) + 1
                raise ValueError(f"t[{i}] = {float(tt[i])!r} is not after t[{i - 1}] = {float(tt[i - 1])!r} "
                                 "(t must increase)")
            if t_last is not None and not tt[0] > t_last:
                raise ValueError(f"t[0] = {float(tt[0])!r} is not after the previous batch's last t = {t_last!r} "
                                 "(t must increase)")
        return tt, g, a, m, n


def estimate(t: Any, gyr: Any, acc: Any = None, mag: Any = None, mode: str = "9d", *,
             q0: Optional[Sequence[float]] = None, offline: bool = False, **settings: Any) -> np.ndarray:
    """Orientation of every sample, (N,4) w,x,y,z body->world ENU: ``Estimator(mode, q0=q0, **settings)
    .update_batch(t, gyr, acc, mag)`` (see :class:`Estimator`); ``offline=True``: ``.offline_batch(...)``, the
    forward-backward estimate of the whole recording (6d and 9d)."""
    est = Estimator(mode, q0=q0, **settings)
    return est.offline_batch(t, gyr, acc, mag) if offline else est.update_batch(t, gyr, acc, mag)
