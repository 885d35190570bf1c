"""The command line's cache folder: what a command would otherwise recompute on every start.

Two things live there, each keyed so that a stale entry cannot be used: the theory's predictions
at the reference ensemble's design points and the error map's fitted kriging hyperparameters
(:mod:`elastocav.app.error_map`, one file per hash of the package's source; a fit under the hash
of its inputs) and pint's parsed unit definitions (:mod:`elastocav.app.scene`, pint's own
cache, keyed by the hash of its definition files). Deleting the folder costs only time.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CACHE_ENV", "cache_dir"]

#: Environment variable with the cache folder; empty: no cache. Default
#: ``$XDG_CACHE_HOME/elastocav``, else ``~/.cache/elastocav``.
CACHE_ENV = "ELASTOCAV_CACHE_DIR"


def cache_dir() -> Path | None:
    """The cache folder (None: caching switched off with an empty :data:`CACHE_ENV`)."""
    folder = os.environ.get(CACHE_ENV)
    if folder is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        folder = os.path.join(base, "elastocav")
    return Path(folder) if folder else None
