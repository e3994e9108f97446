"""Not a test file: the GBD hash as gbd-tools itself computes it, for the tests that check pomsat's.

gbd-tools (PyPI ``gbd-tools``, part of the test extra) ships a C++ extension ``gbdc`` and a
pure-Python fallback ``gbd_init.gbdhash.cnf_hash``; either reads plain, ``.gz`` and ``.xz`` files.
Tests that call :func:`gbd_tools_hash` skip when neither is installed.
"""

from __future__ import annotations

from pathlib import Path

import pytest


def gbd_tools_hash(path: Path) -> str:
    """gbd-tools' hash of the DIMACS file ``path``: ``gbdc.gbdhash`` if the extension is there,
    else ``gbd_init.gbdhash.cnf_hash``; skips the calling test without gbd-tools."""
    try:
        import gbdc
    except ImportError:
        try:
            from gbd_init.gbdhash import cnf_hash
        except ImportError:
            pytest.skip("gbd-tools is not installed (pip install gbd-tools; it is in the test extra)")
        return str(cnf_hash(str(path)))
    return str(gbdc.gbdhash(str(path)))
