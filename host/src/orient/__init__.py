# SPDX-License-Identifier: MIT
"""Orient host tool: read, log, plot and evaluate IMU orientation from an Orient board.

Submodules, among them (import the one you need; this package imports none of them, so ``import orient`` stays cheap):
  orient.rotation  numpy twin of the firmware's rotation core (quaternions scalar first, body->world ENU)
  orient.evaluate  BROAD orientation-error metrics
Conventions: ../shared/CONVENTIONS.md.
"""

__version__ = "0.1.0"
