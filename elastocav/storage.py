"""Writing results so that a crash or an interrupt never leaves a half-written file.

Every writer here writes to a temporary file in the target's folder and renames it into place with
``os.replace`` (atomic on POSIX and Windows), so a reader sees either the old file or the complete
new one. HDF5 files carry the parameters both as one JSON attribute (exact round trip) and as one
attribute per parameter in the group ``parameters`` (readable with any HDF5 tool).
"""

from __future__ import annotations

import contextlib
import glob
import json
import os
import re
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from elastocav.parameters import Parameters

__all__ = [
    "atomic_path",
    "read_parameters",
    "remove_stale_temporaries",
    "savefig_atomic",
    "write_hdf5_atomic",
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


def write_parameters(h5obj, params: Parameters) -> None:
    """Store ``params`` on an HDF5 file or group: JSON attribute plus a ``parameters`` group."""
    data = params.to_dict()
    h5obj.attrs["parameters_json"] = json.dumps(data)
    group = h5obj.create_group("parameters")
    for key, value in data.items():
        group.attrs[key] = json.dumps(value) if isinstance(value, list) else value


def read_parameters(h5obj) -> Parameters:
    """Inverse of :func:`write_parameters`."""
    return Parameters.from_dict(json.loads(h5obj.attrs["parameters_json"]))
