"""The corners of parameter space, run on every model with a budget: finite and ordered, or a documented error.

:data:`CORNERS` lists the cases of issue 6 (alpha 1e-8..1e-2 1/s, eta/m 1e2..1e9 E um^3, E 1 kPa..10
MPa with pressures scaling with E, P_inf next to P_cav_min, R_cav next to ell, m from a handful of
droplets to dense). :func:`run_corner` runs one model on one corner and classifies the outcome:

* ``ok`` -- finite results that obey the physical ordering checked by :func:`check_ordering`
  (0 <= n <= the model's upper bound -- :func:`~elastocav.theory.density.density_upper_bound` for
  theory and cell model, the sampled sites per volume for 3D --, finite
  positive radii, material conserved to 1e-10 for the simulators);
* ``no-cavitation`` -- :class:`~elastocav.theory.NoCavitationError`: the softest droplet never
  reaches its threshold (the physical answer n = 0);
* ``rejected`` -- a ``ValueError`` that names the parameter and its allowed range;
* ``budget`` -- the 3D run stopped at its step budget before the end of the quench (a very slow
  quench is millions of seconds long); what it computed until then is still checked.

``python bench/extremes.py`` prints the matrix as a table (docs/extremes.md).
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from elastocav.parameters import Parameters
from elastocav.reduced import simulate_cell, solve_density_dynamic
from elastocav.theory import NoCavitationError, predict_density
from elastocav.theory.density import density_upper_bound
from elastocav.validation import Box, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics

__all__ = ["CORNERS", "MODELS", "CornerOutcome", "check_ordering", "run_corner"]


def _base() -> Parameters:
    return Parameters()


#: name -> parameters of each corner (from the Fig. 2 Breakage set).
CORNERS: dict[str, Callable[[], Parameters]] = {
    "alpha=1e-8 (slow, long)": lambda: _base().replace(alpha=1e-8),
    "alpha=1e-2 (fast, short)": lambda: _base().replace(alpha=1e-2),
    "eta/m=1e2 E (homogeneous)": lambda: _base().replace(eta_over_m=1e2 * 186e3),
    "eta/m=1e9 E (heterogeneous)": lambda: _base().replace(eta_over_m=1e9 * 186e3),
    "E=1 kPa": lambda: _base().with_stiffness(1e3),
    "E=10 MPa": lambda: _base().with_stiffness(10e6),
    "P_inf=0.999999 P_cav_min": lambda: _base().replace(P_inf=0.999999 * 186e3),
    "R_cav=1.01 ell": lambda: _base().replace(R_cav=0.101),
    "m=1e-7 (a handful)": lambda: _base().replace(m=1e-7, eta_over_m=1e5 * 186e3),
    "m=1e-2 (dense)": lambda: _base().replace(m=1e-2),
}

#: The models of the matrix.
MODELS = ("theory", "reduced", "3d")

#: 3D scene of the matrix: a small box so that every corner fits the budget.
BOX_3D, SPACING_3D, STEPS_3D = 60.0, 5.0, 4000


@dataclass(frozen=True)
class CornerOutcome:
    """How one model fared on one corner."""

    corner: str
    model: str
    status: str
    n: float | None
    detail: str
    wall_time: float


def check_ordering(
    params: Parameters, n: float, radii=None, conservation_error=None, *, upper: float | None = None
) -> None:
    """Raise AssertionError unless the result is finite and physically ordered.

    ``upper`` is the largest density the model can produce (default m); 1e-9 relative slack for
    rounding.
    """
    upper = params.m if upper is None else upper
    assert math.isfinite(n) and 0.0 <= n <= upper * (1 + 1e-9), (
        f"n = {n} outside [0, {upper}] (the model's upper bound; m = {params.m})"
    )
    if radii is not None:
        radii = np.asarray(radii, dtype=float)
        assert np.all(np.isfinite(radii)) and np.all(radii > 0), "radii must be finite and > 0"
    if conservation_error is not None:
        assert conservation_error < 1e-10, f"material not conserved: {conservation_error:.2e}"


def _theory(params: Parameters):
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore"
        )  # t_bar after the quench is warned about, not an outcome here
        pred = predict_density(params)
    check_ordering(params, pred.n, [pred.R_final], upper=density_upper_bound(params))
    return "ok", pred.n, f"R_final = {pred.R_final:.3g} um"


def _reduced(params: Parameters):
    n = solve_density_dynamic(params, n_cells=12, rtol=1e-2)
    run = simulate_cell(params, n, n_cells=12, rtol=1e-2)
    # the cell model tends to the bound from below (no depletion), never above it
    check_ordering(params, n, run.R, run.balance_error, upper=density_upper_bound(params))
    return "ok", n, f"R_final = {run.R[-1]:.3g} um, balance error {run.balance_error:.1e}"


def _three_d(params: Parameters):
    box = Box(length=BOX_3D, spacing=SPACING_3D)
    droplets = sample_droplets(params, BOX_3D, rng=1)
    res = simulate_droplets(params, box, droplets, t_end=params.t_final, max_steps=STEPS_3D)
    stats = DropletStatistics(params.R_cav, BOX_3D**3).compute(res.radii[-1])
    err = res.diagnostics["conservation_error"]
    # at most every sampled site cavitates (the sample, not its mean m, bounds a finite box)
    upper = len(droplets) / BOX_3D**3
    check_ordering(
        params, stats.density, res.radii[-1] if len(droplets) else None, err, upper=upper
    )
    status = "ok" if res.diagnostics["stop_reason"] == "t_end" else "budget"
    detail = f"{len(droplets)} droplets, {stats.count} cavitated, {res.diagnostics['steps']} steps, error {err:.1e}"
    if status == "budget":
        detail += f", stopped at t = {res.diagnostics['t']:.3g} of {params.t_final:.3g} s"
    return status, stats.density, detail


_RUN = {"theory": _theory, "reduced": _reduced, "3d": _three_d}


def run_corner(corner: str, model: str) -> CornerOutcome:
    """Run ``model`` on ``corner`` and classify the outcome (see the module docstring)."""
    start = time.perf_counter()
    try:
        params = CORNERS[corner]()
        status, n, detail = _RUN[model](params)
    except NoCavitationError as err:
        status, n, detail = "no-cavitation", 0.0, str(err)
    except ValueError as err:
        if "parameter" not in str(err):
            raise  # an undocumented error is a bug, not an outcome
        status, n, detail = "rejected", None, str(err)
    return CornerOutcome(corner, model, status, n, detail, time.perf_counter() - start)
