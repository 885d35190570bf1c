"""Nucleation during a run (SI "Numerical Simulations with Nucleation", Fig. Supp_nucleation)."""

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.validation import Box, Droplets, SolverConfig, simulate_droplets
from elastocav.validation.nucleation import sample_nucleation

PARAMS = get_preset("si_nucleation_breakage")
NONE = Droplets(positions=np.zeros((0, 3)), thresholds=np.zeros(0))


def test_nucleation_counts_are_poisson_with_mean_rate_times_t():
    """N(t) of a Poisson process of rate r is Poisson(r t): mean r t and variance r t."""
    counts = np.array(
        [len(sample_nucleation(PARAMS, 40.0, rate=0.5, t_end=100.0, rng=s)) for s in range(200)]
    )
    # mean of 200 counts with variance 50: standard error 0.5; 4 standard errors (seeded draw)
    assert abs(counts.mean() - 50.0) < 2.0
    # sample variance of 200 Poisson(50) counts: relative standard error sqrt(2/199) ~ 0.1
    assert counts.var(ddof=1) / counts.mean() == pytest.approx(1.0, abs=0.4)
    ev = sample_nucleation(PARAMS, 40.0, rate=0.5, t_end=853.0, rng=1)
    # one draw of Poisson(426.5): standard deviation 20.7; 4 of them
    assert abs(len(ev) - 426.5) < 4 * 20.7
    assert (np.diff(ev.times) >= 0).all() and (ev.positions >= 0).all()
    assert (ev.positions < 40.0).all() and ev.radius == pytest.approx(PARAMS.ell / 2)
    assert (ev.thresholds >= PARAMS.P_cav_min).all()
    assert (ev.thresholds <= PARAMS.P_cav_min + PARAMS.eta).all()
    # the events before t do not depend on t_end (exponential gaps drawn in fixed blocks)
    short = sample_nucleation(PARAMS, 40.0, rate=0.5, t_end=300.0, rng=1)
    np.testing.assert_array_equal(short.times, ev.times[ev.times <= 300.0])
    np.testing.assert_array_equal(short.positions, ev.positions[ev.times <= 300.0])


def run(events, t_end, **config):
    return simulate_droplets(
        PARAMS,
        Box(length=40.0, spacing=5.0),
        NONE,
        t_end=t_end,
        nucleation=events,
        save_times=np.linspace(0, t_end, 11),
        config=SolverConfig(**config),
    )


def test_nucleation_is_seeded_independent_of_dt_and_conserves_material():
    events = sample_nucleation(PARAMS, 40.0, rate=0.5, t_end=60.0, rng=3)
    a = run(events, 60.0)
    b = run(sample_nucleation(PARAMS, 40.0, rate=0.5, t_end=60.0, rng=events.seed), 60.0)
    np.testing.assert_array_equal(a.radii, b.radii)  # same seed, same run
    assert a.diagnostics["nucleation_seed"] == events.seed
    assert a.diagnostics["nucleated"] == len(events) == len(a.thresholds)
    np.testing.assert_array_equal(a.nucleation_times, events.times)
    # the 1e-10: the new droplet's material comes out of the field through its kernel
    assert a.diagnostics["conservation_error"] < 1e-10
    # padding: radius 0 before the nucleation time, R >= the initial radius after it
    for k, t in enumerate(a.times):
        born = a.nucleation_times <= t
        assert (a.radii[k, ~born] == 0).all() and (a.radii[k, born] > 0).all()
    # the events do not depend on the step: a coarser step control nucleates the same droplets
    c = run(events, 60.0, dt_max=0.5, growth_tolerance=0.04)
    np.testing.assert_array_equal(c.nucleation_times, a.nucleation_times)
    assert c.diagnostics["nucleated"] == a.diagnostics["nucleated"]


