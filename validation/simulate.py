"""The time loop of the 3D solver: stepping, output times, stopping, checkpoints and progress.

The state is (t, field c on the grid, droplet volumes V_i); the dynamics live in
:mod:`~elastocav.validation.integrators`; observers (progress bar, radius and field recorders,
checkpoint writer) are called by the loop. Ctrl-C stops the loop cleanly: the result keeps the last
state, stop reason ``"interrupted"``, and a checkpoint is written if one was requested.

Droplets that nucleate during the run (:mod:`~elastocav.validation.nucleation`) occupy
fixed-capacity arrays: until its time a droplet is padding with V = 0; the loop lands a step on
each nucleation time, gives the droplet its radius and takes that material from the field through
the droplet's kernel, so the total material stays conserved.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import os
import time

import h5py
import numpy as np
from tqdm.auto import tqdm

import elastocav
from elastocav.parameters import Parameters
from elastocav.protocols import CoolingProtocol
from elastocav.storage import write_hdf5_atomic
from elastocav.validation.droplets import Droplets
from elastocav.validation.dynamics import radii_from_volumes, volumes_from_radii
from elastocav.validation.grid import Box
from elastocav.validation.integrators import Integrator, SolverConfig, Stepper
from elastocav.validation.nucleation import NucleationEvents
from elastocav.validation.results import SimulationResult

__all__ = ["compute_material", "simulate_droplets"]

_LADDER = 8  # fast dt snaps to dt_max * 2^(-k/8): caches of propagators and self-sums hit


def compute_material(field: np.ndarray, volumes: np.ndarray, box: Box, c_in: float) -> float:
    """Total droplet material: sum_j c_j h^3 + c_in sum_i V_i (in units of nu^-1 um^3)."""
    return float(np.sum(field) * box.cell_volume + c_in * np.sum(volumes))


def _config_dict(config: SolverConfig) -> dict:
    out = {}
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        out[f.name] = v.value if isinstance(v, enum.Enum) else v
    return out


def _snap(dt: float, dt_max: float) -> float:
    k = math.ceil(-_LADDER * math.log2(dt / dt_max) - 1e-9)
    return dt_max * 2.0 ** (-max(k, 0) / _LADDER)


def simulate_droplets(
    params: Parameters,
    box: Box,
    droplets: Droplets,
    *,
    t_end: float,
    config: SolverConfig | None = None,
    save_times=None,
    field_times=(),
    protocol=None,
    c_initial: float | None = None,
    initial_radii=None,
    progress: bool = False,
    checkpoint: str | os.PathLike | None = None,
    checkpoint_every: int = 1000,
    resume: bool = False,
    max_steps: int | None = None,
    nucleation: NucleationEvents | None = None,
) -> SimulationResult:
    """Simulate immobile droplets growing in the dilute field of a 3D box (Eqs. [Phi_eq]-[quench]).

    Args:
        params: physical parameters.
        box: box and grid.
        droplets: positions and thresholds (:func:`~elastocav.validation.droplets.sample_droplets`).
        t_end: end time in s.
        config: numerical settings (default: fast integrator, sphere coupling).
        save_times: times (s) at which radii are recorded; default 51 equally spaced in [0, t_end].
        field_times: times (s) at which the field is stored.
        protocol: object with ``c_sat(t)``; default ``CoolingProtocol.from_parameters(params)``.
        c_initial: uniform initial concentration (1/nu); default c0 (the paper's c(x, 0) = c0).
        initial_radii: R_i(0) in um; default ell for all droplets (the paper's initial condition).
        progress: show a tqdm progress bar.
        checkpoint: HDF5 path of a checkpoint written every ``checkpoint_every``
            steps and at the end.
        checkpoint_every: steps between checkpoints.
        resume: continue from ``checkpoint`` if the file exists (same answer as
            an uninterrupted run).
        max_steps: stop after this many steps (stop reason ``"max_steps"``).
        nucleation: droplets that appear during the run
            (:func:`~elastocav.validation.nucleation.sample_nucleation`); those after t_end are
            ignored. They follow the initial droplets in the result's arrays (radius 0 before
            their time; ``nucleation_times`` records when each appeared). The fast integrator
            restarts its step control (dt_initial) at each nucleation.

    Returns:
        :class:`~elastocav.validation.results.SimulationResult`.
    """
    config = SolverConfig() if config is None else config
    protocol = CoolingProtocol.from_parameters(params) if protocol is None else protocol
    if not (math.isfinite(t_end) and t_end >= 0):
        raise ValueError(f"parameter t_end={t_end!r} outside the allowed range: finite >= 0")
    if save_times is None:
        save_times = np.linspace(0.0, t_end, 51)
    save_times = np.unique(np.clip(np.asarray(save_times, dtype=float), 0.0, t_end))
    field_times = np.unique(np.clip(np.asarray(field_times, dtype=float), 0.0, t_end))
    N0 = len(droplets)
    if nucleation is not None:
        late = nucleation.times <= t_end
        nuc_times = np.concatenate([np.full(N0, np.nan), nucleation.times[late]])
        positions = np.concatenate([droplets.positions, nucleation.positions[late]])
        thresholds = np.concatenate([droplets.thresholds, nucleation.thresholds[late]])
        V_nuc = float(volumes_from_radii(nucleation.radius))
    else:
        nuc_times, positions, thresholds = (
            np.full(N0, np.nan),
            droplets.positions,
            droplets.thresholds,
        )
        V_nuc = 0.0
    N = len(thresholds)
    stops = np.unique(np.concatenate([save_times, field_times, [t_end], nuc_times[N0:]]))
    stepper = Stepper(params, box, positions, thresholds, protocol, config)

    # ---- initial state (or the checkpointed one)
    c_init = params.c0 if c_initial is None else float(c_initial)
    field = np.full(box.shape, c_init)
    V = np.zeros(N)  # padding (V = 0) until a nucleated droplet appears
    if initial_radii is None:
        V[:N0] = float(volumes_from_radii(params.ell))
    else:
        V[:N0] = volumes_from_radii(np.broadcast_to(np.asarray(initial_radii, float), (N0,)))
    pending = np.flatnonzero(~np.isnan(nuc_times))  # not yet nucleated (times increase)
    t, steps, dt_last, q_last, dt_prev = 0.0, 0, None, None, None
    dt_lo, dt_hi, wall_before = math.inf, 0.0, 0.0
    rec_t, rec_R, rec_ft, rec_f = [], [], [], []
    t_cav = np.full(N, np.nan)
    material0 = compute_material(field, V, box, params.c_in)
    if resume and checkpoint is not None and os.path.exists(checkpoint):
        with h5py.File(checkpoint, "r") as h5:
            old = SimulationResult.read(h5)
            st = h5["state"]
            field, V = np.array(st["field"]), np.array(st["volumes"])
            q_last = np.array(st["q_last"]) if "q_last" in st else None
            t, steps = float(st.attrs["t"]), int(st.attrs["steps"])
            dt_last = float(st.attrs["dt_last"]) if st.attrs["dt_last"] >= 0 else None
            dt_prev = float(st.attrs["dt_prev"]) if st.attrs["dt_prev"] >= 0 else None
        d = old.diagnostics
        dt_lo, dt_hi, wall_before = d["dt_min"] or math.inf, d["dt_max"] or 0.0, d["wall_time"]
        material0 = d["material_initial"]
        rec_t, rec_R = list(old.times), list(old.radii)
        rec_ft, rec_f = list(old.field_times), list(old.fields)
        t_cav = old.cavitation_times.copy()
        pending = pending[nuc_times[pending] > t * (1 + 1e-12)]

    def record(t_now):
        if np.any(np.isclose(save_times, t_now, rtol=0, atol=1e-9 * max(1.0, t_end))) and (
            not rec_t or t_now > rec_t[-1]
        ):
            rec_t.append(t_now)
            rec_R.append(radii_from_volumes(V))
        if np.any(np.isclose(field_times, t_now, rtol=0, atol=1e-9 * max(1.0, t_end))) and (
            not rec_ft or t_now > rec_ft[-1]
        ):
            rec_ft.append(t_now)
            rec_f.append(field.copy())

    def result(stop_reason, wall):
        material = compute_material(field, V, box, params.c_in)
        diag = {
            "steps": steps,
            "dt_min": dt_lo if math.isfinite(dt_lo) else None,
            "dt_max": dt_hi if dt_hi > 0 else None,
            "wall_time": wall,
            "seed": droplets.seed,
            "stop_reason": stop_reason,
            "t": t,
            "material_initial": material0,
            "material_final": material,
            "conservation_error": abs(material - material0) / abs(material0) if material0 else 0.0,
            "integrator": config.integrator.value,
            "coupling": config.coupling.value,
            "version": elastocav.__version__,
            "nucleation_seed": None if nucleation is None else nucleation.seed,
            "nucleation_rate": None if nucleation is None else nucleation.rate,
            "nucleated": int(N - N0 - len(pending)),
        }
        n = box.cells
        return SimulationResult(
            params=params,
            box=box,
            config=_config_dict(config),
            positions=positions,
            thresholds=thresholds,
            times=np.array(rec_t, dtype=float),
            radii=np.array(rec_R, dtype=float).reshape(len(rec_t), N),
            cavitation_times=t_cav.copy(),
            nucleation_times=nuc_times.copy(),
            field_times=np.array(rec_ft, dtype=float),
            fields=np.array(rec_f, dtype=float).reshape(len(rec_ft), n, n, n),
            diagnostics=diag,
        )

    def write_checkpoint(stop_reason, wall):
        res = result(stop_reason, wall)

        def writer(h5):
            res.write(h5)
            st = h5.create_group("state")
            st.create_dataset("field", data=field)
            st.create_dataset("volumes", data=V)
            if q_last is not None:
                st.create_dataset("q_last", data=q_last)
            st.attrs["t"] = t
            st.attrs["steps"] = steps
            st.attrs["dt_last"] = -1.0 if dt_last is None else dt_last
            st.attrs["dt_prev"] = -1.0 if dt_prev is None else dt_prev

        write_hdf5_atomic(checkpoint, writer)

    if steps == 0:
        record(0.0)
    start = time.perf_counter()
    stop_reason = "t_end"
    bar = tqdm(total=t_end, initial=t, disable=not progress, unit="s", desc="simulate")
    try:
        while t < t_end * (1 - 1e-12):
            if max_steps is not None and steps >= max_steps:
                stop_reason = "max_steps"
                break
            dt = stepper.next_dt(field, V, t, q_last, dt_last)
            if config.integrator is Integrator.FAST:
                dt = _snap(dt, config.dt_max)
            next_stop = float(stops[np.searchsorted(stops, t * (1 + 1e-12) + 1e-12, side="right")])
            hit = t + dt >= next_stop * (1 - 1e-12)
            step_dt = next_stop - t if hit else dt
            # the self-field history sum uses the step size of the steps before (the last real one)
            field, V, q_last = stepper.step(field, V, t, step_dt, dt_history=dt_prev or step_dt)
            dt_prev, dt_last = step_dt, dt  # only after a completed step (Ctrl-C safe)
            t_new = next_stop if hit else t + step_dt
            bar.update(t_new - t)
            t = t_new
            steps += 1
            dt_lo, dt_hi = min(dt_lo, step_dt), max(dt_hi, step_dt)
            if len(pending) and nuc_times[pending[0]] <= t * (1 + 1e-12):
                born = pending[nuc_times[pending] <= t * (1 + 1e-12)]
                pending = pending[len(born) :]
                amounts = np.zeros(N)
                amounts[born] = params.c_in * V_nuc
                field = stepper.remove_material(field, amounts)
                V[born] = V_nuc
                dt_last = None  # restart the step control: the new droplet has no flux history
            new_cav = np.isnan(t_cav) & (V > volumes_from_radii(params.R_cav))
            t_cav[new_cav] = t
            if not (
                np.isfinite(V).all() and np.isfinite(field.flat[:: max(1, field.size // 97)]).all()
            ):
                stop_reason = "nonfinite"
                break
            record(t)
            if checkpoint is not None and steps % checkpoint_every == 0:
                write_checkpoint("checkpoint", wall_before + time.perf_counter() - start)
    except KeyboardInterrupt:
        stop_reason = "interrupted"
    finally:
        bar.close()
    wall = wall_before + time.perf_counter() - start
    if checkpoint is not None:
        write_checkpoint(stop_reason, wall)
    return result(stop_reason, wall)
