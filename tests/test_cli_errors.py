"""Every bad command-line input of issue 12: one line on stderr naming the bad thing and what is
allowed, exit 2 (usage) or 1 (a computation failed), no traceback, no output file.

Most cases run ``main([...])`` in-process; a fixture replaces every computation by a function that
fails the test, so a case expected to be refused *before* computing proves it is.
"""

import json

import pytest

import elastocav.app.runner
import elastocav.paper_figures
import elastocav.reduced.density
import elastocav.reduced.simulate
import elastocav.theory.density
import elastocav.theory.plots  # imported before the fixture patches what it binds at import
import elastocav.validation
from elastocav.app import sweep
from elastocav.app.cli import main


def _must_not_run(*args, **kwargs):
    raise AssertionError("the computation started before the input was checked")


@pytest.fixture
def no_computation(monkeypatch):
    """Replace every model entry point the subcommands call."""
    for module, name in [
        (elastocav.theory.density, "predict_density"),
        (elastocav.reduced.density, "density_dynamic_details"),
        (elastocav.reduced.simulate, "simulate_cell"),
        (elastocav.validation, "sample_droplets"),
        (elastocav.validation, "simulate_droplets"),
        (elastocav.validation, "sample_nucleation"),
        (elastocav.app.runner, "run_scene"),
        (elastocav.paper_figures, "run_figures"),
    ]:
        monkeypatch.setattr(module, name, _must_not_run)


def _scene(tmp_path, text):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return str(path)


UNWRITABLE = "/proc/elastocav-test.h5"  # /proc takes no new files, not even from root

#: (id, argv builder(tmp_path) -> argv, exit status, words the one line must contain)
REFUSED = [
    # run: scene files
    ("run-missing-scene", lambda t: ["run", str(t / "nonexistent.toml")], 2, ["does not exist"]),
    ("run-directory", lambda t: ["run", str(t)], 2, ["not a file"]),
    ("run-bad-toml", lambda t: ["run", _scene(t, "E = = 3")], 2, ["not valid TOML"]),
    ("run-protocol-5", lambda t: ["run", _scene(t, "protocol = 5")], 2, ["protocol", "table"]),
    ("run-domain-5", lambda t: ["run", _scene(t, "domain = 5")], 2, ["domain", "table"]),
    # output paths of all five subcommands: unwritable, a directory, in a missing folder
    *[
        (f"{cmd}-{opt}-{kind}", builder, 2, [opt, words])
        for cmd, opt, suffix in [
            ("density", "--plot", ".png"),
            ("reduced", "--out", ".h5"),
            ("simulate", "--out", ".h5"),
            ("run", "--out", ".h5"),
        ]
        for kind, builder, words in [
            (
                "unwritable",
                lambda t, cmd=cmd, opt=opt, suffix=suffix: [cmd, opt, UNWRITABLE[:-3] + suffix],
                "not writable",
            ),
            ("directory", lambda t, cmd=cmd, opt=opt: [cmd, opt, str(t)], "allowed"),
            (
                "missing-folder",
                lambda t, cmd=cmd, opt=opt, suffix=suffix: [cmd, opt, str(t / "no" / f"x{suffix}")],
                "does not exist",
            ),
        ]
    ],
    ("reduced-out-suffix", lambda t: ["reduced", "--out", str(t / "x.txt")], 2, ["--out", ".h5"]),
    (
        "figures-out-dir-missing-parent",
        lambda t: ["figures", "--out-dir", str(t / "a" / "b")],
        2,
        ["--out-dir", "does not exist"],
    ),
    (
        "figures-out-dir-is-a-file",
        lambda t: ["figures", "--out-dir", _scene(t, "")],
        2,
        ["--out-dir", "is a file"],
    ),
    ("figures-out-dir-unwritable", lambda t: ["figures", "--out-dir", "/proc/x"], 2, ["--out-dir"]),
    # parameter values
    ("density-negative-alpha", lambda t: ["density", "--alpha", "-1"], 2, ["alpha", "> 0"]),
    ("density-nan", lambda t: ["density", "--m", "nan"], 2, ["--m", "finite"]),
    ("density-bad-number", lambda t: ["density", "--alpha", "fast"], 2, ["--alpha"]),
    ("density-unknown-preset", lambda t: ["density", "--preset", "fig9"], 2, ["--preset"]),
    ("density-unknown-law", lambda t: ["density", "--law", "rubber"], 2, ["--law"]),
    ("density-rate-changes", lambda t: ["density", "--rate-changes", "960"], 2, ["T:ALPHA"]),
    ("density-unknown-option", lambda t: ["density", "--bogus"], 2, ["--bogus"]),
    ("run-unknown-model", lambda t: ["run", "--model", "fem"], 2, ["--model"]),
    # runs that cannot fit or never end: refused with the estimate
    ("simulate-box-1e6", lambda t: ["simulate", "--box", "1e6"], 2, ["GiB", "--box"]),
    (
        "simulate-grid-1e-3",
        lambda t: ["simulate", "--grid-spacing", "1e-3"],
        2,
        ["GiB", "--grid-spacing"],
    ),
    (
        "simulate-nucleation-1e12",
        lambda t: ["simulate", "--nucleation-rate", "1e12"],
        2,
        ["GiB", "nucleated"],
    ),
    ("simulate-t-end-1e12", lambda t: ["simulate", "--t-end", "1e12"], 2, ["--t-end", "steps"]),
    ("simulate-t-end-negative", lambda t: ["simulate", "--t-end", "-5"], 2, ["--t-end"]),
    ("simulate-integrator", lambda t: ["simulate", "--integrator", "rk4"], 2, ["--integrator"]),
    (
        "simulate-error-tolerance",
        lambda t: ["simulate", "--error-tolerance", "-1"],
        2,
        ["--error-tolerance", "> 0"],
    ),
    ("simulate-resume-without-out", lambda t: ["simulate", "--resume"], 2, ["--resume"]),
    ("reduced-n-cells-1e6", lambda t: ["reduced", "--n-cells", "1000000"], 2, ["--n-cells"]),
    ("figures-only-empty", lambda t: ["figures", "--only", ""], 2, ["--only", "names no figure"]),
    ("figures-only-unknown", lambda t: ["figures", "--only", "fig99"], 2, ["fig99", "allowed"]),
    (
        "figures-experiment-missing",
        lambda t: ["figures", "--out-dir", str(t), "--experiment", str(t / "none.csv")],
        2,
        ["--experiment", "does not exist"],
    ),
    (
        "figures-experiment-malformed",
        lambda t: ["figures", "--out-dir", str(t), "--experiment", _scene(t, "a;b\n1;2\n")],
        2,
        ["--experiment", "E_Pa,n_per_um3"],
    ),
    (
        "figures-experiment-one-row",
        lambda t: [
            "figures",
            "--out-dir",
            str(t),
            "--experiment",
            _scene(t, "E_Pa,n_per_um3\n1e5,1e-5\n"),
        ],
        2,
        ["--experiment", "two rows"],
    ),
]


