"""Mutation check: how strong is the test suite against hand-made physics mutations?

Each entry of :data:`MUTATIONS` replaces one exact piece of source (it must occur exactly once) in a
temporary copy of the working tree, and runs the tests that should notice (``-x``: the first failure
kills it). A mutation the tests do not notice *survives*: the suite cannot tell that physics apart
from the paper's. The copy is importable as ``elastocav`` through the pyproject's package-dir map
(symlinks in the copy, first on PYTHONPATH), so the installed checkout is never touched.

Run: ``python bench/mutations.py [NAME ...]`` (prints a Markdown table; a few minutes on 2 cores).
The record of the last run is bench/mutations.md. tests/test_mutations.py checks that every pattern
still occurs exactly once (quick) and, marked slow, that every mutation is killed.

Before issue 12 the first four survived (the 0.9 R_cav criterion was caught only by a docstring
golden).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

__all__ = ["MUTATIONS", "Mutation", "apply", "main", "run_mutation"]


@dataclass(frozen=True)
class Mutation:
    """One hand-made change of the physics, and the tests that should notice it."""

    name: str
    path: str
    """File, relative to the repository root."""
    old: str
    """Exact source text (occurs once in the file)."""
    new: str
    tests: tuple[str, ...]
    """pytest arguments (files or node ids), the targeted tests first."""
    why: str
    """What the mutation means physically."""


MUTATIONS: tuple[Mutation, ...] = (
    Mutation(
        "3d-linearised-c_eq",
        "validation/dynamics.py",
        "c_eq = equilibrium_concentration(material.pressure(R, thresholds), c_sat, params.c_in_kT)",
        "c_eq = c_sat * (1.0 + material.pressure(R, thresholds) / params.c_in_kT)",
        (
            "tests/validation/test_dynamics.py::test_3d_run_relaxes_to_the_equilibrium_of_eq_phi_eq",
            "tests/validation/test_dynamics.py",
            "tests/validation/test_solver.py",
        ),
        "Eq. [Phi_eq] linearised in the 3D model (Fig. 3 scene: <R> -5.7 %)",
    ),
    Mutation(
        "cdf-off-by-one",
        "elastocav/materials/base.py",
        "return np.clip((x - self.low) / self.width, 0.0, 1.0)",
        "return np.clip((x - self.low) / self.width + 1.0, 0.0, 1.0)",
        ("tests/theory/test_density.py",),
        "the threshold CDF (materials, behind cumulative_threshold_distribution) shifted by one",
    ),
    Mutation(
        "R_final_approx-dc",
        "theory/density.py",
        "R_final_approx=float(sphere_radius(params.delta_c / (n * params.c_in))),",
        "R_final_approx=float(sphere_radius(params.delta_c / (3.0 * n * params.c_in))),",
        ("tests/theory/test_density.py",),
        "the paper's V = delta_c/(n c_in) radius with delta_c instead of 3 delta_c",
    ),
    Mutation(
        "reduced-break-at-0.9-R_cav",
        "reduced/stepper.py",
        "if not state.cavitated and R > p.R_cav:",
        "if not state.cavitated and R > 0.9 * p.R_cav:",
        ("tests/reduced/test_cell_model.py", "tests/reduced/test_density_dynamic.py"),
        "the cell model's mesh breaks at 0.9 R_cav instead of R_cav",
    ),
    Mutation(
        "t_bar-sign",
        "theory/density.py",
        '* np.expm1(-(law["P_cav_min"] + law["eta_over_m"] * n) / params.c_in_kT)',
        '* np.expm1(-(law["P_cav_min"] - law["eta_over_m"] * n) / params.c_in_kT)',
        ("tests/theory/test_density.py",),
        "Eq. [bar_t] with the n-th threshold below P_cav_min",
    ),
    Mutation(
        "profile-half-source",
        "theory/density.py",
        "shape = (R_cav**2 - r**2) + 2.0 * L**3 * (1.0 / R_cav - 1.0 / r)",
        "shape = (R_cav**2 - r**2) + 1.0 * L**3 * (1.0 / R_cav - 1.0 / r)",
        ("tests/theory/test_density.py", "tests/theory/test_symbolic.py"),
        "Eq. [phi_of_r] with alpha L^3/(6D) instead of alpha L^3/(3D)",
    ),
    Mutation(
        "threshold-bound-x10",
        "theory/density.py",
        "n_threshold = (g_max - a.P_cav_min) / a.eta_over_m",
        "n_threshold = 10.0 * (g_max - a.P_cav_min) / a.eta_over_m",
        ("tests/theory/test_density.py", "tests/test_extremes.py"),
        "the bound on n ten times too loose",
    ),
    Mutation(
        "3d-implicit-exchange-sign",
        "validation/dynamics.py",
        "+ theta * conductance * dt * dc_dV / c_in",
        "- theta * conductance * dt * dc_dV / c_in",
        ("tests/validation/test_dynamics.py", "tests/validation/test_time_convergence.py"),
        "the fast integrator's implicit exchange with the wrong sign",
    ),
    Mutation(
        "reduced-broken-pressure-P_cav",
        "reduced/dynamics.py",
        "P = material.broken_pressure(R, P_cav) if cavitated else material.intact_pressure(R, P_cav)",
        "P = material.intact_pressure(R, P_cav)",
        ("tests/reduced/test_cell_model.py",),
        "a broken droplet keeps the intact (ramp) pressure instead of P_inf",
    ),
    Mutation(
        "c0-gamma",
        "elastocav/parameters.py",
        "-math.expm1(-2.0 * GAMMA_MEASURED / (R_NUC_PAPER * _C_IN_KT_PAPER))",
        "-math.expm1(-1.0 * GAMMA_MEASURED / (R_NUC_PAPER * _C_IN_KT_PAPER))",
        ("tests/test_parameters.py",),
        "c0 from R_nuc = gamma/g instead of 2 gamma/g",
    ),
)


def apply(mutation: Mutation, root: Path) -> None:
    """Apply ``mutation`` to the tree at ``root``; ValueError unless the pattern occurs exactly once."""
    path = root / mutation.path
    text = path.read_text()
    count = text.count(mutation.old)
    if count != 1:
        raise ValueError(
            f"mutation {mutation.name}: pattern occurs {count} times in {mutation.path} (must be 1); "
            "update bench/mutations.py after the refactor"
        )
    path.write_text(text.replace(mutation.old, mutation.new))


def _copy_tree(dest: Path) -> None:
    """Tracked and untracked-but-not-ignored files, plus package symlinks for the package-dir map."""
    files = subprocess.run(
        ["git", "ls-files", "-co", "--exclude-standard", "-z"],
        cwd=ROOT,
        check=True,
        capture_output=True,
    ).stdout.split(b"\0")
    for name in filter(None, files):
        src = ROOT / name.decode()
        if src.is_file():
            target = dest / name.decode()
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target)
    package_dir = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"][
        "package-dir"
    ]
    for package, folder in package_dir.items():
        link = dest.joinpath(*package.split("."))
        if link != dest / folder and not link.exists():
            link.symlink_to(dest / folder, target_is_directory=True)


def _env(copy: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(copy) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _check_import(copy: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-c", "import elastocav.theory as t; print(t.__file__)"],
        cwd=copy,
        env=_env(copy),
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    if not Path(out).resolve().is_relative_to(copy.resolve()):
        raise RuntimeError(f"the copy is not what gets imported ({out}); the check would be void")


def _pytest(copy: Path, tests: tuple[str, ...], timeout: float) -> tuple[int, str]:
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:randomly", "-m", "not slow"]
    try:
        proc = subprocess.run(
            [*cmd, *tests],
            cwd=copy,
            env=_env(copy),
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return -1, "timeout"
    failed = [line for line in proc.stdout.splitlines() if line.startswith(("FAILED", "ERROR"))]
    return proc.returncode, (failed[0].split(" - ")[0].split(" ", 1)[-1] if failed else "")


def run_mutation(mutation: Mutation, timeout: float = 900.0) -> dict[str, object]:
    """Run one mutation in a fresh copy: ``{"name", "status", "by", "seconds"}``.

    status: ``killed`` (a test failed), ``survived`` (all passed), or ``error`` (pytest could not
    run them, e.g. a collection error -- which counts as killed only if the baseline collects).
    """
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="elastocav-mutant-") as tmp:
        copy = Path(tmp)
        _copy_tree(copy)
        _check_import(copy)
        apply(mutation, copy)
        code, first = _pytest(copy, mutation.tests, timeout)
    status = {0: "survived", 1: "killed"}.get(code, "error")
    return {
        "name": mutation.name,
        "status": status,
        "by": first,
        "seconds": time.perf_counter() - start,
    }


def _baseline(mutations, timeout: float) -> None:
    """The targeted tests must pass on the unmutated copy, or a kill would mean nothing."""
    targeted = tuple(dict.fromkeys(m.tests[0] for m in mutations))
    with tempfile.TemporaryDirectory(prefix="elastocav-baseline-") as tmp:
        copy = Path(tmp)
        _copy_tree(copy)
        _check_import(copy)
        code, first = _pytest(copy, targeted, timeout)
    if code != 0:
        raise RuntimeError(f"baseline fails ({first or code}): fix the suite before measuring it")


def main(argv: list[str] | None = None) -> int:
    names = set(argv if argv is not None else sys.argv[1:])
    chosen = [m for m in MUTATIONS if not names or m.name in names]
    _baseline(chosen, 900.0)
    print("| mutation | meaning | tests | result | first failing test | time (s) |")
    print("|---|---|---|---|---|---|")
    survivors = 0
    for m in chosen:
        r = run_mutation(m)
        survivors += r["status"] != "killed"
        print(
            f"| {m.name} | {m.why} | {', '.join(m.tests)} | {r['status']} | {r['by']} "
            f"| {r['seconds']:.0f} |",
            flush=True,
        )
    print(f"\n{len(chosen) - survivors} of {len(chosen)} killed.")
    return 1 if survivors else 0


if __name__ == "__main__":
    raise SystemExit(main())
