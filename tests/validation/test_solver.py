"""The 3D solver: conservation, explicit vs fast, the growth law, extremes, storage and resume."""

import math

import numpy as np
import pytest

from elastocav import get_preset
from elastocav.validation import (
    Box,
    Droplets,
    Integrator,
    SimulationResult,
    SolverConfig,
    compute_material,
    sample_droplets,
    simulate_droplets,
)
from elastocav.validation.analysis import DropletStatistics, PairCorrelation, VoronoiVolumes
from tests.extras import require

PARAMS = get_preset("fig3_breakage")


@pytest.fixture(scope="module")
def scene():
    """Fig. 3 parameters, L = 100 um, h = 4 um, fast integrator, whole quench (~3 s)."""
    droplets = sample_droplets(PARAMS, 100.0, rng=3)
    box = Box(length=100.0, spacing=4.0)
    # the field is stored at a save time of the radii (the 24th of 50), so material can be summed there
    t_field = 24 / 50 * PARAMS.t_final
    return simulate_droplets(PARAMS, box, droplets, t_end=PARAMS.t_final, field_times=[t_field])


def test_material_is_conserved_over_a_whole_run(scene):
    # 1e-10 (issue): exchange is exactly antisymmetric and the propagator keeps the k = 0 mode;
    # measured ~ 4e-13 after ~1000 steps
    assert scene.diagnostics["conservation_error"] < 1e-10
    assert scene.diagnostics["stop_reason"] == "t_end"
    # the stored field snapshot and the radii at the same time hold all the material: dilute
    # c h^3 summed plus c_in V of the droplets equals the initial amount (the same 1e-10 bound)
    k = int(np.argmin(np.abs(scene.times - scene.field_times[0])))
    assert scene.times[k] == pytest.approx(scene.field_times[0], rel=1e-12)
    V = 4 * math.pi / 3 * scene.radii[k] ** 3
    material = compute_material(scene.fields[0], V, scene.box, PARAMS.c_in)
    assert material == pytest.approx(scene.diagnostics["material_initial"], rel=1e-10)
    # and that amount is c0 in every cell plus the initial droplets (an independent count)
    V0 = 4 * math.pi / 3 * scene.radii[0] ** 3
    expected = PARAMS.c0 * scene.box.volume + PARAMS.c_in * V0.sum()
    assert scene.diagnostics["material_initial"] == pytest.approx(expected, rel=1e-12)


def test_cavitated_mean_volume_follows_long_term_growth_law(scene):
    """Eq. [Droplet_long_term_growth]: dV/dt = alpha / (n c_in) for the mean cavitated volume."""
    cav = scene.final_radii > PARAMS.R_cav
    n = cav.sum() / scene.box.volume
    V = (4 * math.pi / 3 * scene.radii[:, cav] ** 3).mean(axis=1)
    # the dilute phase follows c_eq(P_inf) = c_sat exp(P_inf/(c_in kT)), which falls faster than c_sat
    # by that factor p = 1.0142: the droplets take up p alpha per volume and time
    p = math.exp(PARAMS.P_inf / PARAMS.c_in_kT)
    law = p * PARAMS.alpha / (n * PARAMS.c_in)
    slopes = []
    for start in (0.5, 0.75):
        late = scene.times >= start * PARAMS.t_final
        slopes.append(np.polyfit(scene.times[late], V[late], 1)[0] / law)
    # Beyond that the droplets still absorb the supersaturation stored in the field during the late
    # cavitation (t_cav = 84-137 s), which decays: measured 3.8 % over [0.5, 1] t_final and 2.6 %
    # over [0.75, 1]. So the slope is above the law (material is only absorbed), by at most 6 %, and
    # closer to it later.
    assert 1.0 < slopes[1] < slopes[0] < 1.06, slopes
    # the SI pair statistics and Voronoi volumes run on a solver result
    pos = scene.positions[cav]
    g = PairCorrelation(bins=5, r_max=50.0, box_length=100.0).compute(pos).g
    assert g.shape == (5,)
    vor = VoronoiVolumes(box_length=100.0).compute(pos, scene.final_radii[cav])
    assert vor.volumes.sum() == pytest.approx(1e6, rel=1e-9)  # cells tile the box