def _check_one_line(err: str, words) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], (word, lines[0])


@pytest.mark.parametrize(
    ("builder", "status", "words"),
    [pytest.param(b, s, w, id=i) for i, b, s, w in REFUSED],
)
def test_bad_input_is_one_line_before_any_computation(
    builder, status, words, tmp_path, capsys, no_computation, monkeypatch
):
    workdir = tmp_path / "work"
    workdir.mkdir()
    monkeypatch.chdir(workdir)  # default outputs (elastocav-run.h5, figures/) would land here
    argv = builder(tmp_path)
    before = set(tmp_path.rglob("*"))
    code = main(argv)
    captured = capsys.readouterr()
    assert code == status, captured.err
    _check_one_line(captured.err, words)
    assert captured.out == ""
    assert set(tmp_path.rglob("*")) == before  # no output file


def test_unreachable_scheduler_fails_fast(tmp_path, capsys, monkeypatch, no_computation):
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT", 2.0)
    code = main(
        [
            "figures",
            "--only",
            "fig1",
            "--out-dir",
            str(tmp_path / "f"),
            "--scheduler",
            "tcp://127.0.0.1:1",
        ]
    )
    assert code == 1
    _check_one_line(capsys.readouterr().err, ["tcp://127.0.0.1:1", "2 s"])
    assert not (tmp_path / "f").exists()


def test_bad_scheduler_address(tmp_path, capsys, no_computation):
    assert main(["figures", "--out-dir", str(tmp_path), "--scheduler", "localhost"]) == 2
    _check_one_line(capsys.readouterr().err, ["scheduler", "tcp://"])


#: Extremes of issue 12 that reach the theory: today a model error (exit 1, one line); once the
#: theory answers them (the reliability work), a correct answer. Either way: no traceback, and an
#: answer is a physical one (0 <= n <= m).
EXTREMES = [
    ["--alpha", "1e308"],
    ["--m", "1e300"],
    ["--eta-over-m", "1e-300"],
    ["--D", "1e-300"],
    ["--R-cav", "1e300"],
]


@pytest.mark.parametrize("option", EXTREMES, ids=[o[0] for o in EXTREMES])
def test_theory_extremes_give_one_line_or_a_physical_answer(option, capsys):
    code = main(["density", "--json", *option])
    captured = capsys.readouterr()
    if code in (0, 3):
        out = json.loads(captured.out, parse_constant=lambda c: 1 / 0)
        assert 0.0 <= out["n"] <= out["parameters"]["m"] * (1 + 1e-12)
    else:
        assert code in (1, 2), captured.err
        assert captured.out == ""
        _check_one_line(captured.err, ["density"])


@pytest.mark.slow  # about 40 s: the cell run creeps to the step-size floor
def test_reduced_step_size_underflow_is_a_failure_not_a_result(tmp_path, capsys):
    out = tmp_path / "cell.h5"
    code = main(["reduced", "--n", "5e-6", "--rtol", "1e-12", "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 1 and captured.out == "" and not out.exists()
    _check_one_line(captured.err, ["step size underflow", "rtol"])
