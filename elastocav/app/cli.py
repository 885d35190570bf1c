"""The ``elastocav`` command line.

``elastocav density`` prints the SI theory's prediction (density n of cavitated droplets and what
follows from it) for a preset with optional overrides, as a table or as JSON, and can save a plot.
``elastocav reduced`` runs the radial cell model, ``elastocav simulate`` the 3D solver,
``elastocav run`` a scene with the cheapest model that meets its accuracy, and
``elastocav figures`` regenerates the paper's figures. Each subcommand lives in
:mod:`elastocav.app.commands`.
"""

from __future__ import annotations

import argparse
import sys

from elastocav.app.commands import COMMANDS

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``elastocav`` command."""
    parser = argparse.ArgumentParser(prog="elastocav", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``elastocav`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as err:
        parser.exit(2, f"elastocav: error: {err}\n")
    return 1  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
