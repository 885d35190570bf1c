"""Optional dependencies of the tests (the ``dev`` extra): a missing one FAILS the test.

``pytest.importorskip`` would silently skip the peer comparisons (py-pde, py-droplets) and the
dask tests when the extra was not installed, so CI could pass without running them. Set
``ELASTOCAV_ALLOW_MISSING_EXTRAS=1`` to skip instead (a local run without the extra).
"""

import importlib
import os

import pytest

__all__ = ["require"]


def require(module: str):
    """Import ``module``; fail (or skip, when ELASTOCAV_ALLOW_MISSING_EXTRAS=1) if it is missing."""
    try:
        return importlib.import_module(module)
    except ImportError as err:
        message = f"{module} is missing: install the dev extra (pip install -e '.[dev]'): {err}"
        if os.environ.get("ELASTOCAV_ALLOW_MISSING_EXTRAS") == "1":
            pytest.skip(message)
        pytest.fail(message)
