"""Result of :func:`~elastocav.reduced.simulate_cell`, stored in the layout of :mod:`elastocav.results`."""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

from elastocav.parameters import Parameters
from elastocav.results import Diagnostics, Result

__all__ = ["CellDiagnostics", "CellResult"]


@dataclass(frozen=True, eq=False)
class CellDiagnostics(Diagnostics):
    """Diagnostics of the cell model's time loop (the same-named fields of :class:`CellResult`)."""

    steps: int
    """Accepted time steps."""
    rejected: int
    """Rejected time steps (error above the tolerance)."""
    dt_min: float
    """Smallest accepted step, s."""
    dt_max: float
    """Largest accepted step, s."""
    wall_time: float
    """Wall-clock time of the run, s."""
    stop_reason: str
    """Why the loop stopped (e.g. ``"t_end"``)."""

    UNITS: ClassVar[dict[str, str]] = {
        "steps": "1",
        "rejected": "1",
        "dt_min": "s",
        "dt_max": "s",
        "wall_time": "s",
    }


_DIAGNOSTICS = tuple(f.name for f in fields(CellDiagnostics))


@dataclass(frozen=True, eq=False)
class CellResult(Result):
    """One cell run (a :class:`~elastocav.results.Result`: ``save``, ``elastocav.load``, equality).

    Attributes:
        params: the physical parameters.
        n: density of cavitated droplets defining the cell, 1/um^3; ``L = (3/(4 pi n))^(1/3)`` (um).
        n_cells: radial resolution; ``inner``: inner-boundary mode (``"moving"`` or ``"fixed"``);
            ``P_cav``: threshold of the central droplet (Pa); ``rtol``: time-step tolerance;
            ``held_before_cavitation``, ``uptake``: the options of the run.
        times: times of all accepted steps ``(T,)`` in s (starting at 0).
        R: radius of the central droplet ``(T,)`` in um.
        N: expected number of threshold crossings in the cell at each time ``(T,)``.
        N_max: running maximum of ``N`` ``(T,)``: expected number of droplets that have cavitated.
        material: total material (field + droplet) ``(T,)`` in 1/nu um^3.
        snapshot_times ``(S,)``, snapshot_r ``(S, n_cells)`` (cell centres, um), snapshot_c
            ``(S, n_cells)`` (1/nu): profiles at the requested times.
        t_cav: time the central droplet cavitated (s), NaN if it never did.
        balance_error: max over time of ``|material - material(0)|`` / material(0).
        droplet_mismatch: max over time of ``|droplet material - c_in 4 pi R^3 / 3|`` / material(0).
        steps, rejected, dt_min, dt_max, wall_time, stop_reason: diagnostics of the loop (also
            as the typed :attr:`diagnostics`); version: package version of the run.
    """

    kind = "elastocav.reduced.CellResult"
    model = "reduced"
    diagnostics_type = CellDiagnostics
    UNITS: ClassVar[dict[str, str]] = {
        "n": "1/um^3",
        "L": "um",
        "n_cells": "1",
        "P_cav": "Pa",
        "rtol": "1",
        "times": "s",
        "R": "um",
        "N": "1",
        "N_max": "1",
        "material": "um^3/nu",
        "snapshot_times": "s",
        "snapshot_r": "um",
        "snapshot_c": "1/nu",
        "t_cav": "s",
        "balance_error": "1",
        "droplet_mismatch": "1",
    }

    params: Parameters
    n: float
    L: float
    n_cells: int
    inner: str
    P_cav: float
    rtol: float
    held_before_cavitation: bool
    uptake: bool
    times: np.ndarray
    R: np.ndarray
    N: np.ndarray
    N_max: np.ndarray
    material: np.ndarray
    snapshot_times: np.ndarray
    snapshot_r: np.ndarray
    snapshot_c: np.ndarray
    t_cav: float
    balance_error: float
    droplet_mismatch: float
    steps: int
    rejected: int
    dt_min: float
    dt_max: float
    wall_time: float
    stop_reason: str
    version: str

    @property
    def diagnostics(self) -> CellDiagnostics:
        """The loop's diagnostics as one typed object."""
        return CellDiagnostics(**{k: getattr(self, k) for k in _DIAGNOSTICS})

    def _summary_quantities(self) -> dict[str, object]:
        return {
            "n": self.n,
            "R_mean": float(self.R[-1]) if self.R.size else None,
            "L": self.L,
            "t_cav": self.t_cav,
            "t_final": float(self.times[-1]) if self.times.size else None,
            "balance_error": self.balance_error,
            "steps": self.steps,
            "wall_time": self.wall_time,
            "stop_reason": self.stop_reason,
        }
