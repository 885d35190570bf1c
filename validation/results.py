"""Result of a 3D run, stored in the layout of :mod:`elastocav.results` (atomic; loads back equal).

The file holds the datasets ``positions`` (N, 3), ``thresholds`` (N,), ``times`` (T,), ``radii``
(T, N), ``cavitation_times`` (N,), ``field_times`` (F,), ``fields`` (F, n, n, n),
``nucleation_times`` (N,) (NaN: present from the start), each with its ``units``; the groups
``box`` and ``config`` (attributes) and ``diagnostics`` (:class:`SimulationDiagnostics`). A
checkpoint adds the group ``state`` (the solver's state to resume from).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

import elastocav
from elastocav.parameters import Parameters
from elastocav.results import Diagnostics, Record, Result
from elastocav.validation.analysis import DropletStatistics
from elastocav.validation.grid import Box

__all__ = ["SimulationDiagnostics", "SimulationResult"]


@dataclass(frozen=True, eq=False)
class SimulationDiagnostics(Diagnostics):
    """Diagnostics of one 3D run (``result.diagnostics.steps``; ``result.diagnostics["steps"]`` too)."""

    steps: int = 0
    """Time steps taken."""
    dt_min: float | None = None
    """Smallest step, s (None before the first step)."""
    dt_max: float | None = None
    """Largest step, s (None before the first step)."""
    wall_time: float = 0.0
    """Wall-clock time, s (summed over resumed parts)."""
    seed: int | None = None
    """Seed of the droplet sample."""
    stop_reason: str = ""
    """Why the loop stopped: ``"t_end"``, ``"max_steps"``, ``"interrupted"``, ``"nonfinite"``,
    ``"checkpoint"`` (a checkpoint written during the run)."""
    t: float = 0.0
    """Time reached, s."""
    material_initial: float = math.nan
    """Total droplet material at t = 0, um^3/nu."""
    material_final: float = math.nan
    """Total droplet material at the end, um^3/nu."""
    conservation_error: float = math.nan
    """|material_final - material_initial| / material_initial."""
    integrator: str = ""
    """Integrator (SolverConfig.integrator value)."""
    coupling: str = ""
    """Coupling of droplets and field (SolverConfig.coupling value)."""
    version: str = field(default_factory=lambda: elastocav.__version__)
    """Package version of the run."""
    nucleation_seed: int | None = None
    """Seed of the nucleation events (None: no nucleation during the run)."""
    nucleation_rate: float | None = None
    """Nucleation rate, 1/s (None: no nucleation during the run)."""
    nucleated: int = 0
    """Droplets nucleated during the run."""

    UNITS: ClassVar[dict[str, str]] = {
        "steps": "1",
        "dt_min": "s",
        "dt_max": "s",
        "wall_time": "s",
        "t": "s",
        "material_initial": "um^3/nu",
        "material_final": "um^3/nu",
        "conservation_error": "1",
        "seed": "1",
        "nucleation_seed": "1",
        "nucleation_rate": "1/s",
        "nucleated": "1",
    }


@dataclass(eq=False)
class SimulationResult(Result):
    """Droplet radii over time (and optional field snapshots) of one 3D run.

    A :class:`~elastocav.results.Result`: ``save``, ``elastocav.load``, array-aware equality.
    """

    kind = "elastocav.validation.SimulationResult"
    model = "3d"
    diagnostics_type = SimulationDiagnostics
    UNITS: ClassVar[dict[str, str]] = {
        "positions": "um",
        "thresholds": "Pa",  # per law: material.threshold_unit (see _units)
        "times": "s",
        "radii": "um",
        "cavitation_times": "s",
        "field_times": "s",
        "fields": "1/nu",
        "nucleation_times": "s",
        "box.length": "um",
        "box.spacing": "um",
        "config.dt_max": "s",
        "config.long_step_time": "s",
        "config.error_radius_floor": "um",
        "config.dt_initial": "s",
        "config.growth_tolerance": "1",
        "config.error_tolerance": "1",
        "config.fft_workers": "1",
        "config.explicit_safety": "1",
        "config.kernel_width_cells": "1",
        "config.kernel_width_radii": "1",
        "config.kernel_cutoff": "1",
    }

    params: Parameters
    """The physical parameters."""
    box: Box
    """The box and grid."""
    config: dict
    """The solver settings (SolverConfig as a plain dict)."""
    positions: np.ndarray
    """(N, 3) droplet centres in um."""
    thresholds: np.ndarray
    """(N,) P_cav^(i) in Pa (Breakage) or ell_i in um (Neo-Hookean)."""
    times: np.ndarray
    """(T,) output times in s."""
    radii: np.ndarray
    """(T, N) radii R_i(t) in um at the output times."""
    cavitation_times: np.ndarray
    """(N,) first time (s) at which R_i > R_cav (end of that step); NaN if never."""
    field_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    """(F,) times of the field snapshots in s."""
    fields: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0, 0)))
    """(F, n, n, n) concentration snapshots in 1/nu."""
    diagnostics: SimulationDiagnostics = field(default_factory=SimulationDiagnostics)
    """Typed diagnostics (:class:`SimulationDiagnostics`; a plain dict of its fields is converted)."""
    nucleation_times: np.ndarray | None = None
    """(N,) time (s) at which droplet i appeared; NaN if present from the start (default: all NaN).
    Before that time its radius is 0 (padding of the fixed-capacity arrays)."""

    def __post_init__(self) -> None:
        if self.nucleation_times is None:
            self.nucleation_times = np.full(len(self.thresholds), np.nan)
        self.diagnostics = SimulationDiagnostics.from_dict(self.diagnostics)

    @property
    def final_radii(self) -> np.ndarray:
        """(N,) radii at the last output time (empty before any output)."""
        return self.radii[-1] if len(self.radii) else np.zeros(len(self.thresholds))

    def to_emulsion(self, time: float | None = None, *, min_radius: float = 0.0):
        """The droplets at an output time as a py-droplets ``Emulsion`` (optional dependency).

        Args:
            time: one of :attr:`times` in s (default: the last output time).
            min_radius: keep droplets with R > min_radius in um (default 0: all that exist;
                not-yet-nucleated padding has R = 0). E.g. ``params.R_cav`` for the cavitated ones.

        Returns:
            ``droplets.Emulsion`` of ``droplets.SphericalDroplet(position, radius)``, in the order
            of this result's arrays.
        """
        import droplets  # lazily: py-droplets is an optional extra

        if not len(self.times):
            raise ValueError("this result has no output times")
        if time is None:
            k = len(self.times) - 1
        else:
            k = int(np.argmin(np.abs(self.times - time)))
            if not np.isclose(self.times[k], time, rtol=1e-9, atol=1e-9):
                raise ValueError(
                    f"parameter time={time!r}: not an output time (outputs from "
                    f"{self.times[0]} to {self.times[-1]} s; pass save_times)"
                )
        R = self.radii[k]
        keep = np.flatnonzero(R > min_radius)
        return droplets.Emulsion(
            [droplets.SphericalDroplet(self.positions[i], float(R[i])) for i in keep]
        )

    # ------------------------------------------------------------------ storage
    def _summary_quantities(self) -> dict[str, object]:
        stats = DropletStatistics(self.params.R_cav, self.box.volume).compute(self.final_radii)
        d = self.diagnostics
        return {
            "n": stats.density,
            "R_mean": stats.mean_radius,
            "R_std": stats.std_radius,
            "t_final": d.t,
            "cavitated": stats.count,
            "droplets": len(self.thresholds),
            "nucleated": d.nucleated,
            "conservation_error": d.conservation_error,
            "steps": d.steps,
            "wall_time": d.wall_time,
            "stop_reason": d.stop_reason,
            "seed": d.seed,
        }

    def _units(self) -> dict[str, str]:
        return {**self.UNITS, "thresholds": self.params.material.threshold_unit}

    @classmethod
    def _from_record(cls, record: Record) -> SimulationResult:
        record.groups["box"] = Box(**record.groups["box"])
        return super()._from_record(record)
