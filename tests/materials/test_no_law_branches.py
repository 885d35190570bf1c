"""No model module looks at the pressure-law name: they all ask the material (issue 9, item 1)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MODEL_DIRS = ("theory", "reduced", "validation")
#: names of the built-in laws; a model comparing with one of them is branching on the law
LAW_NAMES = {"breakage", "neo-hookean", "BREAKAGE", "NEO_HOOKEAN"}


def _model_modules():
    for folder in MODEL_DIRS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.name != "cli.py":  # per-model CLI code is roof code (issue 9, item 4)
                yield path


def _law_branches(tree: ast.AST) -> list[int]:
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id == "PressureLaw":
            lines.append(node.lineno)
        elif isinstance(node, ast.Attribute) and node.attr in ("PressureLaw", "pressure_law"):
            lines.append(node.lineno)
        elif isinstance(node, ast.Constant) and node.value in LAW_NAMES:
            lines.append(node.lineno)
    return lines


@pytest.mark.parametrize("path", list(_model_modules()), ids=lambda p: str(p.relative_to(ROOT)))
def test_model_module_does_not_name_a_law(path):
    assert _law_branches(ast.parse(path.read_text())) == []


def test_the_check_finds_a_branch():
    source = "if params.pressure_law is PressureLaw.BREAKAGE:\n    pass\nx = 'neo-hookean'\n"
    assert sorted(_law_branches(ast.parse(source))) == [1, 1, 3]
