# SPDX-License-Identifier: MIT
"""``python -m imusim``: the ``imusim`` command line."""
import sys

from imusim.cli import main

if __name__ == "__main__":
    sys.exit(main())
