"""Exceptions shared by every model: a run that did not reach its end is never a final answer.

Both carry what was computed until the stop (``partial``), so that an interrupt loses no finished
work; callers that want a final result let them propagate (the command line maps them to exit codes).
"""

from __future__ import annotations

__all__ = ["RunIncomplete", "RunInterrupted", "is_interrupt"]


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


def is_interrupt(err: BaseException) -> bool:
    """Whether ``err`` is Ctrl-C, also where it surfaced as another exception.

    A SIGINT handler runs at the next bytecode Python executes. When that bytecode is a Python
    callback inside a compiled call (numba unpickles a compiled function's constants through
    ``_numba_unpickle``), the ``KeyboardInterrupt`` escapes the callback, and the compiled call
    then reports ``SystemError: ... returned a result with an exception set`` with the interrupt as
    its ``__cause__`` (seen in 1 of 40 SIGALRM-timed interrupts of a 3D run; the rest arrive as
    ``KeyboardInterrupt``). So look through the causes.
    """
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, KeyboardInterrupt):
            return True
        if not isinstance(err, SystemError):
            return False
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return False