def test_point_coupling_defaults_to_the_papers_explicit_euler():
    assert SolverConfig(coupling="point").integrator is Integrator.EXPLICIT
    assert SolverConfig().integrator is Integrator.ETD2


def test_explicit_and_fast_agree_on_a_small_scene():
    droplets = sample_droplets(PARAMS, 60.0, rng=5, count=60)
    box = Box(length=60.0, spacing=6.0)
    out = {}
    for integrator in ("explicit", "fast"):
        res = simulate_droplets(
            PARAMS,
            box,
            droplets,
            t_end=300.0,
            save_times=[300.0],
            config=SolverConfig(integrator=integrator),
        )
        assert res.diagnostics["conservation_error"] < 1e-10  # see the whole-run test
        out[integrator] = DropletStatistics(PARAMS.R_cav, box.volume).compute(res.final_radii)
    assert out["fast"].count == out["explicit"].count  # measured: 2 and 2
    # 2 % (issue's accuracy target); measured 0.3 % in mean R
    assert out["fast"].mean_radius == pytest.approx(out["explicit"].mean_radius, rel=0.02)


@pytest.mark.parametrize("integrator", [i.value for i in Integrator])
@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("coupling", ["sphere", "point"])
def test_extremes_stay_finite_and_conserve(integrator, periodic, coupling):
    L = 24.0
    box = Box(length=L, spacing=4.0, periodic=periodic)
    if coupling == "point" and integrator != "explicit":
        # the paper's point sink is a model only with forward Euler (issue 10.2)
        with pytest.raises(ValueError, match=f"integrator='{integrator}' with coupling='point'"):
            SolverConfig(integrator=integrator, coupling=coupling)
        return
    config = SolverConfig(integrator=integrator, coupling=coupling)
    nothing = Droplets(positions=np.zeros((0, 3)), thresholds=np.zeros(0))
    res = simulate_droplets(PARAMS, box, nothing, t_end=20.0, config=config)
    assert res.radii.shape == (51, 0)
    assert res.diagnostics["conservation_error"] < 1e-12  # pure diffusion of a uniform field
    # one droplet in a corner, one on a face, one at the centre; cavitated from the start
    corner = Droplets(
        positions=[[0.0, 0.0, 0.0], [L - 1e-9, 12.0, 3.0], [12.0, 12.0, 12.0]],
        thresholds=[PARAMS.P_cav_min] * 3,
    )
    res = simulate_droplets(
        PARAMS,
        box,
        corner,
        t_end=20.0,
        config=config,
        initial_radii=2.0,
        c_initial=PARAMS.c0 + 0.01,
    )
    assert np.isfinite(res.radii).all() and (res.final_radii > 2.0).all()
    assert res.diagnostics["conservation_error"] < 1e-10  # exact exchange, rounding only
    # walls: the corner droplet shares its depletion with 7 images, the face droplet with 1
    if not periodic:
        assert res.final_radii[0] < res.final_radii[1] < res.final_radii[2]


def test_save_and_load_give_an_equal_result(scene, tmp_path):
    path = tmp_path / "run.h5"
    scene.save(path)
    loaded = SimulationResult.load(path)
    assert loaded == scene
    assert loaded.params == PARAMS and loaded.diagnostics["seed"] == scene.diagnostics["seed"]


