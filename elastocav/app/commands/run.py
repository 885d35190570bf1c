"""``elastocav run``: run a scene (TOML) with the cheapest model that meets its accuracy.

``--preset`` replaces the scene's preset (the scene's own values still apply on top of it),
``--accuracy`` the scene's accuracy, and the parameter overrides apply on top of the scene, by the
same stiffness rule as the scene's ``E``.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from elastocav.app.interrupts import raise_if_interrupted
from elastocav.app.options import add_parameter_options, add_progress_option, parameters_from_args
from elastocav.app.output import bare_summary, check_output_file, json_summary
from elastocav.materials import MODELS
from elastocav.storage import dumps_json

__all__ = ["DEFAULT_SCENE", "add_parser", "run"]

#: The built-in scene of ``elastocav run`` without a file: the paper's Fig. 2 Breakage parameters.
DEFAULT_SCENE = {
    "preset": "fig2_breakage",
    "observables": ["density", "final_radius"],
    "accuracy": 0.3,
}


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``run`` subcommand to an ``argparse`` subparsers object and return its parser."""
    parser = subparsers.add_parser(
        "run",
        help="run a scene (TOML) with the cheapest model that meets its accuracy",
        description="Run a scene with the cheapest model that meets its accuracy. --preset "
        "replaces the scene's preset; the parameter overrides apply on top of the scene.",
        allow_abbrev=False,
    )
    parser.add_argument(
        "scene",
        nargs="?",
        type=Path,
        default=None,
        help="scene file (default: the built-in Fig. 2 Breakage scene)",
    )
    parser.add_argument(
        "--accuracy",
        type=float,
        default=None,
        metavar="A",
        help="relative error you can live with, in (0, 1]; replaces the scene's (default scene: 0.3)",
    )
    add_parameter_options(parser)
    parser.add_argument("--model", choices=MODELS, default=None, help="force a solver")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("elastocav-run.h5"),
        metavar="FILE.h5",
        help="HDF5 output, the plot goes next to it as .png (default elastocav-run.h5)",
    )
    add_progress_option(parser)
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute ``elastocav run``; returns the exit status (0 on success)."""
    # lazy: the runner (and through it the models) loads only when this subcommand runs
    from elastocav.app.runner import Model, run_scene
    from elastocav.app.scene import parse_scene, read_scene_data

    check_output_file(args.out, "--out", suffixes=(".h5", ".hdf5"))
    check_output_file(args.out.with_suffix(".png"), "--out (its plot)")
    if args.scene is None:
        data, name = dict(DEFAULT_SCENE), "default"
    else:
        data, name = read_scene_data(args.scene), args.scene.stem
    if args.preset is not None:
        data["preset"] = args.preset
    if args.accuracy is not None:
        data["accuracy"] = args.accuracy  # parse_scene checks it (the scene's key and its range)
    scene = parse_scene(data, name=name)
    scene = dataclasses.replace(scene, params=parameters_from_args(args, base=scene.params))
    forced = None if args.model is None else Model(args.model)
    result = run_scene(scene, forced=forced, progress=args.progress)
    raise_if_interrupted("interrupted; nothing written (rerun to start again)")
    h5 = result.save(args.out)
    try:
        png = result.plot(args.out.with_suffix(".png"))
    except BaseException:
        # the run's files come as a pair or not at all: a Ctrl-C (or a failure) while the plot
        # is drawn (importing matplotlib takes about a second) removes the .h5 just written, so
        # that "interrupted; nothing written" holds (the plot itself is written atomically)
        h5.unlink(missing_ok=True)
        raise
    summary = result.summary()
    if args.json:
        obs = summary["observables"]
        bare = bare_summary(
            summary["model"], scene.params, n=obs.get("density"), R_mean=obs.get("final_radius")
        )
        extra = {k: v for k, v in summary.items() if k != "model"}
        preset = data.get("preset", DEFAULT_SCENE["preset"])
        out = json_summary("run", bare, preset=preset, **extra, out=h5, plot=png)
        print(dumps_json(out))
        return 0
    print(result.report(output=h5, plot=png))
    return 0
