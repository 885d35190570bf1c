"""elastocav.reduced (see the issues that build it)."""
