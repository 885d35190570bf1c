"""elastocav.validation (see the issues that build it)."""
