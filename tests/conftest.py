"""Shared test set-up: seeded rng, floating-point errors raised, non-interactive plotting."""

import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np
import pytest


@pytest.fixture
def rng():
    """A seeded random generator, so every random test is reproducible."""
    return np.random.default_rng(20261213)


@pytest.fixture(autouse=True)
def _raise_floating_point_errors():
    """Turn numpy overflow, division by zero and invalid operations into exceptions."""
    with np.errstate(all="raise", under="ignore"):
        yield
