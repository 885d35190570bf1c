"""Each quick figure is drawn once per session, into one shared folder, and kept open: the tests
of its numbers and the figure lint (test_figure_lint.py) read the same drawing, and figures that
share 3D runs share the sweep cache (si_polydispersity reuses the runs of fig4: same jobs, same keys).
Every JSON file a figure test leaves behind (figure data, sweep cache) is checked to be standard
JSON with a unit for every quantity (issue 9 item 6).
"""

from __future__ import annotations

import importlib
import json
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from elastocav.paper_figures import FIGURES


@dataclass
class Drawn:
    """A figure drawn in quick mode: its PNG, the output folder and the matplotlib figures."""

    png: Path
    out: Path
    figures: list


def _refuse(token: str):
    raise ValueError(f"non-standard JSON token {token}")


def _numeric(value) -> bool:
    if isinstance(value, list):
        return any(_numeric(v) for v in value)
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def quantities_without_unit(data: dict, units: dict) -> list[str]:
    """Paths of the numeric entries of a figure JSON whose key has no unit in ``units``."""
    missing = []

    def walk(value, path: str) -> None:
        if isinstance(value, dict):
            for key, item in value.items():
                if "parameters" in key and isinstance(item, dict):
                    continue  # units["parameters"]
                if _numeric(item) and key not in units and f"{path}{key}" not in units:
                    missing.append(f"{path}{key}")
                walk(item, f"{path}{key}.")
        elif isinstance(value, list):
            for item in value:
                walk(item, path)

    walk(data, "")
    return missing


def check_standard_json(folder: Path) -> list[Path]:
    """Parse every ``*.json`` under ``folder`` refusing NaN/Infinity; figure files (not the sweep
    cache) must carry a unit for every numeric quantity. Returns the files checked."""
    files = sorted(Path(folder).rglob("*.json"))
    for path in files:
        try:
            data = json.loads(path.read_text(), parse_constant=_refuse)
        except ValueError as err:
            raise AssertionError(f"{path} is not standard JSON: {err}") from err
        if path.parent.name != "cache":
            assert "units" in data, f"{path}: no units map"
            missing = quantities_without_unit(
                {k: v for k, v in data.items() if k != "units"}, data["units"]
            )
            assert not missing, f"{path}: no unit for {missing}"
    return files


@pytest.fixture(autouse=True)
def _written_json_is_standard(request):
    """After each figure test: the JSON in its output folders parses without NaN/Infinity."""
    yield
    for name in ("tmp_path", "shared_out"):
        folder = request.node.funcargs.get(name)
        if folder is not None:
            check_standard_json(folder)


@pytest.fixture(scope="session")
def shared_out(tmp_path_factory):
    return tmp_path_factory.mktemp("figures")


@pytest.fixture(scope="session")
def quick_figure(shared_out):
    """``quick_figure(name)`` draws figure ``name`` in quick mode (once per session) -> Drawn."""
    drawn: dict[str, Drawn] = {}

    def draw(name: str) -> Drawn:
        if name not in drawn:
            kept = []
            close = plt.close
            plt.close = kept.append  # the scripts close their figure after saving: keep it
            try:
                png = importlib.import_module(FIGURES[name]).main(quick=True, out=shared_out)
            finally:
                plt.close = close
            drawn[name] = Drawn(png=png, out=shared_out, figures=kept)
        return drawn[name]

    yield draw
    for d in drawn.values():
        for fig in d.figures:
            plt.close(fig)
