"""The split 3D loop (state / dynamics / steppers / loop / observers) reproduces the monolithic one.

``data/loop_identity_5ce469a.npz`` holds every array of a result (radii, cavitation times, field
snapshots, nucleation times) and the step diagnostics of each scene below, computed by the
monolithic ``simulate_droplets`` on main at commit 5ce469a (before the split), on the machine of
2026-12-17, with

    git worktree add /tmp/old5 5ce469a      # the code that produced them, with its own venv
    git show 87221ba:tests/validation/test_loop_identity.py > ident.py   # the scenes, old API
    /tmp/old5/.venv/bin/python tests/validation/data/dump_loop_identity.py ident.py OUT.npz

On that machine the current code reproduces them **bit for bit**, with numba and with the numpy
fallback (checked 2026-12-17 at main 73b61ab: every array compared with np.array_equal; the same
script run on this file gives the current code's dump).

Why a tolerance and not the SHA-256 digests this file used to pin: bit identity holds only on one
CPU and numpy/scipy build (pocketfft and einsum order their sums by the SIMD width). The digests
recorded on 2026-12-15 on another machine fail here for every scene, although here old and new
code agree to the bit; the 5ce469a code itself moved ``dt_min`` of explicit_sphere by 1.5e-12
relative between the two machines (0.0046988031706334255 there, 0.00469880317062632 here).
RTOL = 1e-9 leaves a factor of ~700 above that round-off, while a change of the arithmetic beyond
a reordering of sums (a different formula, a missing term, another step sequence) moves these
results by far more: a grid spacing changed by 1.7e-7 relative fails three scenes.
The step counts and stop reasons compare exactly.

The scene "fast_point" was dropped when the fast integrator began refusing the point coupling
(issue 10.2); the pinned sphere results are those of the self-only coupling (``sphere_self``), the
default before the overlap correction.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.validation import Box, Droplets, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.nucleation import sample_nucleation

# the default when the references were recorded (named since etd2 became the default and the
# overlap correction went into the sphere coupling)
LIE = SolverConfig(integrator="fast", coupling="sphere_self")


REFERENCE = Path(__file__).parent / "data" / "loop_identity_5ce469a.npz"
ARRAYS = ("radii", "times", "cavitation_times", "fields", "nucleation_times")
STEP_SIZES = ("dt_min", "dt_max", "material_final")
#: see the module docstring: 700x the round-off seen between two machines
RTOL = 1e-9


def _scene(name: str):
    """The result of scenario ``name`` (each a few seconds at most)."""
    fig3 = get_preset("fig3_breakage")
    if name in ("fast_sphere", "explicit_sphere", "explicit_point"):
        integrator, coupling = name.split("_")
        # the pinned sphere results are those of the self-only coupling (the default before the
        # overlap correction, kept as 'sphere_self')
        coupling = "sphere_self" if coupling == "sphere" else coupling
        droplets = sample_droplets(fig3, 60.0, rng=11)
        t_end = 250.0 if integrator == "fast" else 60.0
        return simulate_droplets(
            fig3,
            Box(length=60.0, spacing=6.0),
            droplets,
            t_end=t_end,
            save_times=np.linspace(0, t_end, 11),
            field_times=[t_end / 2],
            config=SolverConfig(integrator=integrator, coupling=coupling),
        )
    if name == "fast_periodic_max_steps":
        droplets = sample_droplets(fig3, 48.0, rng=2)
        return simulate_droplets(
            fig3,
            Box(length=48.0, spacing=4.0, periodic=True),
            droplets,
            t_end=fig3.t_final,
            max_steps=300,
            config=LIE,
        )
    if name == "neo_hookean":
        nh = get_preset("fig3_neo_hookean")
        return simulate_droplets(
            nh,
            Box(length=100.0, spacing=5.0),
            sample_droplets(nh, 100.0, rng=4),
            t_end=300.0,
            config=LIE,
        )
    if name == "nucleation":
        p = get_preset("si_nucleation_breakage")
        events = sample_nucleation(p, 40.0, rate=0.5, t_end=60.0, rng=3)
        none = Droplets(positions=np.zeros((0, 3)), thresholds=np.zeros(0))
        return simulate_droplets(
            p,
            Box(length=40.0, spacing=5.0),
            none,
            t_end=60.0,
            nucleation=events,
            save_times=np.linspace(0, 60.0, 11),
            config=LIE,
        )
    raise KeyError(name)


SCENES = (
    "fast_sphere",
    "explicit_sphere",
    "explicit_point",
    "fast_periodic_max_steps",
    "neo_hookean",
    "nucleation",
)


@pytest.fixture(scope="module")
def reference():
    with np.load(REFERENCE) as data:
        return {key: data[key] for key in data.files}


@pytest.mark.parametrize("name", SCENES)
def test_split_loop_reproduces_the_monolithic_one(name, reference):
    res = _scene(name)
    d = res.diagnostics
    assert d["steps"] == int(reference[f"{name}/steps"])
    assert d["stop_reason"] == str(reference[f"{name}/stop_reason"])
    for key in ARRAYS:
        np.testing.assert_allclose(
            np.asarray(getattr(res, key), dtype=float),
            reference[f"{name}/{key}"],
            rtol=RTOL,
            atol=0.0,
            equal_nan=True,
            err_msg=f"{name}: {key}",
        )
    for key in STEP_SIZES:
        np.testing.assert_allclose(d[key], reference[f"{name}/{key}"], rtol=RTOL, err_msg=key)
