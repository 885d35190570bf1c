"""Exceptions shared by every model: a run that did not reach its end is never a final answer.

Both carry what was computed until the stop (``partial``), so that an interrupt loses no finished
work; callers that want a final result let them propagate (the command line maps them to exit codes).
"""

from __future__ import annotations

__all__ = ["RunIncomplete", "RunInterrupted"]


class _Unfinished:
    """Mixin: the partial result and how far the run got."""

    def __init__(self, message: str, *, partial=None, t: float | None = None, t_end=None):
        super().__init__(message)
        self.partial = partial
        """What the run computed until it stopped (a result object of the model), or None."""
        self.t = t
        """Time (s) reached."""
        self.t_end = t_end
        """Time (s) the run should have reached."""


class RunInterrupted(_Unfinished, KeyboardInterrupt):
    """Ctrl-C (SIGINT) during a run. A KeyboardInterrupt, so generic ``except Exception`` lets it pass."""


class RunIncomplete(_Unfinished, RuntimeError):
    """A run stopped before its end for a numerical reason (e.g. step size underflow)."""
