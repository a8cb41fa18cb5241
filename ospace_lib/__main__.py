"""``python -m ospace_lib ...``: see :mod:`ospace_lib.cli`."""

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
