"""The error map over the reference ensemble (elastocav.app.error_map) and its use by the runner.

The kriging is checked against independent computations: its restricted likelihood against a
numerical integral over the mean, its grid maximum against a local optimiser, its predictive mean
and variance against the plain GP formulae with a constant of huge prior variance, its
leave-one-out residuals against refits without the point, and the calibration of its uncertainty
on draws from a known Gaussian process. The map is tested on a synthetic ensemble whose 3D
answers and model predictions are set by hand.
"""

import dataclasses
import math

import numpy as np
import pytest
from scipy import integrate, optimize, stats

from elastocav.app.error_map import (
    LENGTH_BOUNDS,
    SIGNAL_BOUNDS,
    ErrorMap,
    Kriging,
    coordinates,
    fit_hyperparameters,
    group_of,
    matern52,
    restricted_log_likelihood,
)
from elastocav.app.runner import Model, TradeoffTable, choose_model
from elastocav.app.scene import parse_scene
from elastocav.ensemble import ReferenceEnsemble, _point, load_reference_ensemble
from elastocav.parameters import Parameters
from elastocav.storage import to_json_compatible

# the design's ranges as the shipped ensemble records them (bench/reference_ensemble.py writes them)
RANGES = {
    name: tuple(bounds)
    for name, bounds in load_reference_ensemble().meta["design"]["ranges"].items()
}


def _synthetic(k=12, seed=3):
    """k Breakage points inside RANGES with 3D n = 1e-5 and a reduced-model error that varies
    smoothly with alpha: n_reduced / n_3D = 0.7 + 0.1 log10(alpha / 1e-6)."""
    rng = np.random.default_rng(seed)
    records = []
    for i in range(k):
        u = rng.uniform(size=8)
        x = {
            name: lo * (hi / lo) ** ui if name != "P_inf_per_P_cav_min" else lo + ui * (hi - lo)
            for (name, (lo, hi)), ui in zip(RANGES.items(), u, strict=True)
        }
        E = x["E"]
        P = x["P_cav_min_per_E"] * E
        params = Parameters().replace(
            E=E,
            P_cav_min=P,
            P_inf=x["P_inf_per_P_cav_min"] * P,
            eta_over_m=x["eta_over_m_per_E"] * E,
            alpha=x["alpha"],
            m=x["m"],
            R_cav=x["R_cav"],
            D=x["D"],
        )
        ratio = 0.7 + 0.1 * math.log10(x["alpha"] / 1e-6)
        records.append(
            {
                "id": f"p{i}",
                "index": i,
                "kind": "breakage",
                "split": "test" if i % 3 == 2 else "fit",
                "params": params.to_dict(),
                "result": {
                    "n": 1e-5,
                    "n_se": 0.05,
                    "R_mean": 5.0,
                    "R_mean_se": 0.01,
                    "std_R": 0.5,
                    "complete": True,
                },
                "predictions": {"reduced": {"n": 1e-5 * ratio, "R_mean": 5.0 / ratio ** (1 / 3)}},
            }
        )
    meta = {"kind": "elastocav.reference_ensemble", "design": {"ranges": RANGES}}
    points = tuple(_point(to_json_compatible(r)) for r in records)
    return ReferenceEnsemble(points=points, meta=meta, source="synthetic")


