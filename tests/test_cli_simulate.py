"""The ``simulate`` subcommand hook."""

import argparse
import json

from elastocav.app.commands.simulate import add_parser, run
from elastocav.validation import SimulationResult


def parse(argv):
    parser = argparse.ArgumentParser()
    add_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_simulate_prints_json_and_saves(tmp_path, capsys):
    out = tmp_path / "run.h5"
    args = parse(
        [
            "simulate",
            "--box",
            "40",
            "--grid-spacing",
            "5",
            "--seed",
            "2",
            "--t-end",
            "120",
            "--out",
            str(out),
            "--json",
            "--resume",
        ]
    )
    assert args.func is run
    assert run(args) == 0
    summary = json.loads(capsys.readouterr().out)
    assert set(summary) >= {
        "n",
        "cavitated",
        "R_mean",
        "R_std",
        "conservation_error",
        "steps",
        "wall_time",
    }
    assert summary["conservation_error"] < 1e-10  # exact exchange (see test_solver)
    res = SimulationResult.load(out)
    assert res.diagnostics["seed"] == 2 and res.diagnostics["steps"] == summary["steps"]
    assert not (tmp_path / "run.h5.checkpoint").exists()  # removed after a finished run


def test_simulate_neo_hookean_explicit(capsys):
    args = parse(
        [
            "simulate",
            "--preset",
            "fig3_neo_hookean",
            "--law",
            "neo-hookean",
            "--box",
            "30",
            "--grid-spacing",
            "6",
            "--integrator",
            "explicit",
            "--coupling",
            "point",
            "--t-end",
            "5",
            "--json",
        ]
    )
    assert run(args) == 0
    assert json.loads(capsys.readouterr().out)["steps"] > 0


def test_simulate_with_nucleation(capsys):
    argv = ["simulate", "--box", "30", "--grid-spacing", "5", "--seed", "3", "--t-end", "10"]
    argv += ["--nucleation-rate", "0.5", "--no-initial-droplets", "--json"]
    assert run(parse(argv)) == 0
    summary = json.loads(capsys.readouterr().out)
    # the seed fixes the events: rerunning gives the same count (Poisson(5) here)
    assert summary["nucleated"] == summary["droplets"] > 0
    assert summary["conservation_error"] < 1e-10  # see test_nucleation
    assert run(parse(argv)) == 0
    assert json.loads(capsys.readouterr().out)["nucleated"] == summary["nucleated"]


def test_simulate_step_control_options_reach_the_solver(capsys, monkeypatch):
    """--error-tolerance, --locate-crossings and --error-jump-distance set the SolverConfig fields
    of the same names (the run itself: tests/validation/test_located_crossings.py)."""
    import elastocav.validation

    seen = []
    real = elastocav.validation.simulate_droplets

    def spy(*args, config=None, **kwargs):
        seen.append(config)
        return real(*args, config=config, **kwargs)

    monkeypatch.setattr(elastocav.validation, "simulate_droplets", spy)
    base = ["simulate", "--box", "30", "--grid-spacing", "5", "--t-end", "20", "--json"]
    assert run(parse(base)) == 0
    flags = ["--error-tolerance", "3e-3", "--locate-crossings", "--error-jump-distance"]
    assert run(parse(base + flags)) == 0
    default, chosen = seen
    assert (default.error_tolerance, default.locate_crossings, default.error_jump_distance) == (
        1e-2,
        False,
        False,
    )
    assert (chosen.error_tolerance, chosen.locate_crossings, chosen.error_jump_distance) == (
        3e-3,
        True,
        True,
    )
    capsys.readouterr()
