"""Benchmark of the 3D solver: our default vs explicit Euler vs the paper's method on py-pde, and scaling.

Part 1, in one process, side by side, on the Fig. 3 scene (preset ``fig3_breakage``, cube of 200 um
with no-flux walls, h = 4 um, seed 1, t_end = delta_c/alpha, ~1500 droplets):

* ``etd2`` (our default: second order, error control), float64 and float32 transforms, the whole run;
* ``fast`` (the first-order Lie splitting that was the default before), the whole run;
* ``explicit`` + sphere coupling (forward Euler on our coupling), timed for ``--explicit-steps``
  steps and extrapolated to t_end with the mean dt of those steps (a lower bound of its cost: dt
  only shrinks as droplets grow); ``--explicit-full`` runs it to the end instead;
* the paper's method -- point sinks and forward Euler, the explicit dt rule -- written on a py-pde
  grid with py-pde's compiled Laplacian (the paper's tool), timed for ``--pypde-steps`` steps and
  extrapolated the same way (numba compile time reported apart); our explicit point run over the
  same steps must give the same radii (rounding), which the row records.

Part 3 (``--work-precision``), the step error of etd2 against a tight reference (tol 1e-4) on the
Fig. 3 100 um scene (h = 5, seed 1; cheap enough to run the whole ladder): steps, wall, CPU, and
the error of n, <R>, std R and of the cavitated radii, for the default, tighter tolerances, fixed
steps, relaxed error norms (volume floored at V(1 um), W-filtered) and two diagnostic runs that
refine only the cavitation window (t < 250 s) or only after it, and variants of etd2's
non-autonomous term f_t (through c_sat alone, ``SolverConfig(equilibrium_drift="c_sat")``, the
default before 2026-12-22; off; with the droplet's read drift; the default takes the far-field
correction's filtered rate), with the crossings of R_cav located or not. The slow quench's
reference is tol 1e-4 at dt_max 0.5 s. The norms are swapped in for the run only
(``ExponentialRosenbrockStepper._error``); they are measured here, not offered.

Part 2, the scaling table: our default on boxes L = 100 um ... (``--sizes``) at h = 5 um, each in a
fresh subprocess (peak resident memory from ``resource``): wall time, peak memory, steps, droplets,
time per step. The 1 mm box only with ``--sizes ... 1000`` (minutes).

The machine the numbers come from is recorded with them; on a shared machine compare the RATIOS
of one run (all rows of part 1 share one process and one load). Next to the wall time each row has
the CPU time (``time.process_time``: all threads of the process, so FFT threads count): on a
loaded machine it moves less with the other jobs than the wall time does.

    python bench/bench_validation.py                      # both parts, writes bench/bench_validation.md
    python bench/bench_validation.py --sizes 100 200 400 1000
    python bench/bench_validation.py --quick              # 60 um, 20 s: a smoke test
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from elastocav import CoolingProtocol, get_preset
from elastocav.storage import dumps_json, write_json_atomic, write_text_atomic
from elastocav.validation import Box, SolverConfig, sample_droplets, simulate_droplets
from elastocav.validation.analysis import DropletStatistics

ROOT = Path(__file__).resolve().parents[1]
PARAMS = get_preset("fig3_breakage")


def _summary(name, res, box, wall, extrapolated_from=None, cpu=None):
    stats = DropletStatistics(PARAMS.R_cav, box.volume).compute(res.final_radii)
    d = res.diagnostics
    return {
        "method": name,
        "integrator": d["integrator"],
        "coupling": d["coupling"],
        "h_um": box.spacing,
        "wall_s": wall,
        "cpu_s": cpu,
        "steps": d["steps"],
        "ms_per_step": 1e3 * wall / max(d["steps"], 1),
        "cavitated": stats.count,
        "n_per_um3": stats.density,
        "mean_R": stats.mean_radius,
        "std_R": stats.std_radius,
        "conservation_error": d["conservation_error"],
        "extrapolated_from": extrapolated_from,
    }


def run_full(name, box, droplets, t_end, config):
    start, cpu = time.perf_counter(), time.process_time()
    res = simulate_droplets(PARAMS, box, droplets, t_end=t_end, save_times=[t_end], config=config)
    return _summary(name, res, box, time.perf_counter() - start, cpu=time.process_time() - cpu)


def run_extrapolated(name, box, droplets, t_end, config, steps):
    """Time ``steps`` steps and extrapolate to t_end with their mean dt (a lower bound)."""
    start, cpu = time.perf_counter(), time.process_time()
    res = simulate_droplets(
        PARAMS, box, droplets, t_end=t_end, save_times=[t_end], config=config, max_steps=steps
    )
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    t = res.diagnostics["t"]
    if t >= t_end * (1 - 1e-12):
        return _summary(name, res, box, wall, cpu=cpu)
    total = math.ceil(t_end / (t / steps))
    row = _summary(
        name, res, box, wall * total / steps, f"{steps} steps to t = {t:.3g} s", cpu * total / steps
    )
    row.update(steps=total, cavitated=None, n_per_um3=None, mean_R=None, std_R=None)
    row["ms_per_step"] = 1e3 * wall / steps
    return row


def run_pypde_point(box, droplets, t_end, steps, backend="numba"):
    """The paper's model on a py-pde grid: point sinks and forward Euler, timed over ``steps``."""
    import pde  # optional: the paper's tool

    params = PARAMS
    grid = pde.CartesianGrid([[0.0, box.length]] * 3, box.cells)
    start = time.perf_counter()
    lap = grid.make_operator("laplace", bc={"derivative": 0}, backend=backend)
    c = np.full(box.shape, params.c0)
    lap(c)  # compile (numba) outside the timing
    compile_s = time.perf_counter() - start
    h, h3, D, c_in = box.spacing, box.cell_volume, params.D, params.c_in
    cell = np.minimum((droplets.positions / h).astype(int), box.cells - 1)
    flat = np.ravel_multi_index(cell.T, box.shape)
    material, thresholds = params.material, droplets.thresholds

    def pressure(R):
        return material.pressure(R, thresholds)

    def derivative(R):
        return material.pressure_derivative(R, thresholds)

    protocol = CoolingProtocol.from_parameters(params)
    V = np.full(len(droplets), 4 * math.pi / 3 * params.ell**3)
    V_min = 4 * math.pi / 3 * (1e-3 * params.ell) ** 3
    t, dt_diff = 0.0, 0.9 * h**2 / (6 * D)
    start, cpu = time.perf_counter(), time.process_time()
    done = 0
    while done < steps:
        done += 1
        R = np.cbrt(3 * V / (4 * math.pi))
        c_eq = protocol.c_sat(t) * np.exp(pressure(R) / params.c_in_kT)
        dc_dV = c_eq * derivative(R) / (params.c_in_kT * 4 * math.pi * R**2)
        conductance = 4 * math.pi * D * R
        dt = min(dt_diff, 0.9 / float((conductance * (1 / h3 + dc_dV / c_in)).max()))
        dt = min(dt, t_end - t)
        q = np.maximum(conductance * (c.flat[flat] - c_eq), -c_in * (V - V_min) / dt)
        removed = np.bincount(flat, weights=q * dt, minlength=c.size).reshape(c.shape) / h3
        c = c + (D * dt) * lap(c) - removed
        V = V + q * dt / c_in
        t += dt
        if t >= t_end:
            break
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    return {
        "compile_s": compile_s,
        "wall_s": wall,
        "cpu_s": cpu,
        "steps": done,
        "t": t,
        "radii": np.cbrt(3 * V / (4 * math.pi)),
    }


