"""The test set-up itself: a missing dev dependency fails, hypothesis is derandomised."""

import os

import pytest
from hypothesis import settings

from tests.extras import require


def test_missing_extra_fails_unless_allowed(monkeypatch):
    monkeypatch.delenv("ELASTOCAV_ALLOW_MISSING_EXTRAS", raising=False)
    with pytest.raises(pytest.fail.Exception, match="install the dev extra"):
        require("elastocav_no_such_module")
    monkeypatch.setenv("ELASTOCAV_ALLOW_MISSING_EXTRAS", "1")
    with pytest.raises(pytest.skip.Exception):
        require("elastocav_no_such_module")
    assert require("numpy").__name__ == "numpy"


def test_hypothesis_is_derandomised():
    # only HYPOTHESIS_PROFILE=explore draws random examples (tests/conftest.py)
    if os.environ.get("HYPOTHESIS_PROFILE", "derandomized") == "derandomized":
        assert settings.default.derandomize
