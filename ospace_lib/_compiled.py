"""The optional C inner loops (``ospace_lib/_speedups.c``), or None.

Two loops of the pair detector cost most of its time in a crowd when written in Python:
GCFF's alpha-expansion and the walk down the boosted trees. The C module computes the
same numbers, bit for bit (``tests/test_speedups.py`` holds it to the Python code on
random problems and on the datasets), and is built by ``pip install`` when a C compiler
is there; without one the package installs and runs in pure Python, only slower.

``OSPACE_PURE_PYTHON=1`` in the environment, set before ``ospace_lib`` is imported, turns
the C module off.
"""

from __future__ import annotations

import os

speedups = None
if os.environ.get("OSPACE_PURE_PYTHON", "") in ("", "0"):
    try:
        from . import _speedups as speedups  # noqa: F401
    except ImportError:  # not built: no compiler at install time
        speedups = None


def available() -> bool:
    """Whether the C inner loops are in use."""
    return speedups is not None
