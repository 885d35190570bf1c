"""The ``elastocav reduced`` hook: parser, JSON output, HDF5 output, errors."""

import argparse
import json

import pytest

from elastocav.app.commands.reduced import add_parser
from elastocav.reduced import CellResult


def _parse(argv):
    parser = argparse.ArgumentParser(prog="elastocav")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["reduced", *argv])


def test_cell_run_prints_json_and_saves_hdf5(tmp_path, capsys):
    out = tmp_path / "cell.h5"
    args = _parse(
        [
            "--preset",
            "fig3_breakage",
            "--n",
            "4e-6",
            "--alpha",
            "3e-5",
            "--json",
            "--n-cells",
            "12",
            "--rtol",
            "1e-2",
            "--out",
            str(out),
            "--no-progress",
        ]
    )
    assert args.func(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n"] == 4e-6
    assert data["parameters"]["alpha"] == 3e-5
    assert data["balance_error"] < 1e-10
    saved = CellResult.load(out)
    assert saved.params.alpha == 3e-5 and saved.n == 4e-6


def test_density_solve_prints_a_table(capsys):
    args = _parse(["--n-cells", "8", "--rtol", "3e-2"])
    assert args.func(args) == 0
    text = capsys.readouterr().out
    assert "n_error" in text and "max_crossings" in text


def test_bad_output_name_is_refused():
    args = _parse(["--n", "1e-5", "--out", "cell.txt", "--no-progress"])
    with pytest.raises(ValueError, match="--out"):
        args.func(args)


def test_generations_are_added_to_the_json(capsys):
    args = _parse(
        [
            "--preset",
            "fig5_double_quench",
            "--generations",
            "--sharing",
            "volume",
            "--json",
            "--n-cells",
            "8",
            "--rtol",
            "3e-2",
            "--no-progress",
        ]
    )
    assert args.func(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["sharing"] == "volume"
    assert data["generation_segments"] == [0, 1]
    assert len(data["generation_final_radii"]) == len(data["generation_densities"]) == 2
    # the last cumulative density is the dynamic density the command solved for (same runs)
    assert data["cumulative_densities"][-1] == data["n"]
    assert (
        data["generations_balance_error"] < 1e-13
    )  # round-off, see tests/reduced/test_generations.py
