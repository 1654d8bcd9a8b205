"""``python -m stewart_pin``: the same as the ``stewart-pin`` command.

The entry point, like the console script: it is never imported by the package,
so the model layer still imports nothing of ``analysis/`` (it is only run).
"""

import sys

from stewart_pin.analysis.cli import console_main

if __name__ == "__main__":
    sys.exit(console_main())
