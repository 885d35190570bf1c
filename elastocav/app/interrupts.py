"""Ctrl-C at the command line: remembered even where a model swallows it, so no partial result is
presented as final.

:func:`watching` (used by :func:`elastocav.app.cli.main`) installs a SIGINT handler that records
the interrupt and raises ``KeyboardInterrupt`` as Python's default handler does. A model loop that
catches the interrupt to stop cleanly (and returns its last state) cannot hide it from the command:
the commands call :func:`raise_if_interrupted` before they write or print a result.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = ["interrupted", "raise_if_interrupted", "watching"]

_received = False


def _handler(signum, frame) -> None:
    global _received
    _received = True
    raise KeyboardInterrupt


def interrupted() -> bool:
    """Whether SIGINT arrived since :func:`watching` began."""
    return _received


def raise_if_interrupted(what: str = "") -> None:
    """Raise ``KeyboardInterrupt`` (message ``what``) if SIGINT arrived, however it was handled."""
    if _received:
        raise KeyboardInterrupt(what or "interrupted; no result was written")


@contextlib.contextmanager
def watching() -> Iterator[None]:
    """Record SIGINT for the duration (only in the main thread, where signals are delivered)."""
    global _received
    _received = False
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, _handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    # A watch that ended normally leaves no interrupt behind: a later caller outside any watch
    # (a test, a script calling a command function) must not see a stale Ctrl-C. On an exception
    # the flag stays, so the CLI's handler can still tell that the interrupt was the cause.
    _received = False
