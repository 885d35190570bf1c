"""The package's layers hold (issue 9, item 4): ground / models / roof, checked on the source's AST.

* ground -- the top-level modules of ``elastocav/`` and ``elastocav/materials/``: import only ground;
* theory -- ``theory/`` (``elastocav.theory``): ground and theory;
* reduced, validation -- ground, theory and themselves, never each other;
* roof -- ``elastocav/app/``, ``paper_figures/`` and the entry script ``elastocav/__main__.py``:
  anything; nothing outside the roof imports it.

Every import counts, wherever it stands (module level, inside a function, under ``TYPE_CHECKING``).
The one exception is a module-level ``__getattr__`` (PEP 562), which may load a model lazily (never
the roof). An import of a package module inside a function must say why it is there with a comment
containing ``lazy`` (start-up time), so that no import hides a cycle.
"""

from __future__ import annotations

import ast
import io
import tokenize
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Source folder -> the package it installs as (pyproject's package-dir).
FOLDERS = {
    "elastocav": "elastocav",
    "theory": "elastocav.theory",
    "reduced": "elastocav.reduced",
    "validation": "elastocav.validation",
    "paper_figures": "elastocav.paper_figures",
}

#: Layer -> the layers it may import.
ALLOWED = {
    "ground": {"ground"},
    "theory": {"ground", "theory"},
    "reduced": {"ground", "theory", "reduced"},
    "validation": {"ground", "theory", "validation"},
    "roof": {"ground", "theory", "reduced", "validation", "roof"},
}


def layer_of(module: str) -> str:
    """The layer of a module of the package (by its dotted name)."""
    if module == "elastocav.__main__" or module.split(".")[:2] in (
        ["elastocav", "app"],
        ["elastocav", "paper_figures"],
    ):
        return "roof"
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in ("theory", "reduced", "validation"):
        return parts[1]
    return "ground"


def package_modules() -> dict[str, Path]:
    """Dotted name -> file of every module of the package."""
    modules = {}
    for folder, package in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("").parts
            if package == "elastocav" and rel and rel[0] in FOLDERS:
                continue  # not a real case, but keep the mapping one-to-one
            parts = [p for p in rel if p != "__init__"]
            modules[".".join([package, *parts])] = path
    return modules


@dataclass(frozen=True)
class Import:
    """One import of a package module found in a source file."""

    target: str
    line: int
    in_function: bool
    in_module_getattr: bool
    justified: bool  # a comment containing "lazy" stands on it or just above it


def _comment_lines(source: str) -> dict[int, str]:
    comments = {}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            comments[tok.start[0]] = tok.string
    return comments


def find_imports(source: str, module: str, is_package: bool, known: set[str]) -> list[Import]:
    """Every import of a module of the package in ``source`` (the module ``module``)."""
    tree = ast.parse(source)
    lines = source.splitlines()
    comments = _comment_lines(source)
    import_lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import | ast.ImportFrom):
            import_lines.update(range(node.lineno, node.end_lineno + 1))

    def justified(node: ast.stmt) -> bool:
        own = range(node.lineno, node.end_lineno + 1)
        if any("lazy" in comments.get(i, "").lower() for i in own):
            return True
        i = node.lineno - 1
        while i >= 1 and (i in import_lines or lines[i - 1].strip().startswith("#")):
            if "lazy" in comments.get(i, "").lower():
                return True
            i -= 1
        return False

    package = module if is_package else module.rpartition(".")[0]
    found: list[Import] = []

    def visit(node: ast.AST, in_function: bool, in_getattr: bool) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                getattr_here = in_getattr or (
                    node is tree and getattr(child, "name", "") == "__getattr__"
                )
                visit(child, True, getattr_here)
                continue
            targets: list[str] = []
            if isinstance(child, ast.Import):
                targets = [a.name for a in child.names]
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - (child.level - 1)]
                    base_name = ".".join(base + ([child.module] if child.module else []))
                else:
                    base_name = child.module or ""
                targets = [
                    f"{base_name}.{a.name}" if f"{base_name}.{a.name}" in known else base_name
                    for a in child.names
                ]
            for target in dict.fromkeys(targets):
                if target == "elastocav" or target.startswith("elastocav."):
                    found.append(
                        Import(target, child.lineno, in_function, in_getattr, justified(child))
                    )
            visit(child, in_function, in_getattr)

    visit(tree, False, False)
    return found


