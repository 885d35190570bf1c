"""The README's Python example runs and its printed number is right (so the docs cannot rot)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_example_runs():
    block = re.search(r"```python\n(.*?)```", README.read_text(), re.S).group(1)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    # the comment in the README quotes n to 5 digits
    assert namespace["n"] == pytest.approx(1.4695e-5, rel=5e-5)