def paper_method_row(box, droplets, t_end, steps, backend):
    pp = run_pypde_point(box, droplets, t_end, steps, backend)
    # the same model and dt rule: our explicit point run to the same time takes the same steps
    ours = simulate_droplets(
        PARAMS,
        box,
        droplets,
        t_end=pp["t"],
        save_times=[pp["t"]],
        config=SolverConfig(coupling="point"),  # the paper's method: point + explicit Euler
    )
    per_step = pp["wall_s"] / pp["steps"]
    finished = pp["t"] >= t_end * (1 - 1e-12)
    total = pp["steps"] if finished else math.ceil(t_end / (pp["t"] / pp["steps"]))
    return {
        "method": f"paper's method on py-pde ({backend})",
        "integrator": "explicit",
        "coupling": "point",
        "h_um": box.spacing,
        "wall_s": per_step * total,
        "cpu_s": pp["cpu_s"] / pp["steps"] * total,
        "steps": total,
        "ms_per_step": 1e3 * per_step,
        "compile_s": pp["compile_s"],
        "extrapolated_from": None if finished else f"{pp['steps']} steps to t = {pp['t']:.3g} s",
        "measured_steps": pp["steps"],
        "max_dR_vs_ours": float(np.abs(ours.final_radii - pp["radii"]).max()),
        "ours_steps_to_same_t": ours.diagnostics["steps"],
    }


def compare(args) -> list[dict]:
    """Part 1: the methods side by side on one scene, in this process."""
    box = Box(length=args.box, spacing=args.grid_spacing)
    droplets = sample_droplets(PARAMS, box.length, rng=args.seed)
    t_end = PARAMS.t_final if args.t_end is None else args.t_end
    print(
        f"part 1: L = {box.length} um, h = {box.spacing} um ({box.cells}^3 cells), "
        f"{len(droplets)} droplets, t_end = {t_end:.1f} s, seed {droplets.seed}",
        flush=True,
    )
    # load numba's compiled kernels (once per process) before the first timed run
    start = time.perf_counter()
    warm = Box(length=10 * box.spacing, spacing=box.spacing)
    simulate_droplets(PARAMS, warm, sample_droplets(PARAMS, warm.length, rng=1), t_end=20.0)
    args.warm_up_s = time.perf_counter() - start
    print(f"  warm-up (loads the compiled kernels once per process): {args.warm_up_s:.2f} s")
    rows = [
        run_full("ours, default (etd2)", box, droplets, t_end, SolverConfig()),
        run_full(
            "etd2, float32 transforms", box, droplets, t_end, SolverConfig(field_dtype="float32")
        ),
        run_full("etd2, all FFT threads", box, droplets, t_end, SolverConfig(fft_workers=-1)),
        run_full(
            "fast (Lie; default before)", box, droplets, t_end, SolverConfig(integrator="fast")
        ),
    ]
    explicit = SolverConfig(integrator="explicit")
    if args.explicit_full:
        rows.append(run_full("explicit Euler, sphere", box, droplets, t_end, explicit))
    elif args.explicit_steps:
        rows.append(
            run_extrapolated(
                "explicit Euler, sphere", box, droplets, t_end, explicit, args.explicit_steps
            )
        )
    if args.pypde_steps:
        rows.append(paper_method_row(box, droplets, t_end, args.pypde_steps, args.pypde_backend))
    base, base_cpu = rows[0]["wall_s"], rows[0]["cpu_s"]
    for r in rows:
        r["time_vs_default"] = r["wall_s"] / base
        r["cpu_vs_default"] = r["cpu_s"] / base_cpu
        print(f"  {r['method']}: {r['wall_s']:.2f} s (CPU {r['cpu_s']:.2f} s), {r['steps']} steps")
    return rows


