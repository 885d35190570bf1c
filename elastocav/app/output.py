"""What every ``elastocav`` subcommand prints and writes: one JSON vocabulary, checked output paths.

JSON (``--json``): one object per command with the same keys for the same quantities,

* ``command``, ``version``;
* ``model`` (``"theory"``, ``"reduced"`` or ``"3d"``), ``law`` (the pressure law), ``preset``;
* ``n`` -- density of cavitated droplets in 1/um^3, ``R_mean`` -- their mean radius in um;
* ``units`` -- the unit of every quantity in the object (``units["parameters"]``: of the parameters);
* ``parameters`` -- :meth:`~elastocav.parameters.Parameters.to_dict`;

plus what the model adds (names in :data:`UNITS`). The text is standards-compliant JSON: NaN and
infinities are written as ``null`` (Python's ``json`` would write the non-standard ``NaN``).

Output files (``--out``, ``--plot``, ``--out-dir``) are checked *before* any computation
(:func:`check_output_file`), so a bad path costs nothing and leaves no file.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from elastocav import __version__
from elastocav.parameters import Parameters

__all__ = [
    "PARAMETER_UNITS",
    "UNITS",
    "UsageError",
    "check_output_dir",
    "check_output_file",
    "dumps_json",
    "json_summary",
]


class UsageError(ValueError):
    """A bad command-line value (exit status 2): the message names the option and what is allowed."""


#: Unit of every quantity key the subcommands print (``"1"``: dimensionless).
UNITS: dict[str, str] = {
    "n": "1/um^3",
    "R_mean": "um",
    "R_std": "um",
    "L": "um",
    "t_cav": "s",
    "t_bar": "s",
    "t_final": "s",
    "t_end": "s",
    "t": "s",
    "R_final_approx": "um",
    "V_final": "um^3",
    "mean_distance": "um",
    "material_fraction": "1",
    "n_coarse": "1/um^3",
    "n_error": "1",
    "t_bind": "s",
    "R_bind": "um",
    "max_crossings": "1",
    "balance_error": "1",
    "conservation_error": "1",
    "cavitated": "1",
    "droplets": "1",
    "nucleated": "1",
    "polydispersity": "1",
    "steps": "1",
    "wall_time": "s",
    "expected_time": "s",
    "n_cells": "1",
    "rtol": "1",
    "segment_ends": "s",
    "cumulative_densities": "1/um^3",
    "generation_densities": "1/um^3",
    "generation_density_errors": "1",
    "generation_onset_times": "s",
    "generation_completion_times": "s",
    "generation_final_radii": "um",
    "generations_balance_error": "1",
}

#: Unit of every field of :class:`~elastocav.parameters.Parameters`.
PARAMETER_UNITS: dict[str, str] = {
    "pressure_law": "",
    "alpha": "1/(s nu)",
    "delta_c": "1/nu",
    "c0": "1/nu",
    "rate_changes": "[s, 1/(s nu)]",
    "D": "um^2/s",
    "c_in": "1/nu",
    "c_in_kT": "Pa",
    "gamma": "Pa um",
    "E": "Pa",
    "ell": "um",
    "ell_max": "um",
    "R_cav": "um",
    "P_cav_min": "Pa",
    "P_inf": "Pa",
    "m": "1/um^3",
    "eta_over_m": "Pa um^3",
}


def _compatible(value):
    """``value`` with NaN/inf -> None and numpy scalars/arrays -> Python (for strict JSON)."""
    if isinstance(value, dict):
        return {str(k): _compatible(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_compatible(v) for v in value]
    if isinstance(value, np.ndarray):
        return _compatible(value.tolist())
    if isinstance(value, np.generic):
        return _compatible(value.item())
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps_json(data: dict) -> str:
    """Standards-compliant JSON text of ``data`` (NaN and infinities become ``null``)."""
    return json.dumps(_compatible(data), allow_nan=False)


def json_summary(
    command: str,
    *,
    model: str,
    params: Parameters,
    preset: str | None,
    n: float | None,
    R_mean: float | None,
    **extra,
) -> dict:
    """The ``--json`` object of a computing subcommand (the common keys first, then ``extra``)."""
    data = {
        "command": command,
        "version": __version__,
        "model": model,
        "law": params.pressure_law,
        "preset": preset,
        "n": n,
        "R_mean": R_mean,
        **extra,
    }
    data["units"] = {k: UNITS[k] for k in data if k in UNITS} | {"parameters": PARAMETER_UNITS}
    data["parameters"] = params.to_dict()
    return data


def _can_create_in(folder: Path) -> bool:
    """Whether a file can be created in ``folder`` (tried: permissions alone mislead for root and
    for read-only or virtual file systems)."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def check_output_file(
    path: Path | None, option: str, *, suffixes: tuple[str, ...] | None = None
) -> None:
    """Refuse an output file that cannot be written, before anything is computed.

    Allowed: a file path whose folder exists and is writable, not a directory, with one of
    ``suffixes`` (if given). A missing folder is an error, not created silently.
    """
    if path is None:
        return
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise UsageError(
            f"{option}={str(path)!r}: allowed is a file ending in {', '.join(suffixes)}"
        )
    if path.is_dir():
        raise UsageError(f"{option}={str(path)!r} is a directory: allowed is a file path")
    folder = path.parent
    if not folder.is_dir():
        raise UsageError(
            f"{option}={str(path)!r}: folder {str(folder)!r} does not exist (allowed: a file in an "
            "existing folder; create the folder first)"
        )
    if not _can_create_in(folder) or (path.exists() and not os.access(path, os.W_OK)):
        raise UsageError(f"{option}={str(path)!r}: not writable (allowed: a writable file path)")


def check_output_dir(path: Path, option: str) -> None:
    """Refuse an output folder that cannot be used: it must be a folder or be creatable in an
    existing, writable parent (which is not created silently)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option}={str(path)!r} is a file: allowed is a folder")
    target = path if path.exists() else path.parent
    if not target.is_dir():
        raise UsageError(
            f"{option}={str(path)!r}: folder {str(target)!r} does not exist (allowed: an existing "
            "folder or a new one in an existing folder)"
        )
    if not _can_create_in(target):
        raise UsageError(f"{option}={str(path)!r}: not writable (allowed: a writable folder)")
