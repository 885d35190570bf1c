"""The ``elastocav`` command line.

``elastocav density`` prints the SI theory's prediction (density n of cavitated droplets and what
follows from it) for a preset with optional overrides, as a table or as JSON, and can save a plot.
``elastocav reduced`` runs the radial cell model, ``elastocav simulate`` the 3D solver,
``elastocav run`` a scene with the cheapest model that meets its accuracy, and
``elastocav figures`` regenerates the paper's figures. Each subcommand lives in
:mod:`elastocav.app.commands`; the options they share in :mod:`elastocav.app.options`.

Errors are one line on stderr naming the bad thing and what is allowed, without a traceback
(``ELASTOCAV_DEBUG=1`` shows it): exit status 2 for a bad input (a usage error, as argparse's),
1 for a computation that failed, 130 after Ctrl-C; no output file is written in any of these cases.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import traceback
import warnings

from elastocav import __version__
from elastocav.app import interrupts
from elastocav.app.commands import COMMANDS

__all__ = ["EXIT_FAILURE", "EXIT_INTERRUPTED", "EXIT_USAGE", "build_parser", "main"]

EXIT_USAGE = 2
EXIT_FAILURE = 1
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what a shell reports for Ctrl-C


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (the usage is one ``--help`` away)."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``elastocav`` command."""
    parser = _Parser(
        prog="elastocav", description=__doc__.splitlines()[0].strip("`. "), allow_abbrev=False
    )
    parser.add_argument("--version", action="version", version=f"elastocav {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return text


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``elastocav`` command; returns the exit status.

    The one place where errors become messages: ValueError (bad parameters, scenes, options) ->
    exit 2; KeyboardInterrupt -> exit 130; any other exception of a computation -> exit 1.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as done:  # --help, --version (0) or a usage error (2, already printed)
        return int(done.code or 0)
    prog = f"elastocav {args.command}"
    try:
        # a model's warnings are one line each after a result, and dropped after an error
        # (whose one line says what went wrong)
        with warnings.catch_warnings(record=True) as caught, interrupts.watching():
            warnings.simplefilter("default")
            status = args.func(args)
            interrupts.raise_if_interrupted()  # a model swallowed Ctrl-C: its result is not final
        for message in dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught):
            print(f"{prog}: warning: {' '.join(message.split())}", file=sys.stderr)
        return status
    except BrokenPipeError:  # the reader went away (`elastocav density | head`): nothing to say
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_FAILURE
    except KeyboardInterrupt as err:
        detail = _one_line(err) if str(err) else "interrupted; no result was written"
        print(f"{prog}: {detail}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as err:
        if not interrupts.interrupted():
            return _failure(prog, err)
        # a model swallowed Ctrl-C and then failed because of it: the interrupt is the cause
        print(f"{prog}: interrupted; no result was written", file=sys.stderr)
        return EXIT_INTERRUPTED


def _failure(prog: str, err: Exception) -> int:
    """Print the one line of a failed command and return its exit status."""
    if os.environ.get("ELASTOCAV_DEBUG"):
        traceback.print_exception(err)
    if isinstance(err, ValueError):  # bad parameters, scenes, options: a usage error
        print(f"{prog}: error: {_one_line(err)}", file=sys.stderr)
        return EXIT_USAGE
    if isinstance(err, MemoryError):
        print(f"{prog}: error: out of memory; allowed: a smaller problem", file=sys.stderr)
        return EXIT_FAILURE
    print(
        f"{prog}: error: {type(err).__name__}: {_one_line(err)}"
        " (ELASTOCAV_DEBUG=1 shows the traceback)",
        file=sys.stderr,
    )
    return EXIT_FAILURE


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
