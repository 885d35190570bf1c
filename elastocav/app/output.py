"""What every ``elastocav`` subcommand prints and writes: one JSON vocabulary, checked output paths.

JSON (``--json``): one object per command with the same keys for the same quantities,

* ``command``, ``version``;
* ``model`` (``"theory"``, ``"reduced"`` or ``"3d"``), ``law`` (the pressure law), ``preset``;
* ``n`` -- density of cavitated droplets in 1/um^3, ``R_mean`` -- their mean radius in um;
* ``units`` -- the unit of every quantity in the object (``units["parameters"]``: of the parameters);
* ``parameters`` -- :meth:`~elastocav.parameters.Parameters.to_dict`;

plus what the model adds (names in :data:`UNITS`). The results provide most of it
(:meth:`elastocav.results.Result.summary`); printed with :func:`elastocav.storage.dumps_json`, the
text is standards-compliant JSON: NaN and infinities are written as ``null``.

Output files (``--out``, ``--plot``, ``--out-dir``) are checked *before* any computation
(:func:`check_output_file`), so a bad path costs nothing and leaves no file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from elastocav import __version__
from elastocav.parameters import Parameters
from elastocav.results import SUMMARY_UNITS
from elastocav.storage import PARAMETER_UNITS, to_json_compatible

__all__ = [
    "UNITS",
    "UsageError",
    "bare_summary",
    "check_output_dir",
    "check_output_file",
    "json_summary",
]


class UsageError(ValueError):
    """A bad command-line value (exit status 2): the message names the option and what is allowed."""


#: Unit of every quantity key the subcommands print beyond the results' own (``"1"``: dimensionless).
UNITS: dict[str, str] = {
    **SUMMARY_UNITS,
    "t_end": "s",
    "n_coarse": "1/um^3",
    "t_bind": "s",
    "R_bind": "um",
    "max_crossings": "1",
    "n_cells": "1",
    "rtol": "1",
    "expected_time": "s",
    "segment_ends": "s",
    "cumulative_densities": "1/um^3",
    "generation_densities": "1/um^3",
    "generation_density_errors": "1",
    "generation_onset_times": "s",
    "generation_completion_times": "s",
    "generation_final_radii": "um",
    "generations_balance_error": "1",
}


def json_summary(command: str, summary: dict, *, preset: str | None, **extra) -> dict:
    """The ``--json`` object of a computing subcommand.

    ``summary`` is a result's :meth:`~elastocav.results.Result.summary` (``model``, ``law``,
    ``version``, ``n``, ``R_mean``, extras, ``units``, ``parameters``); the command adds its name,
    the preset and ``extra`` (with their units from :data:`UNITS`), so the common keys come first.
    """
    summary = dict(summary)
    units = dict(summary.pop("units", {}))
    parameters = summary.pop("parameters")
    data = {
        "command": command,
        "version": summary.pop("version", __version__),
        "model": summary.pop("model"),
        "law": summary.pop("law"),
        "preset": preset,
        "n": summary.pop("n", None),
        "R_mean": summary.pop("R_mean", None),
        **summary,
        **extra,
    }
    for key in data:
        if key not in units and key in UNITS:
            units[key] = UNITS[key]
    if "parameters" not in units:
        units["parameters"] = dict(PARAMETER_UNITS)
    data["units"] = units
    data["parameters"] = parameters
    return to_json_compatible(data)


def bare_summary(model: str, params: Parameters, **quantities) -> dict:
    """A summary in the :meth:`~elastocav.results.Result.summary` shape for a command without a
    result object (the theory's n = 0 when nothing cavitates, a scene run)."""
    return {
        "model": model,
        "law": params.pressure_law,
        "version": __version__,
        **quantities,
        "units": {"parameters": dict(PARAMETER_UNITS)},
        "parameters": params.to_dict(),
    }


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