def violations(source: str, module: str, is_package: bool, known: set[str]) -> list[str]:
    """The layer rules ``source`` (the module ``module``) breaks, one message each."""
    layer = layer_of(module)
    problems = []
    for imp in find_imports(source, module, is_package, known):
        target_layer = layer_of(imp.target)
        if imp.in_module_getattr:
            if target_layer == "roof" and layer != "roof":
                problems.append(f"{module}:{imp.line} imports the roof ({imp.target})")
            continue
        if target_layer not in ALLOWED[layer]:
            problems.append(
                f"{module}:{imp.line} ({layer}) imports {imp.target} ({target_layer}); "
                f"{layer} may import only {sorted(ALLOWED[layer])}"
            )
        elif imp.in_function and not imp.justified:
            problems.append(
                f"{module}:{imp.line} imports {imp.target} inside a function without a comment "
                "saying why (`# lazy: ...`); move it to the top of the module"
            )
    return problems


MODULES = package_modules()


def test_every_layer_has_modules():
    """The walk finds the package (a test that walked nothing would pass vacuously)."""
    counts = {}
    for module in MODULES:
        counts[layer_of(module)] = counts.get(layer_of(module), 0) + 1
    assert set(counts) == set(ALLOWED), counts
    assert "elastocav.app.cli" in MODULES and "elastocav.parameters" in MODULES


@pytest.mark.parametrize("module", sorted(MODULES))
def test_module_respects_the_layers(module):
    path = MODULES[module]
    problems = violations(path.read_text(), module, path.name == "__init__.py", set(MODULES))
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize(
    ("module", "source", "expected"),
    [
        ("elastocav.theory.fake", "from elastocav.reduced import simulate_cell\n", "imports"),
        ("elastocav.reduced.fake", "import elastocav.validation.grid\n", "imports"),
        ("elastocav.validation.fake", "from elastocav.reduced.state import X\n", "imports"),
        ("elastocav.fake", "from elastocav.theory import predict_density\n", "imports"),
        ("elastocav.fake", "from elastocav.app.cli import main\n", "imports"),
        ("elastocav.reduced.fake", "from elastocav.app import cli\n", "imports"),
        ("elastocav.reduced.fake", "from ..app.options import X\n", "imports"),
        ("elastocav.fake", "from . import app\n", "imports"),
        (
            "elastocav.fake",
            "def f():\n    from elastocav.app.runner import run_scene  # lazy\n",
            "imports",
        ),
        ("elastocav.theory.fake", "def f():\n    from elastocav.theory import x\n", "comment"),
        ("elastocav.fake", "def __getattr__(name):\n    from elastocav import app\n", "roof"),
    ],
)
def test_a_forbidden_import_is_caught(module, source, expected):
    """The checker itself: each of these sources breaks a rule and is reported."""
    problems = violations(source, module, False, set(MODULES))
    assert len(problems) == 1 and expected in problems[0], problems


@pytest.mark.parametrize(
    ("module", "source"),
    [
        ("elastocav.reduced.fake", "from elastocav.theory import predict_density\n"),
        ("elastocav.app.fake", "from elastocav.validation import Box\n"),
        ("elastocav.fake", "def __getattr__(name):\n    from elastocav.reduced import x\n"),
        (
            "elastocav.fake",
            "def f():\n    # lazy: start-up time\n    from elastocav import presets\n",
        ),
        ("elastocav.theory.fake", "def f():\n    import numpy\n"),
    ],
)
def test_an_allowed_import_passes(module, source):
    assert violations(source, module, False, set(MODULES)) == []