def _gp_data(k=7, d=2, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(size=(k, d))
    y = 0.1 + 0.2 * np.sin(3 * X[:, 0]) + rng.normal(0, 0.05, size=k)
    noise = rng.uniform(0.02, 0.08, size=k) ** 2
    D = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
    return X, y, noise, D


def test_restricted_likelihood_integrates_the_mean_out():
    # log of the integral over mu of N(y; mu 1, K) (flat prior), by quadrature: an independent
    # evaluation of the closed form (quad's relative accuracy ~1e-10, far below the tolerance)
    _, y, noise, D = _gp_data()
    for signal, length in ((0.2, 0.5), (0.05, 3.0), (1.0, 0.1)):
        K = signal**2 * matern52(D, length) + np.diag(noise)
        dist = stats.multivariate_normal(mean=np.zeros(len(y)), cov=K)
        mu_hat = np.linalg.solve(K, y).sum() / np.linalg.solve(K, np.ones(len(y))).sum()
        peak = dist.logpdf(y - mu_hat)
        value, _ = integrate.quad(
            lambda mu, dist=dist, peak=peak: math.exp(dist.logpdf(y - mu) - peak),
            mu_hat - 20,
            mu_hat + 20,
            points=[mu_hat],
            epsabs=0,
            epsrel=1e-12,
        )
        expected = peak + math.log(value)
        got = restricted_log_likelihood(signal, length, D, y, noise)
        assert got == pytest.approx(expected, rel=1e-8, abs=1e-8)


def test_hyperparameters_are_the_likelihood_maximum():
    # a local optimiser started from several points finds no higher likelihood inside the bounds
    # than the refined grid (tolerance: the grid's final spacing is 1/3456 of the log range, where
    # a maximum of curvature ~k = 12 in the log parameters loses < 1e-4)
    _, y, noise, D = _gp_data(k=12, d=3, seed=1)
    signal, length = fit_hyperparameters(D, y, noise)
    best = restricted_log_likelihood(signal, length, D, y, noise)
    bounds = [tuple(np.log(SIGNAL_BOUNDS)), tuple(np.log(LENGTH_BOUNDS))]
    for start in ((-3, -2), (-1, 0), (0, 2), (-5, 4)):
        res = optimize.minimize(
            lambda t: -restricted_log_likelihood(*np.exp(t), D, y, noise),
            start,
            bounds=bounds,
            method="L-BFGS-B",
        )
        assert -res.fun <= best + 1e-3


def test_kriging_is_the_gp_posterior_with_a_vague_constant():
    # universal kriging = the ordinary GP posterior of a model whose constant has a Gaussian prior
    # of variance V -> infinity: with V = 1e6 the two agree to ~1/V relative (checked to 1e-5)
    X, y, noise, D = _gp_data()
    kriging = Kriging(X, y, noise, (0.3, 0.4))
    V = 1e6
    K = 0.3**2 * matern52(D, 0.4) + V + np.diag(noise)
    xs = np.array([[0.5, 0.5], [0.0, 1.0], [3.0, -2.0], X[2]])
    ks = 0.3**2 * matern52(np.sqrt(((xs[:, None] - X[None]) ** 2).sum(-1)), 0.4) + V
    mean = ks @ np.linalg.solve(K, y)
    var = 0.3**2 + V - np.einsum("ij,ji->i", ks, np.linalg.solve(K, ks.T))
    got_mean, got_std = kriging.predict(xs)
    np.testing.assert_allclose(got_mean, mean, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(got_std**2, var, rtol=1e-4, atol=1e-6)


def test_uncertainty_grows_away_from_the_points_to_the_prior():
    X, y, noise, _ = _gp_data()
    kriging = Kriging(X, y, noise, (0.3, 0.4))
    ray = X[0] + np.outer(np.linspace(0, 20, 60), [1.0, 1.0])  # from a point outwards
    _, std = kriging.predict(ray)
    outside = np.linspace(0, 20, 60) > 1.5  # beyond every point of the unit square
    assert np.all(np.diff(std[outside]) >= -1e-12)
    assert std[0] < math.sqrt(noise[0])  # at a point: below that point's own noise
    assert std[-1] == pytest.approx(kriging.prior_std, rel=1e-6)


def test_one_point_with_borrowed_hyperparameters():
    # a single point (a small group): the map returns its value with its own noise as the
    # uncertainty there, and sqrt(2 s^2 + noise) far away (mean and field both unknown)
    kriging = Kriging([[0.3, 0.3]], [0.2], [0.05**2], (0.1, 0.5))
    mean, std = kriging.predict([[0.3, 0.3], [50.0, 50.0]])
    assert mean[0] == pytest.approx(0.2) and std[0] == pytest.approx(0.05)
    assert mean[1] == pytest.approx(0.2)
    assert std[1] == pytest.approx(math.sqrt(2 * 0.1**2 + 0.05**2))


def test_leave_one_out_coverage_on_a_known_gaussian_process():
    # 8 draws of 20 points from a GP (s = 0.2, length 0.6 in 3D) plus noise of known variance:
    # the leave-one-out residuals (hyperparameters refitted each time) must fall within 1 and 2
    # predicted standard deviations as often as a Gaussian says, 68.3 % and 95.4 %, up to the
    # binomial scatter of 160 residuals (sd 3.7 % and 1.7 %), allowed 3 sd
    rng = np.random.default_rng(11)
    z = []
    for _ in range(8):
        X = rng.uniform(size=(20, 3))
        D = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
        noise = rng.uniform(0.03, 0.1, size=20) ** 2
        K = 0.2**2 * matern52(D, 0.6) + np.diag(noise)
        y = -0.1 + np.linalg.cholesky(K) @ rng.normal(size=20)
        z += list(Kriging(X, y, noise).leave_one_out().z)
    z = np.abs(np.array(z))
    assert abs(np.mean(z <= 1) - 0.683) <= 3 * 0.037
    assert abs(np.mean(z <= 2) - 0.954) <= 3 * 0.017


@pytest.fixture(scope="module")
def synthetic_map():
    return ErrorMap(_synthetic(), models=("reduced",))


def test_map_at_the_design_points(synthetic_map):
    # at a design point the map's error is that point's within its noise (5 % in n here), and its
    # uncertainty below the noise
    for point in synthetic_map.ensemble:
        est = synthetic_map.estimate(point.params, "reduced", "density")
        assert math.log1p(est.error) == pytest.approx(
            math.log1p(point.error("reduced", "n")), abs=0.1
        )
        assert est.uncertainty < math.expm1(point.n_se)
        assert est.outside == () and est.group == "breakage" and est.points == 12


def test_leave_one_out_is_a_refit_without_the_point(synthetic_map):
    ensemble = synthetic_map.ensemble
    names = tuple(RANGES)
    lo = np.array(
        [math.log10(a) if n != "P_inf_per_P_cav_min" else a for n, (a, b) in RANGES.items()]
    )
    hi = np.array(
        [math.log10(b) if n != "P_inf_per_P_cav_min" else b for n, (a, b) in RANGES.items()]
    )
    X = (np.array([coordinates(p.params, names) for p in ensemble]) - lo) / (hi - lo)
    y = np.log([1 + p.error("reduced", "n") for p in ensemble])
    noise = np.array([p.n_se**2 for p in ensemble])
    i = 4
    keep = np.arange(len(y)) != i
    refit = Kriging(X[keep], y[keep], noise[keep])  # hyperparameters refitted without the point
    mean, std = refit.predict(X[i])
    check = synthetic_map.leave_one_out_check("reduced", "density")
    assert check.residuals[i] == pytest.approx(y[i] - mean[0], rel=1e-9)
    assert check.predicted_std[i] == pytest.approx(math.sqrt(std[0] ** 2 + noise[i]), rel=1e-9)
    loo = synthetic_map.leave_one_out("reduced", "density")
    assert loo[i] == pytest.approx(math.expm1(y[i] - mean[0]), rel=1e-9)


def test_a_scene_outside_the_design_is_flagged(synthetic_map):
    inside = synthetic_map.ensemble.points[0].params
    outside = inside.replace(alpha=1e-7, D=500.0)
    assert synthetic_map.estimate(outside, "reduced", "density").outside == ("alpha", "D")
    assert synthetic_map.estimate(inside, "reduced", "density").outside == ()
    # a model or group the map does not hold gives no estimate
    assert synthetic_map.estimate(inside, "theory:si", "density") is None
    nh = Parameters().replace(pressure_law="neo-hookean", m=7e-6, ell_max=0.102)
    assert group_of(nh) == "neo_hookean"
    assert synthetic_map.estimate(nh, "reduced", "density") is None


def _table():
    return TradeoffTable(
        rows=(
            {
                "model": "theory",
                "setting": {"density_model": "si"},
                "errors": {"density": 0.9, "final_radius": 0.2},
                "wall_time": 0.01,
            },
            {
                "model": "reduced",
                "setting": {"n_cells": 24, "rtol": 1e-3},
                "errors": {"density": 0.5, "final_radius": 0.3},
                "wall_time": 1.0,
            },
        ),
        source="test table",
    )


def test_runner_takes_the_errors_from_the_map(synthetic_map):
    point = synthetic_map.ensemble.points[0]
    scene = parse_scene({"accuracy": 1.0})
    scene = dataclasses.replace(scene, params=point.params)
    choice = choose_model(scene, _table(), forced=Model.REDUCED, error_map=synthetic_map)
    est = synthetic_map.estimate(point.params, "reduced", "density")
    # the map's |error| + its leave-one-out uncertainty, not the table's 50 %
    assert choice.expected_errors["density"] == pytest.approx(abs(est.error) + est.uncertainty)
    assert choice.systematic_errors["density"] == pytest.approx(abs(est.error))
    assert "error map" in choice.reason and "outside" not in choice.reason
    far = dataclasses.replace(scene, params=point.params.replace(alpha=1e-7))
    choice = choose_model(far, _table(), forced=Model.REDUCED, error_map=synthetic_map)
    assert "outside the ensemble's design in alpha" in choice.reason
    # without a map the table's errors stand
    plain = choose_model(scene, _table(), forced=Model.REDUCED)
    assert plain.expected_errors["density"] == 0.5


def test_a_calibrated_model_is_mapped_on_the_test_points_only():
    ensemble = _synthetic()
    error_map = ErrorMap(ensemble, models=("theory:absorber",))
    est = error_map.estimate(ensemble.points[0].params, "theory:absorber", "density")
    tests = [p for p in ensemble if p.split == "test"]
    assert est.points == len(tests) == 4
    # ...while its errors are still reported at every design point
    assert len(error_map.design_errors["theory:absorber", "density"]) == len(ensemble)


def test_the_shipped_map_covers_every_group_and_flags_a_far_scene():
    """On the shipped ensemble: every fast model is mapped for n and R in the Breakage group, and
    a scene far outside the design (alpha = 1e-7 1/s, below the design's 1e-6) says so."""
    from elastocav.app.error_map import MODEL_KEYS, default_error_map

    error_map = default_error_map()
    for model in MODEL_KEYS:
        for obs in ("density", "final_radius"):
            assert "breakage" in error_map.groups(model, obs)
    scene = parse_scene({"accuracy": 0.5})
    far = dataclasses.replace(scene, params=scene.params.replace(alpha=1e-7))
    choice = choose_model(far, TradeoffTable.load(), error_map=error_map)
    assert "outside the ensemble's design in alpha" in choice.reason
    near = choose_model(scene, TradeoffTable.load(), error_map=error_map)
    assert "error map" in near.reason and "outside" not in near.reason


def test_prediction_cache_gives_the_same_map(tmp_path, monkeypatch):
    """The cache (default_error_map's) returns the computed predictions to the bit, is used
    instead of recomputing, survives a broken file, and is skipped where it cannot be written."""
    import elastocav.app.error_map as error_map_module

    monkeypatch.setenv("ELASTOCAV_CACHE_DIR", str(tmp_path / "cache"))
    ensemble = load_reference_ensemble()
    params = parse_scene({}).params
    plain = ErrorMap(ensemble, models=("theory:si",))
    first = ErrorMap(ensemble, models=("theory:si",), cache=True)
    expected = plain.estimate(params, "theory:si", "density")
    assert first.estimate(params, "theory:si", "density") == expected
    (path,) = (tmp_path / "cache").glob("error_map_*.json")

    def no_recomputation(model, point):
        raise AssertionError(f"{model} recomputed at {point.id}")

    def no_refit(*args):
        raise AssertionError("hyperparameters refitted")

    with monkeypatch.context() as m:
        m.setattr(error_map_module, "_predict", no_recomputation)
        m.setattr(error_map_module, "fit_hyperparameters", no_refit)
        cached = ErrorMap(ensemble, models=("theory:si",), cache=True)
        assert cached.estimate(params, "theory:si", "density") == expected
        kriging, computed = (
            cached.kriging("theory:si", "density"),
            plain.kriging("theory:si", "density"),
        )
        assert (kriging.signal, kriging.length) == (computed.signal, computed.length)
        assert not kriging.borrowed  # its own fit, stored, not another group's
    path.write_text("{not json")
    assert (
        ErrorMap(ensemble, models=("theory:si",), cache=True).estimate(
            params, "theory:si", "density"
        )
        == expected
    )
    monkeypatch.setenv("ELASTOCAV_CACHE_DIR", str(path))  # a file: no folder can be made there
    assert (
        ErrorMap(ensemble, models=("theory:si",), cache=True).estimate(
            params, "theory:si", "density"
        )
        == expected
    )


def _assert_covers(stored: dict, ensemble, command: str) -> None:
    """A stored-predictions file holds every design point, for the point's parameters."""
    from elastocav.app.error_map import params_key

    for point in ensemble:
        assert point.id in stored, f"{point.id}: no stored prediction; run {command}"
        assert stored[point.id]["params"] == params_key(point.params), (
            f"{point.id}: the prediction is for other parameters; run {command}"
        )


def test_the_cell_models_map_describes_the_runners_fast_path():
    """The map takes the cell model's n and R at every shipped design point from
    elastocav/data/cell_fast_predictions.json, i.e. from the path the runner runs
    (elastocav.reduced.density_fast), matched by the hash of the point's parameters. A replaced
    ensemble with new parameters fails here until the file is regenerated (the message says
    how); a changed fast path fails the recomputation below.

    The recomputation (two points: a Neo-Hookean one, one cell run, and a Breakage one) is the
    same deterministic code, measured equal to the bit on this machine; 5e-4 allows another
    platform's libm to move the root search's stopping point within its tolerance (1e-4 in
    log n, tests/reduced/test_fast.py), and is still 40x below the cell model's discretisation
    error, which a change of the model would move."""
    from elastocav.app.error_map import cell_model_predictions
    from elastocav.reduced import density_fast

    ensemble = load_reference_ensemble()
    stored = cell_model_predictions()
    _assert_covers(
        stored, ensemble, "python bench/bench_reduced.py --fast --predictions-only --write"
    )
    error_map = ErrorMap(ensemble, models=("reduced",))
    for obs, name in (("density", "n"), ("final_radius", "R_mean")):
        errors = error_map.design_errors["reduced", obs]
        for point in ensemble:
            if name in stored[point.id]:
                expected = stored[point.id][name] / getattr(point, name) - 1.0
                assert errors[point.id] == pytest.approx(expected, rel=1e-12, abs=1e-15)
    for point_id in ("nh_fig2", "br28"):
        d = density_fast(ensemble.point(point_id).params)
        assert d.n == pytest.approx(stored[point_id]["n"], rel=5e-4)
        assert d.R_final == pytest.approx(stored[point_id]["R_mean"], rel=5e-4)


def test_the_polydispersity_is_mapped_for_the_models_that_predict_it():
    """The map's polydispersity error is the kriging of log(sigma_model / sigma_3D) over the points
    each model was not fitted on, with the 3D polydispersity's relative standard error squared as
    the noise: recomputed here from predict_density and the ensemble, to 1e-12 (the same
    arithmetic). free_growth's s_env was fitted on all 20 fit points: test points only; the
    absorber's constant 0.076 on the 16 Breakage fit points: the Neo-Hookean and multi-rate fit
    points enter its map too."""
    from elastocav.app.error_map import default_error_map
    from elastocav.theory import predict_density

    error_map = default_error_map()
    ensemble = error_map.ensemble
    breakage_test = ensemble.select(split="test", kind="breakage")
    for model, name in (("theory:free_growth", "free_growth"), ("theory:absorber", "absorber")):
        for group in ("breakage", "neo_hookean", "multi_rate"):
            kriging = error_map.kriging(model, "polydispersity", group)
            points = [
                p
                for p in ensemble
                if group_of(p.params) == group
                and (p.split == "test" or (name == "absorber" and p.kind != "breakage"))
            ]
            assert len(kriging.y) == len(points) > 0
            expected = [
                math.log(predict_density(p.params, model=name).polydispersity / p.polydispersity)
                for p in points
            ]
            np.testing.assert_allclose(kriging.y, expected, rtol=1e-12, atol=1e-14)
            # the noise: polydispersity_se (3.6-16.7 %), far above the map's 0.1 % floor
            np.testing.assert_allclose(
                kriging.noise, [p.polydispersity_se**2 for p in points], rtol=1e-12
            )
        # at each Breakage test point: an estimate, with an uncertainty below that point's 3D
        # standard error (a posterior at an observed point is narrower than the observation)
        for p in breakage_test:
            est = error_map.estimate(p.params, model, "polydispersity")
            assert (
                est.group == "breakage" and est.points == len(breakage_test) and est.outside == ()
            )
            assert 0 < est.uncertainty < math.expm1(p.polydispersity_se)
    # the absorber's constant misses the Fig. 5 double quench's bimodal sizes by -67 %
    # (bench/polydispersity.md); its multi-rate map, holding that point, says so (the map's value
    # there is the point's -67 % pulled by its 4.4 % noise, not the single-generation test
    # protocol's -2 %)
    from elastocav import get_preset

    est = error_map.estimate(get_preset("fig5_double_quench"), "theory:absorber", "polydispersity")
    assert est.group == "multi_rate" and est.error < -0.5


@pytest.mark.parametrize("model", ["theory:si", "reduced"])
def test_the_map_refuses_the_polydispersity_of_a_model_that_predicts_none(model):
    from elastocav.app.error_map import NotPredictedError, default_error_map

    error_map = default_error_map()
    params = parse_scene({}).params
    with pytest.raises(NotPredictedError, match=f"model '{model}' does not predict 'polyd"):
        error_map.estimate(params, model, "polydispersity")
    with pytest.raises(NotPredictedError, match="not predicted"):
        error_map.kriging(model, "polydispersity")
    assert error_map.groups(model, "polydispersity") == []
    assert (model, "polydispersity") not in error_map.design_errors
    # its n and R are mapped as before
    assert error_map.estimate(params, model, "density") is not None


def test_the_declared_observables_are_what_the_models_return():
    """PREDICTED_OBSERVABLES against the models themselves: at every design point a density
    model returns a polydispersity exactly where the map declares that it predicts one (a new
    density model that predicts one, or an old one that stops, fails here until declared)."""
    import warnings

    from elastocav.app.error_map import MODEL_KEYS, PREDICTED_OBSERVABLES, predicts
    from elastocav.theory import DENSITY_MODELS, predict_density

    assert set(PREDICTED_OBSERVABLES) == set(MODEL_KEYS)
    for name in DENSITY_MODELS:
        declared = predicts(f"theory:{name}", "polydispersity")
        for point in load_reference_ensemble():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    pred = predict_density(point.params, model=name)
                except ValueError:  # no cavitation in this model
                    continue
            assert (pred.polydispersity is not None) == declared, (name, point.id)
    assert not predicts("reduced", "polydispersity")  # one droplet per cell: no size spread


def test_the_cell_density_models_map_reads_the_stored_buffered_cell():
    """Density model "cell" is mapped from elastocav/data/cell_uptake_predictions.json (n_cell
    of the buffered cell per design point, matched by the hash of its parameters), through
    elastocav.theory.cell.prediction_from_cell, so that building the map runs no cell model (a
    theory run loads neither elastocav.reduced nor numba: tests/test_runner.py). A replaced
    ensemble fails here until the file is regenerated. The map's prediction is
    predict_density(model="cell")'s: the same [C2]-[C3] on the same n_cell, recomputed here at a
    Breakage and a multi-rate point by the fast path (deterministic: equal to the bit on this
    machine; 5e-4 allows another platform's libm to move the root search's stop within its
    1e-4 in log n, as for the cell model above, 20x below the model's out-of-sample errors)."""
    from elastocav.app.error_map import cell_uptake_predictions
    from elastocav.theory import predict_density

    ensemble = load_reference_ensemble()
    _assert_covers(cell_uptake_predictions(), ensemble, "python bench/cell_calibration.py --write")
    error_map = ErrorMap(ensemble, models=("theory:cell",))
    kriging = error_map.kriging("theory:cell", "density")
    assert len(kriging.y) == len(ensemble.select(split="test", kind="breakage"))  # out of sample
    for point_id in ("br28", "multi_fig5_double"):
        point = ensemble.point(point_id)
        live = predict_density(point.params, model="cell")
        mapped = error_map._prediction("theory:cell", point)
        assert mapped["n"] == pytest.approx(live.n, rel=5e-4)
        assert mapped["R_mean"] == pytest.approx(live.R_final, rel=5e-4)
        assert mapped["polydispersity"] == pytest.approx(live.polydispersity, rel=5e-4)
