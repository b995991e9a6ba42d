# SPDX-License-Identifier: MIT
"""imusim: Orient's IMU trace generator with exact ground truth, dataset importers and Allan-deviation tools.

    imusim generate SCENARIO --preset PART --rate HZ --duration S [--seed N] -o trace.csv
    imusim import broad|fusion|vqf FILE -o trace.csv
    imusim allan TRACE [-o allan.png]        imusim fit TRACE -o preset.json
    imusim plot TRACE -o plot.png            imusim --help (lists scenarios and presets)

Modules: ``motion`` (scenarios with closed-form truth and body rate), ``sensor`` (per-axis error model, presets),
``generate`` (sampling, gyro output model, timing faults), ``importers``, ``allan``, ``fit``, ``plot``, ``cli``.
Rotation maths come from the host's numpy twin of the firmware core, ``orient.rotation``; traces are read and
written by ``orient.trace`` (the one implementation of the trace format).
"""
from typing import Any

DISTRIBUTION = "orient-imusim"  # the name pip knows this package by (`imusim` on the package index is another project)


def _version() -> str:
    """The repository's VERSION file in a source checkout (always current there), else the installed metadata."""
    from pathlib import Path

    f = Path(__file__).resolve().parents[3] / "VERSION"
    if f.is_file() and (f.parent / "sim" / "pyproject.toml").is_file():
        return f.read_text(encoding="utf-8").strip()
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        v = _version()
        globals()["__version__"] = v
        return v
    raise AttributeError(f"module 'imusim' has no attribute {name!r}")