@pytest.mark.parametrize(
    ("settings", "stop"),
    [
        ({"integrator": "fast"}, 137),
        ({"integrator": "etd2"}, 137),
        # located crossings and the distance rule: stopped at t = 189 s, before the one droplet's
        # crossing (located at 194 s, step ~125), so the resumed run takes the located step
        ({"integrator": "etd2", "locate_crossings": True, "error_jump_distance": True}, 120),
    ],
    ids=["fast", "etd2", "etd2-located-distance"],
)
def test_checkpoint_and_resume_give_the_uninterrupted_answer(tmp_path, settings, stop):
    droplets = sample_droplets(PARAMS, 60.0, rng=11)
    box = Box(length=60.0, spacing=6.0)
    config = SolverConfig(**settings)
    kwargs = dict(t_end=250.0, save_times=np.linspace(0, 250.0, 11), config=config)
    full = simulate_droplets(PARAMS, box, droplets, **kwargs)
    ckpt = tmp_path / "ckpt.h5"
    part = simulate_droplets(
        PARAMS, box, droplets, checkpoint=ckpt, checkpoint_every=50, max_steps=stop, **kwargs
    )
    assert part.diagnostics["stop_reason"] == "max_steps"
    resumed = simulate_droplets(PARAMS, box, droplets, checkpoint=ckpt, resume=True, **kwargs)
    assert resumed.diagnostics["steps"] == full.diagnostics["steps"]
    np.testing.assert_array_equal(resumed.times, full.times)
    # 1e-12: the resumed run repeats the same arithmetic; only the restart is different code
    np.testing.assert_allclose(resumed.radii, full.radii, rtol=1e-12)
    np.testing.assert_array_equal(resumed.radii, full.radii)  # in fact bit for bit


def test_float32_transforms_keep_the_material_balance():
    """etd2 with float32 transforms: the field stays float64 and the increment's sum is set in
    float64, so conservation stays at rounding; the radii move by float32 rounding only."""
    droplets = sample_droplets(PARAMS, 60.0, rng=11)
    box = Box(length=60.0, spacing=6.0)
    out = {}
    for dtype in ("float64", "float32"):
        config = SolverConfig(integrator="etd2", field_dtype=dtype)
        out[dtype] = simulate_droplets(PARAMS, box, droplets, t_end=250.0, config=config)
        assert out[dtype].diagnostics["conservation_error"] < 1e-10  # the bound
    # float32 rounding (6e-8) of the field's variations (~1e-3 of c), summed over ~300 steps:
    # measured 4e-10 relative on the 100 um scene; 1e-6 leaves a factor > 1000
    np.testing.assert_allclose(out["float32"].radii, out["float64"].radii, rtol=1e-6)


def test_random_configuration_records_its_seed(rng):
    a = sample_droplets(PARAMS, 40.0, rng=rng)
    b = sample_droplets(PARAMS, 40.0, rng=a.seed)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.thresholds, b.thresholds)
    assert (a.thresholds >= PARAMS.P_cav_min).all()
    assert (a.thresholds <= PARAMS.P_cav_min + PARAMS.eta).all()
    assert sample_droplets(PARAMS, 40.0, rng=None).seed is not None


def test_neo_hookean_droplets_all_grow_and_share_the_quench_material():
    """Neo-Hookean (Fig. 2): no barrier once growth starts, every droplet becomes macroscopic, and
    the final volume is close to delta_c / (n c_in) (after Eq. [Droplet_long_term_growth])."""
    params = get_preset("fig3_neo_hookean")
    droplets = sample_droplets(params, 100.0, rng=4)
    res = simulate_droplets(
        params,
        Box(length=100.0, spacing=5.0),
        droplets,
        t_end=params.t_final,
        save_times=[params.t_final],
    )
    R = res.final_radii
    assert len(R) == 9 and (R > params.R_cav).all()
    n = len(R) / res.box.volume
    V = (4 * math.pi / 3 * R**3).mean()
    # measured 0.926 of delta_c/(n c_in): the rest of delta_c stays dissolved. At equilibrium the
    # dilute phase is at c_eq(P_NH(R)) = c_final exp(P_NH/(c_in kT)) (4.8 % of delta_c here), so the
    # droplets can hold at most V_eq below; what is missing beyond (measured 2.7 %) is growth not
    # finished at t_final. Bounds: <= 1 (nothing is absorbed below equilibrium), > 0.95.
    P_nh = params.E * (5 / 6 - 2 * params.ell / (3 * R) - params.ell**4 / (6 * R**4))
    c_eq = params.c_final * np.exp(P_nh / params.c_in_kT)
    V_eq = (params.delta_c - (c_eq.mean() - params.c_final)) / (n * params.c_in)
    assert 0.95 < V / V_eq <= 1.0, V / V_eq


