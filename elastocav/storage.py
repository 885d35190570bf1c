"""Writing results so that a crash or an interrupt never leaves a half-written file.

Every writer here writes to a temporary file in the target's folder and renames it into place with
``os.replace`` (atomic on POSIX and Windows), so a reader sees either the old file or the complete
new one. HDF5 files carry the parameters both as one JSON attribute (exact round trip) and as one
attribute per parameter in the group ``parameters`` (readable with any HDF5 tool).

JSON is written standards-compliant (RFC 8259): :func:`to_json_compatible` turns numpy values into
Python ones and NaN/infinities into ``null`` (Python's ``json`` would write the non-standard tokens
``NaN``/``Infinity``, which other readers reject); :func:`dumps_json` and :func:`write_json_atomic`
use it and refuse anything else that is not JSON (``allow_nan=False``). Every JSON writer and
``--json`` printer of the package goes through them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import glob
import json
import math
import os
import re
import subprocess
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

import numpy as np

from elastocav.parameters import Parameters

__all__ = [
    "PARAMETER_UNITS",
    "atomic_path",
    "dumps_json",
    "git_commit",
    "read_parameters",
    "remove_stale_temporaries",
    "savefig_atomic",
    "to_json_compatible",
    "write_hdf5_atomic",
    "write_json_atomic",
    "write_parameters",
    "write_text_atomic",
]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[str]:
    """Yield a temporary path next to ``path``; on success rename it to ``path``, else delete it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # the writer's pid in the name lets remove_stale_temporaries tell a killed writer's leftovers
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.stem}.{os.getpid()}.", suffix=f".tmp{path.suffix}"
    )
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; results get the usual permissions
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def remove_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Delete the temporaries of :func:`atomic_path` for ``path`` whose writer no longer runs.

    A writer killed mid-write (SIGKILL, power loss) cannot remove its temporary; the next run that
    writes ``path`` (e.g. a resumed simulation) calls this. A temporary is stale when the process
    named in it has ended, or when its name carries no pid (written before pids were recorded).

    Returns:
        The paths removed.
    """
    path = Path(path)
    removed = []
    # mkstemp's random part has no dots, so a temporary of another target never matches
    name = re.compile(
        rf"\.{re.escape(path.stem)}\.(?:(?P<pid>\d+)\.)?[^.]+\.tmp{re.escape(path.suffix)}"
    )
    for tmp in path.parent.glob(f".{glob.escape(path.stem)}.*.tmp{glob.escape(path.suffix)}"):
        match = name.fullmatch(tmp.name)
        if match is None or (match["pid"] and _process_alive(int(match["pid"]))):
            continue
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
            removed.append(tmp)
    return removed


def _process_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # exists, owned by someone else
        return True
    return True


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_path(path) as tmp, open(tmp, "w") as handle:
        handle.write(text)
    return Path(path)


def to_json_compatible(value):
    """``value`` with only JSON types: NaN and infinities become ``None`` (JSON ``null``).

    Converts recursively: mappings (keys to ``str``), lists/tuples/arrays (to lists), numpy scalars,
    enums (their value), paths (``str``), dataclass instances (their fields) and objects with a
    ``to_dict()`` method (e.g. :class:`~elastocav.parameters.Parameters`).

    Raises:
        TypeError: for anything else (naming its type), so that nothing is written half-converted.
    """
    if value is None or isinstance(value, (str, bool)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {str(k): to_json_compatible(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json_compatible(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json_compatible(value.tolist())
    if isinstance(value, enum.Enum):
        return to_json_compatible(value.value)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if hasattr(value, "to_dict"):
        return to_json_compatible(value.to_dict())
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return to_json_compatible(
            {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
        )
    raise TypeError(f"not JSON-able: {type(value).__name__} ({value!r:.80})")


def dumps_json(value, **kwargs) -> str:
    """``json.dumps`` of :func:`to_json_compatible` (``value``); never writes NaN or Infinity."""
    return json.dumps(to_json_compatible(value), allow_nan=False, **kwargs)


def write_json_atomic(path: str | os.PathLike, value, *, indent: int | None = 1, **kwargs) -> Path:
    """Write ``value`` as standards-compliant JSON (see :func:`dumps_json`) to ``path`` atomically."""
    return write_text_atomic(path, dumps_json(value, indent=indent, **kwargs))


def write_hdf5_atomic(path: str | os.PathLike, writer: Callable) -> Path:
    """Call ``writer(h5file)`` on a new HDF5 file and put it at ``path`` atomically."""
    import h5py

    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w") as h5:
            writer(h5)
    return Path(path)


def savefig_atomic(fig, path: str | os.PathLike, **kwargs) -> Path:
    """``fig.savefig`` to ``path`` atomically (the format follows the suffix of ``path``)."""
    fmt = Path(path).suffix.lstrip(".") or None
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)
    return Path(path)


#: Units of the parameters (the docstrings of :class:`~elastocav.parameters.Parameters`), written
#: as the JSON attribute ``units`` of the HDF5 group ``parameters``; ``rate_changes`` holds pairs
#: (switch time in s, rate in 1/(s nu)).
PARAMETER_UNITS = {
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


def write_parameters(h5obj, params: Parameters) -> None:
    """Store ``params`` on an HDF5 file or group: JSON attribute plus a ``parameters`` group
    (one attribute per parameter and the JSON attribute ``units``, see :data:`PARAMETER_UNITS`)."""
    data = params.to_dict()
    h5obj.attrs["parameters_json"] = dumps_json(data)
    group = h5obj.create_group("parameters")
    for key, value in data.items():
        group.attrs[key] = dumps_json(value) if isinstance(value, list) else value
    group.attrs["units"] = dumps_json({k: u for k, u in PARAMETER_UNITS.items() if k in data})


def read_parameters(h5obj) -> Parameters:
    """Inverse of :func:`write_parameters`."""
    return Parameters.from_dict(json.loads(h5obj.attrs["parameters_json"]))


def git_commit(folder: str | os.PathLike) -> str:
    """HEAD of the git checkout that holds ``folder`` ("unknown" outside git or without git): the
    provenance that generated data files record."""
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=folder, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