def _volume_norm(stepper, error_V, V_new, W, active):
    """Volume error relative to 3 max(V, V(1 um)): droplets below 1 um judged by absolute dV."""
    floor = 4.0 * math.pi / 3.0
    err = np.divide(error_V, 3.0 * np.maximum(V_new, floor), out=np.zeros(len(V_new)), where=active)
    return float(err.max(initial=0.0))


def _filtered_norm(stepper, error_V, V_new, W, active):
    """The estimate filtered by W^-1 (Shampine): stiff droplets' errors damped by 1 + gamma k dt."""
    err = np.divide(error_V / W, 3.0 * V_new, out=np.zeros(len(V_new)), where=active)
    return float(err.max(initial=0.0))


def _no_drift(stepper, ex, k, t, dt):
    """etd2 without its non-autonomous term (f_t = 0: ROS2 on the frozen-time W)."""
    return np.zeros(len(k))


def _read_drift(stepper, ex, k, t, dt):
    """f_t through c_sat(t) AND the droplet's read: df/dt = (k / c_eq') (dc_read/dt - c_eq
    dln c_sat/dt), dc_read/dt from the reads at the starts of the last step and this one."""
    from elastocav.validation.dynamics import compute_equilibrium

    c_sat = float(stepper.protocol.c_sat(t))
    rel = (float(stepper.protocol.c_sat(t + dt)) - c_sat) / (dt * c_sat)
    c_eq, _ = compute_equilibrium(ex.radii, stepper.thresholds, c_sat, stepper.params)
    read = stepper.coupling.read(stepper._bench_field, ex.groups)
    stepper._bench_read_try = (t, read)
    last = getattr(stepper, "_bench_read_last", None)
    drift = np.zeros(len(k)) if last is None or last[0] >= t else (read - last[1]) / (t - last[0])
    stiff = (k > 0.0) & (ex.dc_dV > 0.0)
    out = np.zeros(len(k))
    out[stiff] = k[stiff] * (drift[stiff] - c_eq[stiff] * rel) / ex.dc_dV[stiff]
    return out


@contextlib.contextmanager
def _patched(norm=None, window=None, drift=None, locate=None, ladder=None, snap=True, carried=True):
    """Run etd2 with another error norm (``_error``), dt <= cap for a <= t < b (``window``),
    another non-autonomous term (``_time_derivative``), or with each crossing of R_cav located
    (``locate`` = V_cav: an attempt in which a droplet crosses it is rejected unless dt <= 0.01
    s), the kernel widths on a ladder of ``ladder`` rungs per octave, dt not snapped to its
    ladder (``snap=False``) or without the carried self-field (``carried=False``); for this run
    only."""
    from elastocav.validation import coupling, steppers
    from elastocav.validation.steppers import ExponentialRosenbrockStepper as S

    saved_ladder, saved_snap = coupling.WIDTH_LADDER, steppers.snap_to_ladder
    if ladder is not None:
        coupling.WIDTH_LADDER = ladder
    if not snap:
        steppers.snap_to_ladder = lambda dt, dt_max: min(dt, dt_max)

    names = ("_error", "_propose", "_time_derivative", "_try", "_advance", "restart", "_carried")
    saved = {n: getattr(S, n) for n in names}
    if norm is not None:
        S._error = norm
    if window is not None:
        a, b, cap = window

        def capped(self, state):
            dt = saved["_propose"](self, state)
            return min(dt, cap) if a <= state.t < b else dt

        S._propose = capped
    if drift is not None:
        S._time_derivative = drift

    if drift is _read_drift:

        def attempt(self, state, dt):
            self._bench_field = state.field
            return saved["_try"](self, state, dt)

        def advance(self, state, dt):
            out = saved["_advance"](self, state, dt)
            self._bench_read_last = self._bench_read_try  # the accepted attempt's reads
            return out

        def restart(self):
            saved["restart"](self)
            self._bench_read_last = None

        S._try, S._advance, S.restart = attempt, advance, restart
    if not carried:
        S._carried = lambda self, V, ramp, window: (np.zeros(len(V)), np.zeros(len(V)))
    if locate is not None:
        inner = S._try

        def located(self, state, dt):
            field, V, q, err = inner(self, state, dt)
            before = state.volumes
            if dt > 0.01 and ((before > 0) & (before <= locate) & (V > locate)).any():
                err = math.inf  # rejected: the retry is at most a fifth of dt
            return field, V, q, err

        S._try = located
    try:
        yield
    finally:
        for n, v in saved.items():
            setattr(S, n, v)
        coupling.WIDTH_LADDER, steppers.snap_to_ladder = saved_ladder, saved_snap


