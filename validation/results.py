"""Result of a 3D run and its HDF5 storage (atomic writes; loading gives back an equal object).

Layout of the file: attributes ``params`` (JSON of ``Parameters.to_dict()``), ``box``, ``config``
and ``diagnostics`` (JSON); the group ``parameters`` with one attribute per parameter; datasets
``positions`` (N, 3), ``thresholds`` (N,), ``times`` (T,), ``radii`` (T, N), ``cavitation_times``
(N,), ``field_times`` (F,), ``fields`` (F, n, n, n), ``nucleation_times`` (N,) (NaN: present from
the start; files without it read as all NaN). A checkpoint adds the group ``state`` (the
solver's state to resume from).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import h5py
import numpy as np

from elastocav.parameters import Parameters
from elastocav.storage import read_parameters, write_hdf5_atomic, write_parameters
from elastocav.validation.grid import Box

__all__ = ["SimulationResult"]

_ARRAYS = (
    "positions",
    "thresholds",
    "times",
    "radii",
    "cavitation_times",
    "field_times",
    "fields",
    "nucleation_times",
)


@dataclass(eq=False)
class SimulationResult:
    """Droplet radii over time (and optional field snapshots) of one 3D run."""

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
    diagnostics: dict = field(default_factory=dict)
    """steps, dt_min, dt_max, wall_time (s), seed, stop_reason, material_initial, material_final,
    conservation_error (relative), integrator, coupling, version, nucleation_seed,
    nucleation_rate (1/s), nucleated (count)."""
    nucleation_times: np.ndarray | None = None
    """(N,) time (s) at which droplet i appeared; NaN if present from the start (default: all NaN).
    Before that time its radius is 0 (padding of the fixed-capacity arrays)."""

    def __post_init__(self) -> None:
        if self.nucleation_times is None:
            self.nucleation_times = np.full(len(self.thresholds), np.nan)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SimulationResult):
            return NotImplemented
        same = (
            self.params == other.params
            and self.box == other.box
            and self.config == other.config
            and self.diagnostics == other.diagnostics
        )
        return same and all(
            np.array_equal(getattr(self, a), getattr(other, a), equal_nan=True) for a in _ARRAYS
        )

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
    def write(self, h5: h5py.File) -> None:
        """Write into an open HDF5 file (root group)."""
        write_parameters(h5, self.params)
        h5.attrs["box"] = json.dumps(
            {"length": self.box.length, "spacing": self.box.spacing, "periodic": self.box.periodic}
        )
        h5.attrs["config"] = json.dumps(self.config)
        h5.attrs["diagnostics"] = json.dumps(self.diagnostics)
        for name in _ARRAYS:
            h5.create_dataset(name, data=np.asarray(getattr(self, name), dtype=float))

    def save(self, path: str | os.PathLike) -> None:
        """Save to HDF5 at ``path`` (written to a temporary file, then renamed: atomic)."""
        write_hdf5_atomic(path, self.write)

    @classmethod
    def read(cls, h5: h5py.File) -> SimulationResult:
        """Read from an open HDF5 file (the inverse of :meth:`write`)."""
        arrays = {name: np.array(h5[name]) for name in _ARRAYS if name in h5}
        return cls(
            params=read_parameters(h5),
            box=Box(**json.loads(h5.attrs["box"])),
            config=json.loads(h5.attrs["config"]),
            diagnostics=json.loads(h5.attrs["diagnostics"]),
            **arrays,
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        """Load a result saved with :meth:`save` (or a checkpoint)."""
        with h5py.File(path, "r") as h5:
            return cls.read(h5)