def _ctrl_c():
    return KeyboardInterrupt()


def _ctrl_c_in_compiled_call():
    """What a Ctrl-C inside a numba call gives (seen: ``_cg_compiled`` unpickling a constant)."""
    err = SystemError("CPUDispatcher(_cg_compiled) returned a result with an exception set")
    err.__cause__ = KeyboardInterrupt()
    return err


class InterruptingProtocol:
    """The Fig. 3 cooling protocol that raises ``error()`` (a Ctrl-C) on its n-th call."""

    def __init__(self, params, calls, error=_ctrl_c):
        from elastocav import CoolingProtocol

        self.inner, self.calls, self.error = CoolingProtocol.from_parameters(params), calls, error

    def c_sat(self, t):
        self.calls -= 1
        if self.calls == 0:
            raise self.error()
        return self.inner.c_sat(t)


@pytest.mark.parametrize("error", [_ctrl_c, _ctrl_c_in_compiled_call])
def test_ctrl_c_keeps_the_last_state_and_can_resume(tmp_path, error):
    droplets = sample_droplets(PARAMS, 60.0, rng=11)
    box = Box(length=60.0, spacing=6.0)
    kwargs = dict(t_end=250.0, save_times=np.linspace(0, 250.0, 11))
    full = simulate_droplets(PARAMS, box, droplets, **kwargs)
    ckpt = tmp_path / "ckpt.h5"
    part = simulate_droplets(
        PARAMS,
        box,
        droplets,
        checkpoint=ckpt,
        checkpoint_every=10**6,
        protocol=InterruptingProtocol(PARAMS, 200, error),
        **kwargs,
    )
    assert part.diagnostics["stop_reason"] == "interrupted"
    assert 0 < part.diagnostics["t"] < 250.0 and np.isfinite(part.radii).all()
    resumed = simulate_droplets(PARAMS, box, droplets, checkpoint=ckpt, resume=True, **kwargs)
    # 1e-12: resuming repeats the uninterrupted arithmetic from the last completed step
    np.testing.assert_allclose(resumed.radii, full.radii, rtol=1e-12)
    # in fact bit for bit, wherever in the step the interrupt lands (test_interrupt_anywhere.py)
    np.testing.assert_array_equal(resumed.radii, full.radii)


def test_a_system_error_that_is_not_an_interrupt_propagates():
    # only a SystemError caused by Ctrl-C means "interrupted"; any other is a bug and must surface
    def broken():
        return SystemError("a compiled call failed")

    droplets = sample_droplets(PARAMS, 60.0, rng=11)
    with pytest.raises(SystemError, match="compiled call failed"):
        simulate_droplets(
            PARAMS,
            Box(length=60.0, spacing=6.0),
            droplets,
            t_end=250.0,
            protocol=InterruptingProtocol(PARAMS, 200, broken),
        )


def test_result_converts_to_a_py_droplets_emulsion(scene):
    droplets = require("droplets")
    emulsion = scene.to_emulsion()
    assert isinstance(emulsion, droplets.Emulsion) and len(emulsion) == len(scene.thresholds)
    np.testing.assert_allclose(emulsion.data["radius"], scene.final_radii)
    np.testing.assert_allclose(emulsion.data["position"], scene.positions)
    cavitated = scene.to_emulsion(PARAMS.t_final, min_radius=PARAMS.R_cav)
    assert len(cavitated) == (scene.final_radii > PARAMS.R_cav).sum()
    # total volume: the same sum of 4 pi R^3 / 3 (rounding only)
    assert cavitated.total_droplet_volume == pytest.approx(
        (4 * math.pi / 3 * scene.final_radii[scene.final_radii > PARAMS.R_cav] ** 3).sum(),
        rel=1e-12,
    )
    with pytest.raises(ValueError, match="not an output time"):
        scene.to_emulsion(1.234)


def test_an_unknown_equilibrium_drift_is_refused():
    with pytest.raises(ValueError, match="equilibrium_drift='none'"):
        SolverConfig(equilibrium_drift="none")