def _fixed(dt):
    """etd2 at a fixed step dt (the error control out of the way, as in the order test)."""
    return SolverConfig(error_tolerance=10.0, dt_max=dt, dt_initial=dt)


_FREE = 1e9  # dt_max unbounded
_V_CAV = 4.0 * math.pi / 3.0 * PARAMS.R_cav**3
_LOC = {"locate": _V_CAV}
_LOC_NO_FT = {"locate": _V_CAV, "drift": _no_drift}
_LOC_READ = {"locate": _V_CAV, "drift": _read_drift}
#: (name, config, patches) of part 3 on the Fig. 3 scene
_C_SAT = {"equilibrium_drift": "c_sat"}  # etd2's f_t through c_sat alone (default before)
_LONG = 1024.0  # dt_max of the long-step rows: 2^9 x 2 s, so dt keeps the 2 s ladder's rungs


def _long(tau=1.0, tol=1e-2, **kw):
    """etd2 with dt_max 1024 s and steps longer than tau judged against tol (tau/dt)^2
    (``SolverConfig.long_step_time``)."""
    return SolverConfig(dt_max=_LONG, long_step_time=tau, error_tolerance=tol, **kw)


#: (name, config, patches): the long-step rule against the plain one at the same dt_max, both
#: scenes (docs/validation_solver.md, "Long steps")
LONG_ROWS = [
    ("dt_max 1024 s, tol 1e-2 (no long-step rule)", SolverConfig(dt_max=_LONG), {}),
    (
        "dt_max 1024 s, tol 3e-3 (no long-step rule)",
        SolverConfig(dt_max=_LONG, error_tolerance=3e-3),
        {},
    ),
    (
        "dt_max 1024 s, tol 1e-3 (no long-step rule)",
        SolverConfig(dt_max=_LONG, error_tolerance=1e-3),
        {},
    ),
    ("long steps tau 1 s, dt_max 1024 s, tol 3e-2", _long(tol=3e-2), {}),
    ("long steps tau 1 s, dt_max 1024 s, tol 1e-2", _long(), {}),
    ("long steps tau 1 s, dt_max 1024 s, tol 3e-3", _long(tol=3e-3), {}),
    ("long steps tau 1 s, dt_max 1024 s, tol 1e-3", _long(tol=1e-3), {}),
    ("long steps tau 0.5 s, dt_max 1024 s, tol 1e-2", _long(tau=0.5), {}),
    ("long steps tau 2 s, dt_max 1024 s, tol 1e-2", _long(tau=2.0), {}),
    ("long steps tau 1 s, f_t through c_sat, tol 1e-2", _long(**_C_SAT), {}),
]
WP_ROWS = [
    ("default: tol 1e-2, dt_max 2 s", SolverConfig(), {}),
    ("f_t through c_sat (default before), tol 1e-2", SolverConfig(**_C_SAT), {}),
    ("f_t through c_sat, tol 3e-3", SolverConfig(error_tolerance=3e-3, **_C_SAT), {}),
    ("f_t through c_sat, dt_max unbounded", SolverConfig(dt_max=_FREE, **_C_SAT), {}),
    ("tol 3e-3", SolverConfig(error_tolerance=3e-3), {}),
    ("tol 1e-3", SolverConfig(error_tolerance=1e-3), {}),
    ("tol 1e-2, dt_max unbounded", SolverConfig(dt_max=_FREE), {}),
    ("fixed dt 2 s", _fixed(2.0), {}),
    ("fixed dt 1 s", _fixed(1.0), {}),
    ("fixed dt 0.5 s", _fixed(0.5), {}),
    ("fixed dt 0.25 s", _fixed(0.25), {}),
    ("volume norm, tol 1e-2, dt_max unbounded", SolverConfig(dt_max=_FREE), {"norm": _volume_norm}),
    (
        "volume norm, tol 3e-3, dt_max unbounded",
        SolverConfig(dt_max=_FREE, error_tolerance=3e-3),
        {"norm": _volume_norm},
    ),
    (
        "volume norm, tol 1e-3, dt_max unbounded",
        SolverConfig(dt_max=_FREE, error_tolerance=1e-3),
        {"norm": _volume_norm},
    ),
    ("volume norm, tol 1e-2, dt_max 2 s", SolverConfig(), {"norm": _volume_norm}),
    (
        "volume norm, tol 3e-3, dt_max 2 s",
        SolverConfig(error_tolerance=3e-3),
        {"norm": _volume_norm},
    ),
    ("W-filtered, tol 1e-2, dt_max 2 s", SolverConfig(), {"norm": _filtered_norm}),
    (
        "W-filtered, tol 1e-3, dt_max unbounded",
        SolverConfig(dt_max=_FREE, error_tolerance=1e-3),
        {"norm": _filtered_norm},
    ),
    ("default + dt <= 0.1 s for t < 250 s", SolverConfig(), {"window": (0.0, 250.0, 0.1)}),
    ("default + dt <= 0.1 s for t >= 250 s", SolverConfig(), {"window": (250.0, math.inf, 0.1)}),
    ("R_cav crossings located, tol 1e-2", SolverConfig(), _LOC),
    ("R_cav crossings located, fixed dt 1 s", _fixed(1.0), _LOC),
    ("R_cav crossings located, fixed dt 0.5 s", _fixed(0.5), _LOC),
    ("R_cav crossings located, fixed dt 0.25 s", _fixed(0.25), _LOC),
    ("no dt snapping, tol 1e-2", SolverConfig(), {"snap": False}),
    ("no dt snapping, tol 3e-3", SolverConfig(error_tolerance=3e-3), {"snap": False}),
    ("located, width ladder 1024 rungs, fixed dt 1 s", _fixed(1.0), {**_LOC, "ladder": 1024}),
    ("located, width ladder 1024 rungs, fixed dt 0.5 s", _fixed(0.5), {**_LOC, "ladder": 1024}),
    ("located, width ladder 1024 rungs, fixed dt 0.25 s", _fixed(0.25), {**_LOC, "ladder": 1024}),
    ("located, no carried self-field, fixed dt 2 s", _fixed(2.0), {**_LOC, "carried": False}),
    ("located, no carried self-field, fixed dt 1 s", _fixed(1.0), {**_LOC, "carried": False}),
    ("located, no carried self-field, fixed dt 0.5 s", _fixed(0.5), {**_LOC, "carried": False}),
    ("located, no carried self-field, fixed dt 0.25 s", _fixed(0.25), {**_LOC, "carried": False}),
    ("no f_t, tol 1e-2", SolverConfig(), {"drift": _no_drift}),
    ("no f_t, fixed dt 1 s", _fixed(1.0), {"drift": _no_drift}),
    ("no f_t, fixed dt 0.5 s", _fixed(0.5), {"drift": _no_drift}),
    ("located + no f_t, fixed dt 1 s", _fixed(1.0), _LOC_NO_FT),
    ("located + no f_t, fixed dt 0.5 s", _fixed(0.5), _LOC_NO_FT),
    ("located + no f_t, fixed dt 0.25 s", _fixed(0.25), _LOC_NO_FT),
    ("located + no f_t, fixed dt 0.125 s", _fixed(0.125), _LOC_NO_FT),
    ("f_t with read drift, tol 1e-2", SolverConfig(), {"drift": _read_drift}),
    ("f_t with read drift, tol 3e-3", SolverConfig(error_tolerance=3e-3), {"drift": _read_drift}),
    ("located + f_t with read drift, fixed dt 2 s", _fixed(2.0), _LOC_READ),
    ("located + f_t with read drift, fixed dt 1 s", _fixed(1.0), _LOC_READ),
    ("located + f_t with read drift, fixed dt 0.5 s", _fixed(0.5), _LOC_READ),
    *LONG_ROWS,
]
#: part 3 on the slow quench (alpha = 1e-6, the scene etd2's f_t was introduced for)
WP_SLOW_ROWS = [
    ("default: tol 1e-2, dt_max 2 s", SolverConfig(), {}),
    ("f_t through c_sat (default before), tol 1e-2", SolverConfig(**_C_SAT), {}),
    ("tol 1e-3, dt_max 2 s (the reference before)", SolverConfig(error_tolerance=1e-3), {}),
    (
        "f_t through c_sat, tol 1e-2, dt_max unbounded",
        SolverConfig(dt_max=_FREE, **_C_SAT),
        {},
    ),
    (
        "f_t through c_sat, tol 3e-3, dt_max unbounded",
        SolverConfig(dt_max=_FREE, error_tolerance=3e-3, **_C_SAT),
        {},
    ),
    ("tol 1e-2, dt_max unbounded", SolverConfig(dt_max=_FREE), {}),
    ("tol 3e-3, dt_max unbounded", SolverConfig(dt_max=_FREE, error_tolerance=3e-3), {}),
    ("no f_t, tol 1e-2, dt_max unbounded", SolverConfig(dt_max=_FREE), {"drift": _no_drift}),
    ("f_t with read drift, tol 1e-2, dt_max 2 s", SolverConfig(), {"drift": _read_drift}),
    (
        "f_t with read drift, tol 1e-2, dt_max unbounded",
        SolverConfig(dt_max=_FREE),
        {"drift": _read_drift},
    ),
    (
        "f_t with read drift, tol 3e-3, dt_max unbounded",
        SolverConfig(dt_max=_FREE, error_tolerance=3e-3),
        {"drift": _read_drift},
    ),
    *LONG_ROWS,
]


