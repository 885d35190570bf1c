"""Shared test set-up: seeded rng, derandomised hypothesis, floating-point errors raised, non-interactive
plotting."""

import os
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")
# the command line's cache (elastocav.app.cache) goes to a fresh folder, not the user's ~/.cache
os.environ.setdefault("ELASTOCAV_CACHE_DIR", tempfile.mkdtemp(prefix="elastocav-test-cache-"))

import numpy as np
import pytest
from hypothesis import settings

from elastocav import get_preset
from elastocav.materials import Breakage
from elastocav.materials.base import MATERIALS

# Hypothesis draws the same examples on every run (derandomize), so a CI failure reproduces and a
# pass means the same inputs passed; HYPOTHESIS_PROFILE=explore draws fresh ones locally.
settings.register_profile("derandomized", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "derandomized"))


@pytest.fixture
def rng():
    """A seeded random generator, so every random test is reproducible."""
    return np.random.default_rng(20261213)


@pytest.fixture(autouse=True)
def _raise_floating_point_errors():
    """Turn numpy overflow, division by zero and invalid operations into exceptions."""
    with np.errstate(all="raise", under="ignore"):
        yield


class SofterBreakage(Breakage):
    """A user's law: the Breakage law with half its intact pressure (registered per test by the
    ``softer_breakage`` fixture). The cell model's compiled kernels and the error map hold only
    the built-in laws, so it runs their fallbacks."""

    name = "softer-breakage"
    title = "softer Breakage"

    def intact_pressure(self, R, threshold=None):
        return 0.5 * super().intact_pressure(R, threshold)


@pytest.fixture
def softer_breakage(monkeypatch):
    """The Fig. 3 parameters with :class:`SofterBreakage` registered (for this test only) as
    their law."""
    monkeypatch.setitem(MATERIALS, SofterBreakage.name, SofterBreakage)
    return get_preset("fig3_breakage").replace(pressure_law=SofterBreakage.name)
