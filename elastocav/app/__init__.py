"""The roof of elastocav: what a user runs, built on top of the ground and the models.

The package is layered (issue 9, item 4; ``tests/test_layering.py`` keeps it so):

* ground -- the top-level modules of :mod:`elastocav` (parameters, protocols, presets, storage,
  progress, ...) and :mod:`elastocav.materials`: import no model and nothing of the roof;
* models -- :mod:`elastocav.theory` (imports the ground), :mod:`elastocav.reduced` and
  :mod:`elastocav.validation` (import the ground and the theory, never each other);
* roof -- this package (the ``elastocav`` command line :mod:`~elastocav.app.cli` and its
  subcommands :mod:`~elastocav.app.commands`, scenes :mod:`~elastocav.app.scene`, the scene runner
  :mod:`~elastocav.app.runner`, sweeps :mod:`~elastocav.app.sweep`, the parameter-space corners
  :mod:`~elastocav.app.extremes`) and :mod:`elastocav.paper_figures`: they import anything, and
  nothing outside the roof imports them.
"""