def _wp_table(params, box, droplets, reference, rows, label):
    """One work-precision table: ``reference`` (name, config) first, then ``rows``."""
    t_end = params.t_final
    stats_of = DropletStatistics(params.R_cav, box.volume)

    def run(name, config, patches):
        with _patched(**patches):
            start, cpu = time.perf_counter(), time.process_time()
            res = simulate_droplets(
                params, box, droplets, t_end=t_end, save_times=[t_end], config=config
            )
            wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        st = stats_of.compute(res.final_radii)
        print(f"  {name}: {res.diagnostics['steps']} steps, {wall:.1f} s", flush=True)
        return {
            "method": name,
            "steps": res.diagnostics["steps"],
            "wall_s": wall,
            "cpu_s": cpu,
            "load": os.getloadavg()[0],
            "cavitated": st.count,
            "mean_R": st.mean_radius,
            "std_R": st.std_radius,
            "conservation_error": res.diagnostics["conservation_error"],
            "radii": res.final_radii,
        }

    out = [run(*reference, {})]
    ref_radii = out[0]["radii"]
    cav = ref_radii > params.R_cav
    out += [run(*row) for row in rows]
    for r in out:
        dR = r.pop("radii") - ref_radii
        r["d_cavitated"] = r["cavitated"] - out[0]["cavitated"]
        r["d_mean_R"] = r["mean_R"] - out[0]["mean_R"]
        r["d_std_R"] = r["std_R"] - out[0]["std_R"]
        r["rms_dR_cavitated"] = float(np.sqrt(np.mean(dR[cav] ** 2))) if cav.any() else None
        r["max_dR"] = float(np.abs(dR).max())
    return {"label": label, "box_um": box.length, "h_um": box.spacing, "rows": out}


