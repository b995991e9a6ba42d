# SPDX-License-Identifier: MIT
"""``python -m orient``: the ``orient`` command line."""
import sys

from orient.cli import main

if __name__ == "__main__":
    sys.exit(main())
