"""``python -m elastocav``: the ``elastocav`` command (the roof's entry script; nothing imports it)."""

import sys

from elastocav.app.cli import main

sys.exit(main())
