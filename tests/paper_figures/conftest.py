"""Each quick figure is drawn once per session, into one shared folder, and kept open: the tests
of its numbers and the figure lint (test_figure_lint.py) read the same drawing, and figures that
share 3D runs share the sweep cache (si_polydispersity reuses the runs of fig4: same jobs, same keys).
"""

from __future__ import annotations

import importlib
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
