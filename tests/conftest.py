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
