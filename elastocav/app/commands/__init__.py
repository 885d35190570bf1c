"""The subcommands of ``elastocav``: one module each, with ``add_parser(subparsers)`` and ``run(args)``.

Adding a subcommand is one new module here plus its entry in :data:`COMMANDS`.
"""

from __future__ import annotations

from elastocav.app.commands import density, figures, reduced, run, simulate

__all__ = ["COMMANDS"]

#: The subcommands in the order ``elastocav --help`` lists them.
COMMANDS = (density, reduced, simulate, run, figures)