def work_precision(args) -> list[dict]:
    """Part 3: etd2's step error against a tight reference (see the module docstring)."""
    box = Box(length=args.wp_box, spacing=args.wp_grid_spacing)
    print(f"part 3: work-precision, L = {box.length} um, h = {box.spacing} um", flush=True)
    tol = args.wp_reference_tol
    # the references take f_t through c_sat (not the default's background rate): at tol 1e-4 that
    # takes 18577 steps on this scene and agrees with fixed dt 0.125 s, crossings located, no f_t
    # (a third scheme) to 2.3e-5 um; the background term takes 3433 steps at tol 1e-4 and is
    # itself ~2.5e-4 um off (its located fixed-step rows stop converging there)
    ref = (
        f"reference: tol {tol:g}, dt_max 2 s, f_t through c_sat",
        SolverConfig(error_tolerance=tol, **_C_SAT),
    )
    rows = WP_ROWS if not args.quick else WP_ROWS[:2]
    if args.wp_rows:
        rows = [r for r in WP_ROWS if r[0] in args.wp_rows]
    tables = [
        _wp_table(
            PARAMS,
            box,
            sample_droplets(PARAMS, box.length, rng=args.seed),
            ref,
            rows,
            f"Fig. 3 scene, seed {args.seed}",
        )
    ]
    if not (args.quick or args.wp_no_slow):
        slow = PARAMS.replace(alpha=1e-6)
        # not tol 1e-3 at dt_max 2 s (the reference until 2026-12-22): that took the default's
        # steps (7981 against 7961, dt_max-limited), so it measured the default's error as 4e-5
        # um where tol 1e-4 at dt_max 0.5 s or 1 s (which agree to 1.3e-5 um) give 2.5e-4
        # (f_t through c_sat: 45305 steps, 1.3e-5 um rms from the same at dt_max 1 s; with the
        # background term, 31906 steps, the two references differ by ~5e-5 um in std R)
        slow_ref = (
            "reference: tol 1e-4, dt_max 0.5 s, f_t through c_sat",
            SolverConfig(error_tolerance=1e-4, dt_max=0.5, **_C_SAT),
        )
        tables.append(
            _wp_table(
                slow,
                box,
                sample_droplets(slow, box.length, rng=3),
                slow_ref,
                WP_SLOW_ROWS,
                "slow quench: the Fig. 3 set at alpha = 1e-6 (t_final 15900 s), seed 3",
            )
        )
    return tables


def one_size(L: float, h: float, seed: int, max_steps: int | None = None) -> dict:
    """Part 2, one row (run in a fresh process so that its peak memory is its own).

    ``max_steps``: stop there (a box too large to finish; :func:`scaling` extrapolates).
    """
    box = Box(length=L, spacing=h)
    droplets = sample_droplets(PARAMS, L, rng=seed)
    start, cpu = time.perf_counter(), time.process_time()
    res = simulate_droplets(
        PARAMS,
        box,
        droplets,
        t_end=PARAMS.t_final,
        save_times=[PARAMS.t_final],
        max_steps=max_steps,
    )
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    stats = DropletStatistics(PARAMS.R_cav, box.volume).compute(res.final_radii)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    d = res.diagnostics
    finished = d["stop_reason"] == "t_end"
    return {
        "finished": finished,
        "t_reached": d["t"],
        "L_um": L,
        "h_um": h,
        "cells": box.cells**3,
        "droplets": len(droplets),
        "cavitated": stats.count,
        "n_per_um3": stats.density,
        "n_rel_error": 1 / math.sqrt(stats.count) if stats.count else None,
        "mean_R": stats.mean_radius,
        "steps": d["steps"],
        "wall_s": wall,
        "cpu_s": cpu,
        "ms_per_step": 1e3 * wall / d["steps"],
        "peak_rss_GiB": peak / 2**30,
        "conservation_error": d["conservation_error"],
    }


def scaling(args) -> list[dict]:
    rows = []
    for L in args.sizes:
        print(f"part 2: L = {L} um ...", flush=True)
        cmd = [sys.executable, __file__, "--one-size", str(L), "--grid-spacing-scaling"]
        cmd += [str(args.grid_spacing_scaling), "--seed", str(args.seed)]
        if L >= args.extrapolate_from:
            cmd += ["--max-steps", str(args.extrapolate_steps)]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            print(done.stderr[-2000:], flush=True)
            rows.append({"L_um": L, "failed": done.stderr.strip().splitlines()[-1:]})
            continue
        rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
        r = rows[-1]
        print(f"  {r['wall_s']:.1f} s, {r['steps']} steps, {r['peak_rss_GiB']:.2f} GiB", flush=True)
    # an unfinished (large) box: its time per step times the steps of the largest finished box
    # (the step count hardly grows with L: the fastest droplet sets dt)
    finished = [r for r in rows if r.get("finished")]
    for r in rows:
        if "finished" in r and not r["finished"] and finished:
            r["steps_estimated"] = max(f["steps"] for f in finished)
            r["wall_s"] = r["ms_per_step"] * 1e-3 * r["steps_estimated"]
            r["cpu_s"] *= r["steps_estimated"] / r["steps"]
    return rows


