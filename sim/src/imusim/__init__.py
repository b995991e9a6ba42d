"""imusim: Orient's IMU trace generator with exact ground truth, dataset importers and Allan-deviation tools.

Rotation maths come from the host's numpy twin of the firmware core, ``orient.rotation``; traces are read and
written by ``orient.trace`` (the one implementation of the trace format).
"""
__version__ = "0.1.0"
