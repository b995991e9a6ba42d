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
__version__ = "0.1.0"