def _cell(v, fmt):
    if v is None:
        return "-"
    return format(v, fmt) if isinstance(v, (int, float)) else str(v)


def markdown_work_precision(wp) -> list[str]:
    lines = []
    for table in wp:
        rows, ref = table["rows"], table["rows"][0]

        def rel(d, v):
            return f"{d / v:+.2%}" if v else "-"

        lines += [
            "",
            f"Work-precision of etd2 ({table['label']}), L = {table['box_um']:g} um, "
            f"h = {table['h_um']:g} um, {ref['cavitated']} cavitated droplets, one process, "
            f"against the first row (<R> = {ref['mean_R']:.5f} um, std R = {ref['std_R']:.5f} um):",
            "",
            "| run | steps | wall (s) | CPU (s) | load | d n | d <R> (um) | d std R (um) "
            "| d std R / std R | rms dR, cavitated (um) | max dR, all (um) |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            lines.append(
                f"| {r['method']} | {r['steps']} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} "
                f"| {r['load']:.1f} | {r['d_cavitated']:+d} | {r['d_mean_R']:+.5f} "
                f"| {r['d_std_R']:+.5f} | {rel(r['d_std_R'], ref['std_R'])} "
                f"| {_cell(r['rms_dR_cavitated'], '.1e')} | {r['max_dR']:.1e} |"
            )
    return lines


def markdown(rows1, rows2, args, wp=None) -> str:
    load = os.getloadavg()
    lines = [
        f"Measured {time.strftime('%Y-%m-%d %H:%M')} on {platform.node()} "
        f"({os.cpu_count()} cores; load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} "
        "-- a shared machine: compare ratios within a table, not absolute times). "
        f"Command: `python bench/bench_validation.py {' '.join(args.argv)}`.",
    ]
    if rows1:
        lines += _markdown_compare(rows1, args)
    if rows2:
        lines += _markdown_scaling(rows2, args)
    if wp:
        lines += markdown_work_precision(wp)
    return "\n".join(lines) + "\n"


