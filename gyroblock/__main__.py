"""``python -m gyroblock``: the command-line interface (see :mod:`gyroblock.cli`)."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
