"""elastocav.paper_figures (see the issues that build it)."""