def _markdown_compare(rows1, args) -> list[str]:
    lines = [
        "",
        f"Fig. 3 scene, L = {args.box} um, h = {args.grid_spacing} um, seed {args.seed}, one process "
        f"(after a warm-up run of {args.warm_up_s:.2f} s that loads the compiled kernels, "
        "numba, once per process; the scaling rows below include it):",
        "",
        "| method | integrator | coupling | wall (s) | x default | CPU (s) | x default (CPU) "
        "| steps | ms/step | cavitated | mean R (um) | std R (um) | conservation | note |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows1:
        note = r.get("extrapolated_from") or ""
        if "max_dR_vs_ours" in r:
            note += f"; our explicit point run: same {r['ours_steps_to_same_t']} steps, "
            note += (
                f"max dR {r['max_dR_vs_ours']:.1e} um; compile {r['compile_s']:.1f} s not counted"
            )
        note = ("extrapolated from " + note) if r.get("extrapolated_from") else note.lstrip("; ")
        lines.append(
            f"| {r['method']} | {r['integrator']} | {r['coupling']} | {_cell(r['wall_s'], '.2f')} "
            f"| {_cell(r['time_vs_default'], '.1f')} | {_cell(r['cpu_s'], '.2f')} "
            f"| {_cell(r['cpu_vs_default'], '.1f')} | {r['steps']} "
            f"| {_cell(r['ms_per_step'], '.2f')} | {_cell(r.get('cavitated'), 'd')} "
            f"| {_cell(r.get('mean_R'), '.4f')} | {_cell(r.get('std_R'), '.4f')} "
            f"| {_cell(r.get('conservation_error'), '.1e')} | {note} |"
        )
    return lines


def _markdown_scaling(rows2, args) -> list[str]:
    lines = [
        "",
        f"Scaling, our default, h = {args.grid_spacing_scaling} um, each size in a fresh process:",
        "",
        "| L (um) | cells | droplets | cavitated | n (1/um^3) | n error (1/sqrt N) | steps "
        "| wall (s) | CPU (s) | ms/step | peak RSS (GiB) | conservation |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows2:
        if "failed" in r:
            lines.append(f"| {r['L_um']} | failed: {r['failed']} |")
            continue
        if r["finished"]:
            counts = f"{r['cavitated']} | {r['n_per_um3']:.3e} | {_cell(r['n_rel_error'], '.1%')}"
            wall = f"{r['wall_s']:.1f} | {r['cpu_s']:.1f}"
        else:  # extrapolated: the first steps, before cavitation
            counts = f"- | - | - (stopped at t = {r['t_reached']:.3g} s)"
            wall = f"~{r['wall_s']:.0f} ({r.get('steps_estimated')} steps x ms/step) | ~{r['cpu_s']:.0f}"
        lines.append(
            f"| {r['L_um']:g} | {r['cells']} | {r['droplets']} | {counts} | {r['steps']} "
            f"| {wall} | {r['ms_per_step']:.1f} | {r['peak_rss_GiB']:.2f} "
            f"| {r['conservation_error']:.1e} |"
        )
    return lines


def fft_threads(args) -> list[dict]:
    """``--fft-threads``: our default with all scipy.fft threads against one, interleaved
    (all, one, all, one) on the same droplets in this process, per box of ``--sizes``
    (boxes >= ``--extrapolate-from`` run ``--extrapolate-steps`` steps); the answers must agree
    to the bit (the sum of the final radii is printed)."""
    warm = Box(length=40.0, spacing=args.grid_spacing_scaling)
    simulate_droplets(PARAMS, warm, sample_droplets(PARAMS, warm.length, rng=1), t_end=20.0)
    rows = []
    for L in args.sizes:
        box = Box(
            length=L, spacing=args.grid_spacing if L == args.box else args.grid_spacing_scaling
        )
        droplets = sample_droplets(PARAMS, L, rng=args.seed)
        steps = args.extrapolate_steps if L >= args.extrapolate_from else None
        for workers in (-1, 1, -1, 1):
            start, cpu = time.perf_counter(), time.process_time()
            res = simulate_droplets(
                PARAMS,
                box,
                droplets,
                t_end=PARAMS.t_final,
                save_times=[PARAMS.t_final],
                config=SolverConfig(fft_workers=workers),
                max_steps=steps,
            )
            row = {
                "L_um": L,
                "h_um": box.spacing,
                "fft_workers": workers,
                "wall_s": time.perf_counter() - start,
                "cpu_s": time.process_time() - cpu,
                "steps": res.diagnostics["steps"],
                "sum_R": float(res.final_radii.sum()),
                "load": os.getloadavg()[0],
            }
            rows.append(row)
            print(
                f"L {L} um, h {box.spacing} um, fft_workers {workers:+d}: wall {row['wall_s']:.2f} s, "
                f"CPU {row['cpu_s']:.2f} s, {row['steps']} steps, sum R {row['sum_R']!r}, "
                f"load {row['load']:.1f}",
                flush=True,
            )
    return rows


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--box", type=float, default=200.0, help="part 1: box side L in um")
    ap.add_argument("--grid-spacing", type=float, default=4.0, help="part 1: h in um")
    ap.add_argument("--t-end", type=float, default=None, help="part 1: end time (default t_final)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--explicit-steps", type=int, default=2000)
    ap.add_argument("--explicit-full", action="store_true")
    ap.add_argument("--pypde-steps", type=int, default=2000, help="0: skip py-pde")
    ap.add_argument("--pypde-backend", default="numba", choices=["numba", "scipy"])
    ap.add_argument("--sizes", type=float, nargs="*", default=[100.0, 200.0, 400.0])
    ap.add_argument("--grid-spacing-scaling", type=float, default=5.0)
    ap.add_argument(
        "--quick", action="store_true", help="60 um, h = 6, 20 s, 50 steps, sizes 40 60"
    )
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    ap.add_argument("--md", default=str(ROOT / "bench" / "bench_validation.md"))
    ap.add_argument(
        "--extrapolate-from",
        type=float,
        default=math.inf,
        help="boxes this large (um) run --extrapolate-steps steps only, the time extrapolated",
    )
    ap.add_argument("--extrapolate-steps", type=int, default=40)
    ap.add_argument(
        "--work-precision", action="store_true", help="part 3: etd2's step error vs a reference"
    )
    ap.add_argument("--wp-box", type=float, default=100.0, help="part 3: box side in um")
    ap.add_argument("--wp-grid-spacing", type=float, default=5.0, help="part 3: h in um")
    ap.add_argument("--wp-reference-tol", type=float, default=1e-4, help="part 3: reference tol")
    ap.add_argument("--wp-rows", nargs="*", default=None, help="part 3: only the rows so named")
    ap.add_argument("--wp-no-slow", action="store_true", help="part 3: skip the slow quench")
    ap.add_argument("--skip-compare", action="store_true", help="skip part 1")
    ap.add_argument(
        "--fft-threads",
        action="store_true",
        help="only: all scipy.fft threads vs one, interleaved, per box of --sizes (prints)",
    )
    ap.add_argument("--one-size", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--max-steps", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    args.argv = argv
    if args.one_size is not None:
        row = one_size(args.one_size, args.grid_spacing_scaling, args.seed, args.max_steps)
        print(dumps_json(row))
        return 0
    if args.fft_threads:
        rows = fft_threads(args)
        if args.json:
            write_json_atomic(args.json, {"fft_threads": rows})
        return 0
    if args.quick:
        args.box, args.grid_spacing, args.t_end = 60.0, 6.0, 20.0
        args.explicit_steps, args.pypde_steps = 50, min(args.pypde_steps, 50)
        args.sizes, args.grid_spacing_scaling = [40.0, 60.0], 5.0
    if args.quick and args.work_precision:
        args.wp_box, args.wp_grid_spacing, args.wp_reference_tol = 40.0, 5.0, 1e-3
    rows1 = [] if args.skip_compare else compare(args)
    rows2 = scaling(args) if args.sizes else []
    wp = work_precision(args) if args.work_precision else None
    text = markdown(rows1, rows2, args, wp)
    print(text)
    if not args.quick and args.md:
        write_text_atomic(args.md, text)
    if args.json:
        write_json_atomic(args.json, {"scene": rows1, "scaling": rows2, "work_precision": wp})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
