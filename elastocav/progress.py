"""Progress bars with one look for every long computation (a thin wrapper around tqdm).

Every bar shows a description, how far it is, the time spent and the time left, in seconds with one
decimal::

    simulate:  42%|████▏     | 358.2/853.0 s [12.3 s elapsed, ETA 17.0 s]
    sweep:  30%|███       | 3/10 job [4.1 s elapsed, ETA 9.6 s]

Bars are written to stderr and are on by default only when stderr is a terminal (so logs and pipes
stay clean); ``enabled=False`` (the command line's ``--no-progress``) silences them.
"""

from __future__ import annotations

import functools
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tqdm import tqdm

__all__ = ["progress_bar", "progress_enabled"]


def progress_enabled(enabled: bool | None = None) -> bool:
    """Whether to show a bar: ``enabled`` if given, else whether stderr is a terminal."""
    if enabled is not None:
        return bool(enabled)
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())


@functools.cache
def _bar_class() -> type:
    """tqdm with an ``eta`` field: the time left in s with one decimal, ``?`` before any rate.

    Made on the first bar: importing tqdm.auto costs ~40 ms of start-up, which a command that
    only asks :func:`progress_enabled` (``elastocav run`` with the theory) does not need."""
    from tqdm.auto import tqdm

    class _Bar(tqdm):
        @property
        def format_dict(self):
            d = super().format_dict
            rate = d.get("rate") or (d["n"] / d["elapsed"] if d["n"] and d["elapsed"] else None)
            d["eta"] = f"{(d['total'] - d['n']) / rate:.1f} s" if rate and d["total"] else "?"
            return d

    return _Bar


def _format(total: float | None, unit: str) -> str:
    if total is None:
        return "{desc}: {n_fmt} " + unit + " [{elapsed_s:.1f} s elapsed]"
    count = "{n}/{total}" if isinstance(total, int) else "{n:.1f}/{total:.1f}"
    return (
        "{desc}: {percentage:3.0f}%|{bar:10}| "
        + count
        + " "
        + unit
        + " [{elapsed_s:.1f} s elapsed, ETA {eta}]"
    )


def progress_bar(
    total: float | None,
    *,
    description: str,
    unit: str = "s",
    enabled: bool | None = None,
    leave: bool = False,
    initial: float = 0,
) -> tqdm:
    """A tqdm bar in the package's format.

    Args:
        total: the end of the bar: an ``int`` counts items (jobs, cell runs), a ``float`` a
            continuous quantity (simulated time in s); None: unknown, the bar only counts.
        description: what is running (``"simulate"``, ``"dynamic n"``), shown first.
        unit: unit of ``total`` (``"s"`` of simulated time, ``"job"``, ``"cell run"``).
        enabled: True/False to force the bar on/off; None: on when stderr is a terminal.
        leave: keep the finished bar on screen.
        initial: where the bar starts (a resumed run).

    Returns:
        The bar: call ``update(delta)`` (or set ``n`` and ``refresh()``) and ``close()``; it is also
        a context manager.
    """
    return _bar_class()(
        total=total,
        initial=initial,
        desc=description,
        unit=unit,
        leave=leave,
        file=sys.stderr,
        disable=not progress_enabled(enabled),
        bar_format=_format(total, unit),
        dynamic_ncols=True,
    )
