# SPDX-License-Identifier: MIT
"""Orient host tool and Python API: read, log, plot and evaluate IMU orientation; run the Orient estimator.

The Python API (../shared/CONVENTIONS.md, "Python contract"), importable from ``orient`` directly:
  read_trace(path)                 a trace file's columns as numpy arrays (t, gyr, acc, mag, quat, ...)
  read_log(path)                   an ``orient log`` / ``orientd --replay`` CSV (t, quat and every column by name)
  TraceError                       what both raise for a malformed file (a ValueError naming file:line)
  Estimator(mode="9d", **settings) the C estimator in-process: .update_batch(t, gyr, acc, mag) -> (N,4)
  estimate(t, gyr, acc, mag=None, mode="9d", **settings)   the one-call form

    import orient
    tr = orient.read_trace("trace.csv")
    q = orient.estimate(tr.t, tr.gyr, tr.acc, tr.mag, mode="9d")   # (N,4) w,x,y,z, body->world ENU

Names are resolved on first use, so ``import orient`` stays cheap (numpy is not even imported). Submodules:
``orient.rotation`` (numpy twin of the firmware's rotation core), ``orient.evaluate`` (BROAD error metrics),
``orient.trace`` (trace files), ``orient.estimator`` (the C estimator), ``orient.cli`` (the ``orient`` command).
"""
from typing import Any, List

__all__ = ["__version__", "read_trace", "read_log", "TraceError", "Estimator", "estimate", "EstimatorUnavailable"]

# name -> (module, attribute), imported on first access
_LAZY = {
    "read_trace": ("orient.trace", "read_trace"),
    "read_log": ("orient.trace", "read_log"),
    "TraceError": ("orient.trace", "TraceError"),
    "Estimator": ("orient.estimator", "Estimator"),
    "EstimatorUnavailable": ("orient.estimator", "EstimatorUnavailable"),
}

DISTRIBUTION = "orient-imu"  # the name pip knows this package by (`orient` on the package index is another project)


def _version() -> str:
    """The repository's VERSION file in a source checkout (always current there), else the installed metadata."""
    from pathlib import Path

    f = Path(__file__).resolve().parents[3] / "VERSION"
    if f.is_file() and (f.parent / "host" / "pyproject.toml").is_file():
        return f.read_text(encoding="utf-8").strip()
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "0+unknown"


def estimate(t: Any, gyr: Any, acc: Any = None, mag: Any = None, mode: str = "9d", **kwargs: Any) -> Any:
    """Orientation of every sample, (N,4) w,x,y,z body->world ENU (see :func:`orient.estimator.estimate`)."""
    from orient.estimator import estimate as run

    return run(t, gyr, acc, mag, mode, **kwargs)


def __getattr__(name: str) -> Any:
    if name == "__version__":
        v = _version()
        globals()["__version__"] = v
        return v
    if name in _LAZY:
        import importlib

        mod, attr = _LAZY[name]
        value = getattr(importlib.import_module(mod), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'orient' has no attribute {name!r}")


def __dir__() -> List[str]:
    return sorted(set(globals()) | set(__all__))


def missing_plot_extra(command: str) -> str:
    """The message for a plotting command when matplotlib (the ``plot`` extra) is not installed."""
    return (f"{command}: plotting needs matplotlib, which is not installed; it is the optional 'plot' extra: "
            f"pip install '{DISTRIBUTION}[plot]' (or pip install matplotlib)")
