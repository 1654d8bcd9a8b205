"""``python -m stewart_pin``: the same as the ``stewart-pin`` command."""

import sys

from stewart_pin.analysis.cli import main

if __name__ == "__main__":
    sys.exit(main())
