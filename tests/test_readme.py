"""The README's Python example runs and its printed number is right (so the docs cannot rot)."""

import re
from pathlib import Path

import pytest
from scipy.optimize import brentq

from elastocav import Parameters
from tests.theory.test_density import reference_residual

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs():
    block = re.search(r"```python\n(.*?)```", README.read_text(), re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    # The README quotes n = 1.4695e-05 (5 digits), the output of its own example (solve_density on
    # the default Fig. 2 Breakage set). Independent check: the reference implementation of the
    # residual (scipy quad between brentq-located kinks, tests/theory/test_density.py) solved with
    # brentq gives the same n to 5 digits, so the README's number is right, not just stable.
    assert namespace["n"] == pytest.approx(1.4695e-5, rel=5e-5)
    p = Parameters()
    independent = brentq(lambda n: reference_residual(n, p), 1e-7, p.m, rtol=1e-13)
    assert independent == pytest.approx(1.4695e-5, rel=5e-5)