@pytest.mark.parametrize("integrator", ["explicit", "fast"])
def test_nucleation_on_top_of_initial_droplets(integrator):
    from elastocav.validation import sample_droplets

    droplets = sample_droplets(PARAMS, 30.0, rng=2, count=3)
    events = sample_nucleation(PARAMS, 30.0, rate=1.0, t_end=4.0, rng=4)
    res = simulate_droplets(
        PARAMS,
        Box(length=30.0, spacing=5.0),
        droplets,
        t_end=4.0,
        nucleation=events,
        config=SolverConfig(integrator=integrator),
    )
    assert len(res.thresholds) == 3 + len(events)
    assert np.isnan(res.nucleation_times[:3]).all()
    assert res.diagnostics["conservation_error"] < 1e-10  # as above
    assert res.diagnostics["stop_reason"] == "t_end"


def test_breakage_keeps_late_droplets_at_mesh_size_neo_hookean_lets_them_grow():
    """SI: with Neo-Hookean the new droplets grow freely (wide range of final radii); with
    Breakage most get stuck at mesh size. 40 um box, no initial droplets, p_nuc = 0.1 1/s over the
    quench (88 droplets), growth tolerance 0.05 (qualitative statement; keeps the test short).

    Measured: Neo-Hookean 86 of 88 above 5 ell, 70 cavitated, R from 0.85 to 2.0 um (10-90 %:
    0.85-1.72); Breakage 2 cavitated, 79 of 88 below 5 ell (median R = 0.20 um, on the ramp)."""
    out = {}
    for name in ("si_nucleation_neo_hookean", "si_nucleation_breakage"):
        p = get_preset(name)
        events = sample_nucleation(p, 40.0, rate=0.1, t_end=p.t_final, rng=7)
        res = simulate_droplets(
            p,
            Box(length=40.0, spacing=5.0),
            NONE,
            t_end=p.t_final,
            nucleation=events,
            save_times=[p.t_final],
            config=SolverConfig(growth_tolerance=0.05),
        )
        assert res.diagnostics["conservation_error"] < 1e-10
        out[name] = res.final_radii / p.ell
    nh, br = out["si_nucleation_neo_hookean"], out["si_nucleation_breakage"]
    # "most": more than 3/4 (measured 98 % grow for NH, 90 % stay for BR)
    assert (nh > 5).mean() > 0.75
    assert (br < 5).mean() > 0.75
    assert np.quantile(nh, 0.9) / np.quantile(nh, 0.1) > 1.5  # wide range (measured 2.0)


@pytest.mark.parametrize("integrator", ["fast", "etd2"])
def test_checkpoint_resume_with_nucleation_gives_the_uninterrupted_answer(tmp_path, integrator):
    # 13 events; fast: 746 steps
    events = sample_nucleation(PARAMS, 30.0, rate=1.0, t_end=10.0, rng=5)
    kwargs = dict(
        t_end=10.0,
        nucleation=events,
        save_times=np.linspace(0, 10.0, 5),
        config=SolverConfig(integrator=integrator),
    )
    box = Box(length=30.0, spacing=5.0)
    full = simulate_droplets(PARAMS, box, NONE, **kwargs)
    ckpt = tmp_path / "ckpt.h5"
    half = full.diagnostics["steps"] // 2
    part = simulate_droplets(
        PARAMS, box, NONE, checkpoint=ckpt, checkpoint_every=20, max_steps=half, **kwargs
    )
    assert 0 < part.diagnostics["nucleated"] < full.diagnostics["nucleated"]
    resumed = simulate_droplets(PARAMS, box, NONE, checkpoint=ckpt, resume=True, **kwargs)
    assert resumed.diagnostics["nucleated"] == full.diagnostics["nucleated"] == len(events)
    # 1e-12: the resumed run repeats the uninterrupted arithmetic (as in test_solver)
    np.testing.assert_allclose(resumed.radii, full.radii, rtol=1e-12)
    assert resumed.diagnostics["conservation_error"] < 1e-10
