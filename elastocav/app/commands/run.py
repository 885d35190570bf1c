"""``elastocav run``: run a scene (TOML) with the cheapest model that meets its accuracy."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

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
        "run", help="run a scene (TOML) with the cheapest model that meets its accuracy"
    )
    parser.add_argument(
        "scene",
        nargs="?",
        type=Path,
        default=None,
        help="scene file (default: the built-in Fig. 2 Breakage scene)",
    )
    parser.add_argument(
        "--model", choices=["theory", "reduced", "3d"], default=None, help="force a model"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("elastocav-run.h5"),
        help="HDF5 output (default elastocav-run.h5)",
    )
    parser.set_defaults(func=run)
    return parser


def run(args: argparse.Namespace) -> int:
    """Execute ``elastocav run``; returns the exit status (0 on success, 2: bad scene)."""
    # lazy: the runner (and through it the models) loads only when this subcommand runs
    from elastocav.app.runner import Model, run_scene
    from elastocav.app.scene import SceneError, load_scene, parse_scene

    try:
        scene = (
            load_scene(args.scene)
            if args.scene is not None
            else parse_scene(DEFAULT_SCENE, name="default")
        )
        result = run_scene(scene, forced=None if args.model is None else Model(args.model))
    except SceneError as err:
        print(f"elastocav run: {err}", file=sys.stderr)
        return 2
    h5 = result.save(args.out)
    png = result.plot(args.out.with_suffix(".png"))
    summary = result.summary()
    if args.json:
        print(json.dumps({**summary, "output": str(h5), "plot": None if png is None else str(png)}))
        return 0
    print(result.report(output=h5, plot=png))
    return 0
