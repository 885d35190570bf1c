"""Every quick figure passes the referee's checks of figure_lint.py, and its data files are tidy.

The figures are those the figure tests draw (conftest.quick_figure: one drawing per session), so
this file adds the lint, not another run of the 3D solver. The first tests show that each check
fires on a figure that breaks it (a lint that cannot fail proves nothing).
"""

from __future__ import annotations

import json
import re

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from elastocav.paper_figures import FIGURES
from tests.paper_figures.figure_lint import lint, text_problems


@pytest.mark.parametrize(
    ("text", "bad"),
    [
        ("scaled distance r / 2[3/(4πn)]^{1/3}", True),  # the old Fig. 3 x label
        ("⟨c⟩_z [ν⁻¹]", True),  # the old Fig. 2 colour bar
        ("c(r, t) (Eq. S phi_of_r)", True),
        ("Eq. [Phi_eq] at R_cav", True),
        (r"$c_\mathrm{eq}$ at \bar t", True),
        ("half $math", True),
        (r"scaled distance $r\,/\,2[3/(4\pi n)]^{1/3}$", False),
        (r"$\langle c\rangle_z$ [ν⁻¹]", False),
        ("Neo-Hookean, t = 128 s", False),
    ],
)
def test_text_rules(text, bad):
    assert bool(text_problems(text)) is bad, text_problems(text)


def _bad_figure():
    """One figure with one instance of every problem the lint looks for."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(6, 3), constrained_layout=True)
    x = np.linspace(0, 1, 50)
    ax1.plot(x, x, label="a diagonal under the legend")
    ax1.legend(loc="upper right")
    ax1.set(xlabel="time t [s]", ylabel="radius R_cav")  # underscore, and no unit
    ax2.plot([1, 2], [6.9995e-6, 7.0005e-6])
    ax2.set(yscale="log", xlabel="E [kPa]", ylabel="density n [µm⁻³]")
    ax2.set_xticks(np.linspace(1, 2, 40))  # colliding tick labels
    return fig


def test_lint_finds_every_problem_of_a_bad_figure():
    fig = _bad_figure()
    try:
        found = "\n".join(lint(fig, "bad"))
    finally:
        plt.close(fig)
    for expected in (
        "legend covers",
        "underscore in a word",
        "has no unit",
        "tick labels",
        "log y axis spans only",
    ):
        assert expected in found, (expected, found)


def test_lint_passes_a_clean_figure():
    fig, ax = plt.subplots(figsize=(4, 3), constrained_layout=True)
    x = np.linspace(0, 1, 50)
    ax.plot(x, x**2, label="$R^2$")
    ax.legend(loc="upper left")
    ax.set(xlabel="radius $R$ [µm]", ylabel="area [µm²]")
    try:
        assert lint(fig, "clean") == []
    finally:
        plt.close(fig)


@pytest.mark.parametrize("name", list(FIGURES))
def test_quick_figure_passes_lint(quick_figure, name):
    drawn = quick_figure(name)
    assert drawn.figures, f"{name}: no figure was drawn"
    problems = [p for fig in drawn.figures for p in lint(fig, name)]
    assert not problems, "\n".join(problems)


_NUMBER = re.compile(r"-?(\d+)(?:\.(\d+))?(?:[eE][-+]?\d+)?")


def _significant_digits(cell: str) -> int:
    """Significant digits written in a CSV cell (0 for nan/inf)."""
    match = _NUMBER.fullmatch(cell.strip())
    if match is None:
        return 0
    return len((match.group(1) + (match.group(2) or "")).lstrip("0").rstrip("0") or "0")


@pytest.mark.parametrize("name", list(FIGURES))
def test_quick_figure_files_are_tidy(quick_figure, name):
    """CSV: header names without spaces, at most 7 significant digits, integers as integers;
    JSON: keys without spaces (standard JSON is the results writer's business)."""
    out = quick_figure(name).out
    csv = out / f"{name}.csv"
    if csv.exists():
        header, *rows = csv.read_text().splitlines()
        assert " " not in header, header
        cells = [c for row in rows for c in row.split(",")]
        long = [c for c in cells if _significant_digits(c) > 7]
        assert not long, long[:5]
        assert not any(c.endswith("e+00") or ".000000" in c for c in cells)
    meta = json.loads((out / f"{name}.json").read_text())

    def keys(obj):
        if isinstance(obj, dict):
            for k, v in obj.items():
                yield k
                yield from keys(v)
        elif isinstance(obj, list):
            for v in obj:
                yield from keys(v)

    spaced = [k for k in keys(meta) if " " in k]
    assert not spaced, spaced


def test_fig6_full_layout_passes_lint(monkeypatch, tmp_path):
    """The full-mode Fig. 6 adds the inset of panel B (3D check of m(E)); its layout is linted with
    the 3D runs replaced by a stand-in (0.6 x the theory's n, 20 droplets per run): the picture's
    geometry, not its numbers, is under test here, and the real runs take minutes."""
    from elastocav.paper_figures import fig6
    from elastocav.theory import solve_density

    def stand_in(points, seeds, **_):
        return [
            [{"n": 0.6 * solve_density(p), "count": 20, "box": L} for _ in seeds] for p, L in points
        ]

    monkeypatch.setattr(fig6, "run_simulations", stand_in)
    kept, close = [], plt.close
    monkeypatch.setattr(plt, "close", kept.append)
    fig6.main(quick=False, out=tmp_path)
    try:
        problems = [p for fig in kept for p in lint(fig, "fig6 full")]
    finally:
        for fig in kept:
            close(fig)
    assert kept and not problems, "\n".join(problems)
