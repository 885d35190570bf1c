"""One script per figure of the paper, each with ``main(quick: bool = False, out: Path = ...) -> Path``.

Run them all with ``elastocav figures [--quick] [--only fig1,...] [--out DIR]``.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

from elastocav.paper_figures._common import PROGRESS, SCHEDULER

__all__ = ["FIGURES", "run_figures"]

#: Figure name -> module that draws it.
FIGURES: dict[str, str] = {
    "fig1": "elastocav.paper_figures.fig1",
    "si_pressure_curve": "elastocav.paper_figures.si_pressure_curve",
    "si_nucleation": "elastocav.paper_figures.si_nucleation",
    "fig2": "elastocav.paper_figures.fig2",
    "fig3": "elastocav.paper_figures.fig3",
    "fig4": "elastocav.paper_figures.fig4",
    "fig5": "elastocav.paper_figures.fig5",
    "fig6": "elastocav.paper_figures.fig6",
    "si_cavitation_radius": "elastocav.paper_figures.si_cavitation_radius",
    "si_polydispersity": "elastocav.paper_figures.si_polydispersity",
    "si_double_quench": "elastocav.paper_figures.si_double_quench",
    "si_triple_quench": "elastocav.paper_figures.si_triple_quench",
}


def run_figures(
    *,
    quick: bool,
    only: list[str] | None,
    out: Path,
    experiment: Path | None = None,
    scheduler: str | None = None,
    progress: bool | None = False,
) -> dict[str, Path]:
    """Draw the figures named in ``only`` (all if None) into ``out``; returns name -> PNG path.

    ``scheduler``: address of a dask.distributed scheduler (``tcp://host:8786``) that runs the 3D
    ensembles; None runs them in local processes. Results are the same (cached per job).
    ``progress``: progress bars of the 3D sweeps (None: when stderr is a terminal).

    ``experiment`` (a CSV with columns ``E_Pa,n_per_um3``) goes to the figures whose ``main``
    takes it (fig6: the measured n(E) whose nucleation density m(E) it solves for).
    """
    names = list(FIGURES) if not only else only
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"unknown figure(s) {unknown}; allowed: {', '.join(FIGURES)}")
    drawn = {}
    token, progress_token = SCHEDULER.set(scheduler), PROGRESS.set(progress)
    try:
        for n in names:
            main = importlib.import_module(FIGURES[n]).main
            params = inspect.signature(main).parameters
            extra = {"experiment": experiment} if "experiment" in params else {}
            drawn[n] = main(quick=quick, out=Path(out), **extra)
    finally:
        SCHEDULER.reset(token)
        PROGRESS.reset(progress_token)
    return drawn
