"""Result of :func:`~elastocav.reduced.simulate_cell`, with HDF5 storage."""

from __future__ import annotations

import os
from dataclasses import dataclass, fields

import numpy as np

from elastocav.parameters import Parameters
from elastocav.storage import read_parameters, write_hdf5_atomic, write_parameters

__all__ = ["CellResult"]

_ARRAYS = ("times", "R", "N", "N_max", "material", "snapshot_times", "snapshot_r", "snapshot_c")
_SCALARS = (
    "held_before_cavitation",
    "uptake",
    "n",
    "L",
    "n_cells",
    "inner",
    "P_cav",
    "rtol",
    "t_cav",
    "balance_error",
    "droplet_mismatch",
    "steps",
    "rejected",
    "dt_min",
    "dt_max",
    "wall_time",
    "stop_reason",
    "version",
)


@dataclass(frozen=True, eq=False)
class CellResult:
    """One cell run.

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
        balance_error: max over time of |material - material(0)| / material(0).
        droplet_mismatch: max over time of |droplet material - c_in 4 pi R^3 / 3| / material(0).
        steps, rejected, dt_min, dt_max, wall_time, stop_reason, version: diagnostics of the loop.
    """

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

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CellResult):
            return NotImplemented
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if a.shape != b.shape or not np.array_equal(a, b, equal_nan=True):
                    return False
            elif isinstance(a, float) and np.isnan(a):
                if not (isinstance(b, float) and np.isnan(b)):
                    return False
            elif a != b:
                return False
        return True

    def save(self, path: str | os.PathLike) -> None:
        """Write to HDF5 atomically (temporary file in the same folder, then ``os.replace``)."""

        def writer(f):
            f.attrs["kind"] = "elastocav.reduced.CellResult"
            write_parameters(f, self.params)
            for key in _SCALARS:
                f.attrs[key] = getattr(self, key)
            for key in _ARRAYS:
                f.create_dataset(key, data=getattr(self, key))

        write_hdf5_atomic(path, writer)

    @classmethod
    def load(cls, path: str | os.PathLike) -> CellResult:
        """Read a file written by :meth:`save`; gives back an equal object."""
        import h5py

        with h5py.File(path, "r") as f:
            if f.attrs.get("kind") != "elastocav.reduced.CellResult":
                raise ValueError(f"parameter path={os.fspath(path)!r}: not a CellResult file")
            params = read_parameters(f)
            kwargs = {key: f[key][()] for key in _ARRAYS}
            for key in _SCALARS:
                value = f.attrs[key]
                kwargs[key] = value.item() if isinstance(value, np.generic) else value
        for key in ("n_cells", "steps", "rejected"):
            kwargs[key] = int(kwargs[key])
        for key in ("held_before_cavitation", "uptake"):
            kwargs[key] = bool(kwargs[key])
        for key in ("inner", "stop_reason", "version"):
            kwargs[key] = str(kwargs[key])
        for key in set(_SCALARS) - {
            "held_before_cavitation",
            "uptake",
            "n_cells",
            "steps",
            "rejected",
            "inner",
            "stop_reason",
            "version",
        }:
            kwargs[key] = float(kwargs[key])
        return cls(params=params, **kwargs)
