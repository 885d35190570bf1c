r"""Time steppers of the 3D solver, one class per scheme, all with the same small API.

Each advances the semi-discrete system of :mod:`~elastocav.validation.exchange` (7-point
Laplacian, droplets through the coupling), which conserves the total material
:math:`\sum_j c_j h^3 + c_\mathrm{in}\sum_i V_i` exactly: the droplets gain what the kernels
remove, and both boundary conditions conserve the field sum.

* :class:`ExplicitEulerStepper` (``explicit``, the paper's method): forward Euler for field and
  droplets, dt <= safety * h^2/(6D) and dt <= safety / (droplet exchange rate).
* :class:`LieSplittingStepper` (``fast``): Lie splitting. (1) Exchange: fluxes from the current
  field with the droplet's own equilibrium concentration linearly implicit (stable for any dt on
  the stiff Breakage ramp), removed from the kernel cells at once; (2) diffusion: the exact
  propagator (cosine transform for no-flux walls, Fourier for periodic) over dt -- no stability
  limit tied to h. dt adapts so that no radius changes by more than ``growth_tolerance`` per
  step, capped at ``dt_max``; it snaps to the ladder dt_max 2^(-k/8) so that the caches of
  propagators and self-sums hit. First order in dt.
* :class:`ExponentialRosenbrockStepper` (``etd2``, default): second order in dt -- the field by
  an exponential integrator (diffusion exact), the droplets by an L-stable Rosenbrock method,
  with step control from an embedded error estimate (see the class).

The API the loop (:mod:`~elastocav.validation.loop`) uses, and nothing else:

* ``propose_dt(state) -> dt``: the next step before the loop shortens it to land on a time;
* ``advance(state, dt) -> (field, volumes)``: the state dt later; the stepper remembers what its
  step control needs (the last fluxes and steps) only once the step is complete (Ctrl-C safe);
* ``restart()``: forget the step-control history (a droplet appeared);
* ``remove_material(field, amounts)``: the field less ``amounts[i]`` taken through droplet i's
  narrowest kernel (a nucleating droplet's material);
* ``memory()`` / ``restore(memory)``: the step-control history for checkpoints.

Adding a scheme is one subclass here with its :class:`~elastocav.validation.config.Integrator`
member as ``integrator``; :func:`make_stepper` finds it.

Fixed capacity: a droplet with V = 0 is padding (not nucleated yet). It exchanges nothing (q = 0)
and stays at V = 0; active droplets never reach 0 (V >= V_min).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from elastocav.geometry import sphere_radius, sphere_volume
from elastocav.validation import kernels
from elastocav.validation.config import Integrator, SolverConfig
from elastocav.validation.coupling import DropletCoupling
from elastocav.validation.dynamics import compute_equilibrium
from elastocav.validation.exchange import compute_exchange, exchange_field
from elastocav.validation.far_field import FarFieldRate
from elastocav.validation.grid import SpectralDiffusion, laplacian, make_propagator
from elastocav.validation.state import DropletProblem, DropletState

__all__ = [
    "ExplicitEulerStepper",
    "ExponentialRosenbrockStepper",
    "LieSplittingStepper",
    "Stepper",
    "make_stepper",
]

_REGISTRY: dict[Integrator, type[Stepper]] = {}


# The etd2 step's arithmetic on whole grids, fused: one pass per line instead of one per operator
# (3-4 temporaries of the grid's size each). The compiled loops do the operations of the numpy
# expressions in the same order on the same types (no fastmath, so no fused multiply-add), hence
# the same bits; sums stay with numpy (its pairwise order). tests/validation/test_steppers_fused.py
# checks both against each other. ``dt`` comes in the spectra's dtype (float32 transforms).
def _predictor_numpy(em1, spec, dt, phi1, s1):
    return em1 * spec - dt * phi1 * s1


def _corrector_numpy(spec_a, dt, phi2, s2, s1, spec):
    increment = spec_a - dt * phi2 * (s2 - s1)
    return increment, spec + increment


def _add_uniform_numpy(field, increment, shift):
    return field + (increment.astype(np.float64, copy=False) + shift)


_predictor_compiled = _corrector_compiled = _add_uniform_compiled = None
if kernels.numba is not None:
    # the outputs come from numpy (np.empty): numpy asks the kernel for huge pages for large
    # arrays, numba's own allocations do not, and their 4 KiB page faults made these loops
    # slower than numpy on a 200^3 grid

    @kernels.numba.njit(cache=True, nogil=True)
    def _predictor_compiled(em1, spec, dt, phi1, s1, out):  # pragma: no cover - compiled
        e, x, p, s, o = em1.ravel(), spec.ravel(), phi1.ravel(), s1.ravel(), out.ravel()
        for k in range(o.size):
            o[k] = e[k] * x[k] - dt * p[k] * s[k]

    @kernels.numba.njit(cache=True, nogil=True)
    def _corrector_compiled(spec_a, dt, phi2, s2, s1, spec, inc, modes):  # pragma: no cover
        a, p, b, c, x = spec_a.ravel(), phi2.ravel(), s2.ravel(), s1.ravel(), spec.ravel()
        i, m = inc.ravel(), modes.ravel()
        for k in range(a.size):
            v = a[k] - dt * p[k] * (b[k] - c[k])
            i[k] = v
            m[k] = x[k] + v

    @kernels.numba.njit(cache=True, nogil=True)
    def _add_uniform_compiled(field, increment, shift, out):  # pragma: no cover - compiled
        f, x, o = field.ravel(), increment.ravel(), out.ravel()
        for k in range(o.size):
            o[k] = f[k] + (np.float64(x[k]) + shift)


def _compiled(*arrays) -> bool:
    """Whether the compiled loops apply: numba installed and the grids C-contiguous (the loops
    run over the flat memory). The grids (outputs included) must have one shape: the loops do not
    broadcast and do not check bounds."""
    shape = arrays[0].shape
    if any(a.shape != shape for a in arrays):
        raise ValueError(f"grids of shapes {[a.shape for a in arrays]}: need one shape")
    return kernels.numba is not None and all(a.flags.c_contiguous for a in arrays)


def etd_predictor(em1, spec, dt, phi1, s1, out=None):
    """``em1 * spec - dt * phi1 * s1``: the modes of etd2's predictor a - c^n (into ``out``, an
    array like ``spec``, if given)."""
    dt = spec.real.dtype.type(dt)
    if not _compiled(em1, spec, phi1, s1, *([] if out is None else [out])):
        result = _predictor_numpy(em1, spec, dt, phi1, s1)
        return result if out is None else _into(out, result)
    out = np.empty_like(spec) if out is None else out
    _predictor_compiled(em1, spec, dt, phi1, s1, out)
    return out


def etd_corrector(spec_a, dt, phi2, s2, s1, spec, increment=None):
    """``(increment, spec + increment)``, increment = ``spec_a - dt * phi2 * (s2 - s1)`` (into
    ``increment``, an array like ``spec_a``, if given; the modes are always a new array)."""
    dt = spec.real.dtype.type(dt)
    if not _compiled(spec_a, phi2, s2, s1, spec, *([] if increment is None else [increment])):
        inc, modes = _corrector_numpy(spec_a, dt, phi2, s2, s1, spec)
        return (inc if increment is None else _into(increment, inc)), modes
    increment = np.empty_like(spec_a) if increment is None else increment
    modes = np.empty_like(spec_a)
    _corrector_compiled(spec_a, dt, phi2, s2, s1, spec, increment, modes)
    return increment, modes


def add_uniform(field, increment, shift: float, out=None):
    """``field + (increment + shift)`` in float64 (increment of any float dtype); into ``out``
    (a float64 grid, which may be ``increment`` itself) if given."""
    if not _compiled(field, increment, *([] if out is None else [out])):
        result = _add_uniform_numpy(field, increment, shift)
        return result if out is None else _into(out, result)
    out = np.empty(field.shape) if out is None else out
    _add_uniform_compiled(field, increment, float(shift), out)
    return out


def _into(out, values):
    out[...] = values
    return out


class Stepper:
    """Base class: the coupling, the exchange and the step-control memory of every scheme."""

    integrator: ClassVar[Integrator]

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        _REGISTRY[cls.integrator] = cls

    def __init__(self, problem: DropletProblem, config: SolverConfig):
        self.problem, self.config = problem, config
        self.params, self.box, self.protocol = problem.params, problem.box, problem.protocol
        self.thresholds = np.asarray(problem.thresholds, dtype=float)
        self.coupling = DropletCoupling(
            np.asarray(problem.positions, dtype=float).reshape(-1, 3),
            problem.box,
            config.coupling,
            width_cells=config.kernel_width_cells,
            width_radii=config.kernel_width_radii,
            cutoff=config.kernel_cutoff,
        )
        self.V_min = float(sphere_volume(1e-3 * self.params.ell))
        self.V_pad = float(sphere_volume(self.params.ell))  # stand-in volume of padding
        self.q_last: np.ndarray | None = None  # fluxes of the last completed step
        self.dt_last: float | None = None  # proposal that the last completed step came from
        self.dt_prev: float | None = None  # size of the last completed step
        self._proposal: float | None = None
        # far-field correction (coupling docstring): d c_far/dt of each droplet, estimated from
        # its background at the first evaluation of each accepted step (validation/far_field.py)
        self._far_field = config.far_field_correction and config.coupling.value == "sphere"
        # the background's rate is sampled for the correction, and for etd2's background drift
        self._background_drift = config.equilibrium_drift == "background"
        self._sample_far = self._far_field or (
            self._background_drift and config.coupling.value != "point"
        )
        self.far_field = FarFieldRate()
        self._read_now: tuple | None = None  # (t, background, m2) of the step in progress

    # ------------------------------------------------------------------ the loop's API
    def propose_dt(self, state: DropletState) -> float:
        """The next step (s) before the loop shortens it to land on an output or event time."""
        self._proposal = self._propose(state)
        return self._proposal

    def advance(self, state: DropletState, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
        """``(field, volumes, dt_taken)``: the state dt_taken <= dt later.

        dt_taken < dt only when a scheme with error control rejected dt. The step-control memory
        is updated at the end (an interrupted step leaves it as it was).
        """
        self._read_now = None
        field, volumes, q, dt_taken = self._advance(state, dt)
        self.q_last, self.dt_prev, self.dt_last = q, dt_taken, self._proposal
        if self._read_now is not None:  # the background sample of the completed step
            self.far_field.update(*self._read_now, self.params.D)
            self._read_now = None
        return field, volumes, dt_taken

    def restart(self) -> None:
        """Forget the step-control history (a droplet appeared: it has no flux history).

        The far-field rates are kept, their filter restarts (FarFieldRate.restart).
        """
        self.dt_last = None
        self.far_field.restart()

    def remove_material(self, field: np.ndarray, amounts: np.ndarray) -> np.ndarray:
        """``field`` less ``amounts[i]`` (material) taken through droplet i's narrowest kernel."""
        groups = self.coupling.groups(np.zeros(len(amounts)))
        return field - exchange_field(self.coupling, amounts, groups)

    def memory(self) -> dict:
        """Step-control history (for a checkpoint); None where there is none yet."""
        return {
            "q_last": self.q_last,
            "dt_last": self.dt_last,
            "dt_prev": self.dt_prev,
            **self.far_field.memory(),
        }

    def restore(self, memory: dict) -> None:
        """Inverse of :meth:`memory`."""
        self.q_last, self.dt_last, self.dt_prev = (
            memory.get("q_last"),
            memory.get("dt_last"),
            memory.get("dt_prev"),
        )
        self.far_field.restore(memory)

    # ------------------------------------------------------------------ per scheme
    def _propose(self, state: DropletState) -> float:
        raise NotImplementedError

    def _advance(self, state: DropletState, dt: float):
        """``(field, volumes, q, dt_taken)``."""
        raise NotImplementedError

    def _exchange(
        self,
        field,
        V,
        t_eq: float,
        dt: float,
        scheme: str,
        theta: float,
        dt_hist,
        cap=True,
        carried=None,
        *,
        t_field: float,
        first: bool = False,
    ):
        """The exchange at this state; ``t_field``: the time of ``field`` (the far-field rate is
        taken there); ``first``: the step's first evaluation, whose background feeds the rate."""
        ex = compute_exchange(
            self.coupling,
            self.params,
            self.thresholds,
            field,
            V,
            float(self.protocol.c_sat(t_eq)),
            dt=dt,
            scheme=scheme,
            theta=theta,
            tau=self.params.D * dt_hist / self.box.spacing**2,
            V_pad=self.V_pad,
            V_min=self.V_min,
            cap=cap,
            carried=carried,
            far_rate=self.far_field.at(t_field) if self._far_field else None,
        )
        if first and self._sample_far:
            background = np.where(V > 0.0, ex.background, np.nan)
            self._read_now = (t_field, background, self.coupling.second_moments(ex.groups))
        return ex


def make_stepper(problem: DropletProblem, config: SolverConfig) -> Stepper:
    """The stepper of ``config.integrator`` bound to ``problem``."""
    return _REGISTRY[config.integrator](problem, config)


class ExplicitEulerStepper(Stepper):
    """Forward Euler for field and droplets (the paper's method); see the module docstring.

    The step limit takes each droplet alone: the kernel cells relax at its exchange rate
    conductance (S/h^3 + c_eq'/c_in), S = sum_j w_j^2. Overlapping kernels (and the overlap
    correction of ``sphere``) couple them, which this limit ignores. Checked (issue 10.5): the
    overlap correction's pair terms M_ij = g_lattice - g_point are <= 0 for overlapping kernels
    (the smoothed sinks see each other less than points do), so the coupled response
    (diag - M)^-1 of the sum mode is below the diagonal one; kernels that share cells add their
    rates, but for a narrow kernel the S/h^3 term is ~18/h^2 1/s against the diffusion limit
    333/h^2 1/s (D = 50), so some 40 droplets would have to sit in one cell's kernel window before
    the shared uptake decides the step -- far above any density here (wide kernels scale with R
    and are less stiff still). Measured: 10 broken droplets of R = 2 um in a 6 um cube (kernels
    overlapping), h = 2 um: explicit + sphere stays stable at its limit and matches etd2 at tol
    1e-5 to 5e-5 um; the dense m = 3e-3 scene (81 sites in 20 um) likewise. The limit is kept (and
    with it the pinned results of tests/validation/test_loop_identity.py).
    """

    integrator = Integrator.EXPLICIT

    def _advance(self, state, dt):
        p, field, V = self.params, state.field, state.volumes
        if len(V):
            ex = self._exchange(
                field, V, state.t, dt, "euler", 0.0, dt, t_field=state.t, first=True
            )
            q = ex.q
            removed = exchange_field(self.coupling, q * dt, ex.groups)
            V = V + q * dt / p.c_in
        else:
            q, removed = np.zeros(0), 0.0
        field = field + (p.D * dt) * laplacian(field, self.box) - removed
        return field, V, q, dt

    def _propose(self, state):
        p, h, V = self.params, self.box.spacing, state.volumes
        dt = self.config.explicit_safety * h**2 / (6.0 * p.D)
        active = V > 0.0
        if active.any():
            R = sphere_radius(np.where(active, V, self.V_pad))
            groups = self.coupling.groups(R)
            c_sat = float(self.protocol.c_sat(state.t))
            _, dc_dV = compute_equilibrium(R, self.thresholds, c_sat, p)
            g = self.coupling.self_potential(groups, 0.0, "euler")
            S = np.empty(len(V))
            for gr in groups:
                S[gr.idx] = gr.a[0][:, 0] * gr.a[1][:, 0] * gr.a[2][:, 0]
            conductance = 4.0 * math.pi * p.D * R / (1.0 - 4.0 * math.pi * g * R / h)
            rate = conductance * (S / self.box.cell_volume + dc_dV / p.c_in)
            dt = min(dt, self.config.explicit_safety / float(rate[active].max()))
        return dt


#: etd2 accepts a step of at most min(1e-9 dt_max, this) s whatever its error (the rejections
#: must end). It was 1e-9 dt_max alone: 2e-9 s at dt_max = 2 s, but 1 s at dt_max = 1e9 (the
#: old advice for slow quenches), where every step <= 1 s was then accepted unchecked: the
#: slow quench (Fig. 3 set at alpha = 1e-6, 100 um) at tol 1e-4 took 1335 steps, fewer than at
#: tol 1e-3 (docs/validation_solver.md, "Long steps"). Unchanged for dt_max <= 2 s.
_DT_FLOOR_S = 2e-9

_LADDER = 8  # fast dt snaps to dt_max * 2^(-k/8): caches of propagators and self-sums hit


def snap_to_ladder(dt: float, dt_max: float) -> float:
    """The largest dt_max 2^(-k/8) (k >= 0) that is <= dt."""
    k = math.ceil(-_LADDER * math.log2(dt / dt_max) - 1e-9)
    return dt_max * 2.0 ** (-max(k, 0) / _LADDER)


class LieSplittingStepper(Stepper):
    """Implicit exchange, then exact diffusion (first order in dt); see the module docstring."""

    integrator = Integrator.FAST

    def __init__(self, problem: DropletProblem, config: SolverConfig):
        super().__init__(problem, config)
        self.propagate = make_propagator(problem.box, problem.params.D)

    def _advance(self, state, dt):
        p, field, V = self.params, state.field, state.volumes
        # the self-field history sum uses the size of the steps before (the last completed one),
        # not a step the loop shortened to land on a time
        dt_hist = self.dt_prev or dt
        if len(V):
            ex = self._exchange(
                field, V, state.t + dt, dt, "exact", 1.0, dt_hist, t_field=state.t, first=True
            )
            q = ex.q
            field = field - exchange_field(self.coupling, q * dt, ex.groups)
            V = V + q * dt / p.c_in
        else:
            q = np.zeros(0)
        return self.propagate(field, dt), V, q, dt

    def _propose(self, state):
        cfg, V, q_last = self.config, state.volumes, self.q_last
        if self.dt_last is None:
            dt = min(cfg.dt_initial, cfg.dt_max)
        else:
            dt = min(cfg.dt_max, 2.0 * self.dt_last)
            if len(V) and q_last is not None and len(q_last):
                # |dR/dt| / R of the active droplets (padding: q = V = 0)
                rel = np.divide(
                    np.abs(q_last), 3.0 * self.params.c_in * V, out=np.zeros(len(V)), where=V > 0.0
                )
                fastest = float(rel.max())
                if fastest > 0:
                    dt = min(dt, cfg.growth_tolerance / fastest)
        return snap_to_ladder(dt, cfg.dt_max)


class ExponentialRosenbrockStepper(Stepper):
    r"""Second order in dt: exponential integrator for the field, Rosenbrock for the droplets.

    The field follows ETD2RK (Cox & Matthews 2002) with the diffusion integrated exactly in its
    eigenbasis (:class:`~elastocav.validation.grid.SpectralDiffusion`); the droplets follow ROS2
    (Verwer et al. 1999), a two-stage L-stable W-method whose W uses each droplet's own
    relaxation rate k_i (:attr:`~elastocav.validation.exchange.Exchange.stiffness`). With
    :math:`f = q/c_\mathrm{in}` from the fluxes of Eq. [radial_dynamics] (theta = 0) and
    :math:`W_i = 1 + \gamma k_i \Delta t`, :math:`\gamma = 1 + 1/\sqrt 2`:

    .. math::
        k_1 = f(c^n, V^n, t^n)/W,\quad
        a = e^{\Delta t L}c^n - \Delta t\,\varphi_1 s(k_1),\quad V^a = V^n + \Delta t\,k_1,

        k_2 = \bigl(f(a, V^a, t^{n+1}) - 2k_1\bigr)/W,\quad
        V^{n+1} = V^n + \Delta t\,(\tfrac32 k_1 + \tfrac12 k_2),

        c^{n+1} = a - \Delta t\,\varphi_2\,\bigl(s(2k_1 + k_2) - s(k_1)\bigr),

    with s(k) the sink field of droplet rates k (kernel scatter times c_in / h^3), and with the
    non-autonomous terms of the W-method (the quench moves every c_eq through c_sat(t)):
    :math:`k_1 = (f_1 + \gamma\Delta t\,f_t)/W` and :math:`k_2 = (f_2 - 2k_1 -
    \gamma\Delta t\,f_t)/W`, :math:`f_t = -k_i\,c_\mathrm{eq,i}\,(d\ln c_\mathrm{sat}/dt) /
    (dc_\mathrm{eq,i}/dV_i)` (the same conductance as k_i; 0 for a droplet with k_i = 0).
    Without them ROS2 loses its order on the stiff droplets: an intact droplet on the Breakage
    ramp (k dt >> 1) follows its moving equilibrium V_eq(t) with a lag of
    :math:`(1 - \tfrac{1}{2\gamma})\,\dot V_\mathrm{eq}\Delta t` = 0.71 V_eq' dt (first order
    in dt, where the exact lag V_eq'/k vanishes), which the embedded estimate does not see. Measured
    (Fig. 3 set at alpha = 1e-6, 100 um, h 5, seed 3, dt_max 37 s instead of 2 s): final radii
    1.06 um off without them, 0.30 um with (tol 1e-2), 0.012 um at tol 3e-3. Both parts are
    second order (ROS2 for any W; the field's total removal is exactly
    :math:`\Delta t\,(s(k_1) + s(2k_1+k_2))/2`, the droplets' gain, since phi_1(0) = 1 and
    phi_2(0) = 1/2: material is conserved to rounding).

    Which drift (``SolverConfig.equilibrium_drift``). ``"c_sat"`` takes the drift of c_eq
    through c_sat(t) alone, exact for a droplet in a static field. Once droplets cavitate, the
    field near them follows their c_eq, which falls with c_sat too, so an intact stiff droplet's
    background falls with its c_eq and its equilibrium hardly moves; the c_sat term still pushes
    it along the static-field drift, an O(dt) lag that decides when the next droplet cavitates.
    The embedded estimate is blind to it (f_t cancels from k_1 + k_2 = (f_1 + f_2 - 2k_1)/W, and
    both solutions share the stiff droplets' k_1 ~ f_t/k). ``"background"`` (the default) is
    df/dt at fixed V through both, :math:`f_t = k_i\,(\dot b_i - c_\mathrm{eq,i}\,d\ln
    c_\mathrm{sat}/dt)/(dc_\mathrm{eq,i}/dV_i)`, with :math:`\dot b_i` the far-field
    correction's filtered rate of the droplet's background (validation/far_field.py, the rate
    at t^n): for a stiff droplet on a drifting equilibrium V_eq(t) the W-step then has the
    fixed point V = V_eq (lag 0, the exact lag V_eq'/k vanishing as k dt grows), where a drift
    d in place of k V_eq' leaves :math:`-(1 - \tfrac{1}{2\gamma})(\dot V_\mathrm{eq} -
    d/k)\Delta t`. Any f_t keeps ROS2 second order (a W-method: order 2 for any approximation
    of the Jacobian of the autonomised system, whose time column f_t is). Measured
    (docs/validation_solver.md, "Fewer steps"; tight references): Fig. 3 scene 100 um, 576 ->
    457 steps and rms error of the cavitated radii 6.6e-3 -> 2.5e-3 um; 200 um (h 4) 773 -> 546
    steps, 3.5e-3 -> 1.9e-3 um; the slow quench of the measurement above at dt_max 2 s: the same
    steps and 2.47e-4 um either way. With dt_max unbounded the slow quench is worse with the
    background term (1.9e-2 against 8.1e-3 um, and the estimate does not control it: 2.1e-2 at
    tol 3e-3), so ``"c_sat"`` stays selectable for that use.

    Self-field carried by the stages. The coupling's flux assumes that the read holds the
    steady self-field g q/(D h) of the droplet's *current* flux q. A stage, however, reads a
    field whose near part (relaxing in ~h^2/D) holds the response to the sink it was last given:
    k_1 over the step for stage 2, the ramp k_1 -> 2k_1 + k_2 of the previous step for stage 1.
    With D dt/h^2 >> 1 the steady assumption then turns each stage into a Jacobi iteration with
    factor -beta/(1 - beta), beta = 4 pi g R/h (0.46 / 0.36 for the two droplets of the
    equilibrium test, ~1 with their wall images): a stage 2-cycle that decays slowly or not at
    all, and met the error estimate while the state stood 0.66 % short of the equilibrium
    (tests/validation/test_dynamics.py, dt_max 10 s). So the part G_1(tau)/g of the self-field
    that the last window built (kernels.compute_step_potentials, tau = D dt/h^2) is taken with
    the rate it was built with (``carried`` of compute_exchange); only the older rest keeps the
    steady assumption. For a steady sink this is the coupling's flux exactly (fixed points are
    kept at every dt); as dt -> 0, G_1 = O(dt) and the change is O(dt^2) in the flux (second
    order kept: tests/validation/test_time_convergence.py). Measured, Fig. 3 set at
    alpha = 1e-6, 100 um, h 5, seed 3, dt_max unbounded: final radii 0.24 -> 0.009 um off at tol
    1e-2 and 0.022 -> 0.001 um at tol 3e-3 (against tol 1e-3, dt_max 2 s).

    Not in W: the droplets' common draw on the field's mean (a rank-one Jacobian, Sherman-
    Morrison would do): tried, it keeps the tiny closed box of the equilibrium test exact at any
    dt, but in a 100 um box the mean is a poor Jacobian (a sink's depletion reaches far droplets
    only after L^2/D) and the W-filtered error estimate then let the Fig. 3 scene's radii move
    15x more at tol 1e-2. Steps beyond ~2x the collective relaxation time 1/(sum_i 4 pi D R_i/V)
    are therefore stability-limited, and the error control keeps them there.

    Step control: the embedded first-order solution V^n + dt k_1 gives the local error
    :math:`\Delta t\,|k_1 + k_2|/2` of every droplet; a step is accepted when the largest,
    relative to 3 V (i.e. to R), is at most ``error_tolerance``, else retried with a smaller
    dt. The next step is 0.9 (tol/err)^(1/2) times this one, within [0.2, 2], at most dt_max,
    snapped to the ladder dt_max 2^(-k/8) (cached transforms). A step of at most
    min(1e-9 dt_max, 2e-9 s) is accepted whatever its error (``_DT_FLOOR_S``).

    Located crossings (``SolverConfig.locate_crossings``, off by default). The Breakage law's
    pressure jumps from P_cav^(i) to P_inf at R_cav: a droplet that crosses inside a step has a
    discontinuous rate there, the W-step (whose stage 2 reads the cavitated law but is divided
    by the ramp's W) is first order at it, and the embedded estimate rejects the step down to a
    short one, at every crossing (in the cavitation window of a 1 mm box, nearly every step).
    Located: a droplet intact at t^n whose predictor V^a = V^n + dt k_1 passes V_cav crosses
    at theta = (V_cav - V^n)/(dt k_1) (the ramp's rate k_1 up to it); after it the droplet
    takes the stage-2 rate f_2 (read at V^a, the cavitated law) for the rest of the step,
    :math:`V^{n+1} = V_\mathrm{cav} + (1 - \theta)\Delta t\,\max(f_2, 0)`, and k_2 is set
    so that :math:`\tfrac32 k_1 + \tfrac12 k_2 = (V^{n+1} - V^n)/\Delta t`: the field's sink
    s(2k_1 + k_2) removes exactly what the droplet gains (conservation to rounding). The piece
    after the crossing is explicit and first order, with no embedded estimate: it is left out of
    the error norm (the next steps judge the droplet as cavitated). Crossings that only the
    corrector reaches (V^a < V_cav <= V^{n+1}) are not located. Measured: docs/validation_solver.md,
    "Located crossings".

    Long steps (``SolverConfig.long_step_time`` = tau; docs/validation_solver.md, "Long
    steps"). With dt_max >> 2 s the estimate misses error that grows faster with dt than it
    does: f_t cancels from k_1 + k_2 for a stiff droplet, and the background drift's rate is the
    secant of b over the last step once dt exceeds the far-field filter time 3 m2/D (2-4 s for
    the narrow kernels at h = 4-5 um); at steps of ~5 s and more, stiff intact droplets (k dt
    ~ 200-1000) then fall into a 2-cycle with their background's rate (R 0.1205 <-> 0.1207 um
    at every step for 9000 s of the slow quench at dt ~ 9 s; smooth at dt = 2 s), whose
    amplitude the plain tolerance holds, and the cavitated droplets' error accumulates over the
    long steps of the late quench (where the slow quench's error is made: measured by capping
    dt in one phase at a time). A step dt > tau is therefore accepted only if its estimate is
    at most tol (tau/dt)^2: with the estimate ~ dt^2 a step grows beyond tau as
    (tol/err(tau))^(1/4), not ^(1/2), and the next step is chosen to meet that bound
    (:meth:`_step_factor`). This is a calibrated rule, not an estimate of the missed error:
    tau = 0.5 / 1 / 2 s and the power 2 (3 tried) were measured on the Fig. 3 100 um scene and
    the slow quench (bench/bench_validation.md, "Long steps"). Steps up to tau are judged as
    before.
    """

    integrator = Integrator.ETD2
    GAMMA = 1.0 + 1.0 / math.sqrt(2.0)

    def __init__(self, problem: DropletProblem, config: SolverConfig):
        super().__init__(problem, config)
        self.diffusion = SpectralDiffusion(
            problem.box, problem.params.D, workers=config.fft_workers, dtype=config.field_dtype
        )
        self.error_last: float | None = None  # relative local error of the last completed step
        # sink rates (material/s) at the start and end of the last completed step, the ramp the
        # field was given: what its read holds of each droplet's own recent sink
        self.ramp: tuple[np.ndarray, np.ndarray] | None = None
        self._step_cache: dict = {}  # wide groups: (id(a_x), tau) -> (a_x, G1, G2)
        self._static_steps: dict = {}  # the same for the static (narrow) kernels
        self._modes: tuple = (None, None)  # (field, modes of field - mean) of the last step
        self._restored_modes: np.ndarray | None = None  # of the field the next step starts from
        self._attempt: tuple = (None, None)
        self._buffers: dict[str, np.ndarray] = {}  # grid-sized work arrays (_buffer)
        # volume at which the pressure law jumps, where crossings are located (None: not located)
        jump = problem.params.material.pressure_jump_radius()
        self.V_jump = (
            None if jump is None or not config.locate_crossings else float(sphere_volume(jump))
        )
        # radius below which the step error is judged against the distance to it (None: not)
        self.R_jump_error = jump if config.error_jump_distance else None

    def memory(self) -> dict:
        # the modes of the last field too, so that a resumed run repeats the same arithmetic
        # (restored ones not yet used: a run interrupted again before its first step keeps them)
        modes = self._modes[1] if self._restored_modes is None else self._restored_modes
        r0, r1 = self.ramp if self.ramp is not None else (None, None)
        return {
            **super().memory(),
            "error_last": self.error_last,
            "modes": modes,
            "ramp_start": r0,
            "ramp_end": r1,
        }

    def restore(self, memory: dict) -> None:
        super().restore(memory)
        self.error_last = memory.get("error_last")
        # modes of whichever field the memory belongs to; those of a later step are void (the
        # loop restores the memory of the last completed step when an interrupt lands in a step)
        self._modes, self._restored_modes = (None, None), memory.get("modes")
        r0, r1 = memory.get("ramp_start"), memory.get("ramp_end")
        self.ramp = None if r0 is None or r1 is None else (r0, r1)

    def advance(self, state, dt):
        restored = self._restored_modes
        if restored is not None:  # the first step after a resume starts from the saved field
            self._modes, self._restored_modes = (state.field, restored), None
        return super().advance(state, dt)

    def restart(self) -> None:
        super().restart()
        self.error_last = None
        self.ramp = None  # the new droplet has no sink history
        self._modes, self._restored_modes = (None, None), None  # a nucleation changed the field

    def _rates(self, field, V, t, dt, ramp=None, window=None, first=False):
        """``(f, k, groups, ex)``: q / c_in at theta = 0, the droplets' stiffness, their kernels,
        the whole :class:`~elastocav.validation.exchange.Exchange`; ``ramp = (r0, r1)``: the
        sink rates the field was last given over ``window`` s (see the class docstring)."""
        carried = None if ramp is None else self._carried(V, ramp, window)
        # uncapped: the W-method needs the true rate (the stages keep V >= V_min)
        ex = self._exchange(
            field,
            V,
            t,
            dt,
            "euler",
            0.0,
            dt,
            cap=False,
            carried=carried,
            t_field=t,
            first=first,
        )
        return ex.q / self.params.c_in, ex.stiffness, ex.groups, ex

    def _carried(self, V, ramp, window):
        """``(rho, r)`` of :func:`~elastocav.validation.exchange.compute_exchange`: the part
        G_1/g of each droplet's steady self-field that the last ``window`` s built, and the rate
        r0 + (r1 - r0) G_2/G_1 it was built with (kernels.compute_step_potentials)."""
        r0, r1 = ramp
        R = sphere_radius(np.where(V > 0.0, V, self.V_pad))
        tau = self.params.D * window / self.box.spacing**2
        rho, r = np.zeros(len(V)), np.zeros(len(V))
        for gr in self.coupling.groups(R):
            if not len(gr.idx):
                continue
            # keyed by the kernels' autocorrelations, which the narrow group shares with the
            # static one whichever droplets it scatters for (a new _Group each time a droplet
            # widens): the static values stay valid for the whole run, per tau
            static = gr.a[0] is self.coupling.static_autocorrelation
            cache = self._static_steps if static else self._step_cache
            key = (id(gr.a[0]), tau)
            hit = cache.get(key)
            if hit is None or hit[0] is not gr.a[0]:
                if len(cache) > 64:
                    cache.clear()
                hit = cache[key] = (gr.a[0], *kernels.compute_step_potentials(*gr.a, tau))
            _, G1, G2 = hit
            i = gr.idx
            rho[i] = np.minimum(G1 / gr.g, 1.0)
            r[i] = r0[i] + (r1[i] - r0[i]) * (G2 / G1)
        return rho, r

    def _time_derivative(self, ex, k, t, dt):
        """df/dt at fixed V through the droplets' own c_eq(t) = c_sat(t) e^{P/c_in kT} and, for
        ``equilibrium_drift="background"``, their background's rate (0 where k = 0).

        df/dc_eq = -df/db = -k / (dc_eq/dV) is the conductance that k is made of; dc_sat/dt is
        the secant over the step (exact on each linear segment of the quench); db/dt the far-field
        rate at t (FarFieldRate.at; before its first sample, the c_sat part alone).
        """
        c_sat = float(self.protocol.c_sat(t))
        rel = (float(self.protocol.c_sat(t + dt)) - c_sat) / (dt * c_sat)  # d ln c_sat / dt
        out = np.zeros(len(k))
        rate = self.far_field.at(t) if self._background_drift and self._sample_far else None
        if rate is None:
            if rel == 0.0:
                return out
            c_eq, _ = compute_equilibrium(ex.radii, self.thresholds, c_sat, self.params)
            stiff = (k > 0.0) & (ex.dc_dV > 0.0)
            out[stiff] = -k[stiff] * c_eq[stiff] * rel / ex.dc_dV[stiff]
            return out
        c_eq, _ = compute_equilibrium(ex.radii, self.thresholds, c_sat, self.params)
        stiff = (k > 0.0) & (ex.dc_dV > 0.0)
        drift = np.nan_to_num(rate) - c_eq * rel  # d(b - c_eq)/dt at fixed V
        out[stiff] = k[stiff] * drift[stiff] / ex.dc_dV[stiff]
        return out

    def _sink(self, rates, groups, out=None):
        return exchange_field(self.coupling, self.params.c_in * rates, groups, out)

    def _buffer(self, name: str, shape: tuple, dtype) -> np.ndarray:
        """A grid-sized work array of this stepper, reused by every attempt.

        Fresh grids each attempt were the cost at 1 mm: above glibc's 32 MB mmap threshold every
        new 64 MB array is mapped anew and page-faults on first write (20-100 ms of system time
        per 200^3 grid, measured, against 20 ms for the loop that fills it). Only the arrays
        that outlive the attempt (the new field, its modes) are new ones. ``shape``: the grid's,
        or the modes' (another in a periodic box).
        """
        buf = self._buffers.get(name)
        if buf is None or buf.dtype != np.dtype(dtype) or buf.shape != tuple(shape):
            buf = self._buffers[name] = np.empty(shape, dtype)
        return buf

    def _transform_sink(self, sink: np.ndarray, name: str) -> np.ndarray:
        """Modes of a sink (destroyed: transformed in place, or cast into a work array first)."""
        dtype = self.diffusion.dtype
        if sink.dtype != dtype:
            cast = self._buffer(name, sink.shape, dtype)
            np.copyto(cast, sink)  # the rounding of astype
            sink = cast
        return self.diffusion.forward(sink, overwrite=True)

    def _try(self, state, dt):
        """One attempt: ``(field, volumes, q, error)``.

        The field is advanced by its increment: the transforms act on c - mean(c) and on the
        sinks (in ``field_dtype``), and the increment's sum is set to minus what the droplets
        took, in float64 -- so a float32 transform costs no conservation.
        """
        field, V, c_in = state.field, state.volumes, self.params.c_in
        sd = self.diffusion
        em1, phi1, phi2 = sd.factors(dt, cache=dt == snap_to_ladder(dt, self.config.dt_max))
        spec = self._spectrum(field)
        if not len(V):
            increment = em1 * spec
            field_new = self._add(field, sd.inverse(increment), 0.0)
            self._attempt = (field_new, spec + increment, None)
            return field_new, V, np.zeros(0), 0.0
        active = V > 0.0
        # stage 1 reads c^n, which holds the last step's sink ramp; stage 2 the predictor, which
        # holds k1 released over this step (the steady assumption only for older sinks)
        ramp = self.ramp if self.dt_prev is not None else None
        f1, k, groups1, ex1 = self._rates(field, V, state.t, dt, ramp, self.dt_prev, first=True)
        W = 1.0 + self.GAMMA * dt * np.maximum(k, 0.0)
        # non-autonomous ROS2: + gamma dt df/dt in stage 1, - in stage 2 (see the class docstring)
        f_t = self.GAMMA * dt * self._time_derivative(ex1, k, state.t, dt)
        k1 = (f1 + f_t) / W
        # a droplet cannot give away more than it holds (V stays >= V_min; rates are per stage)
        k1 = np.maximum(k1, -(V - self.V_min) / dt)
        k1[~active] = 0.0
        # work arrays (self._buffer) for what does not outlive the attempt: the sinks, their
        # modes (transformed in place: only their sums are needed after), the predictor
        sink1 = self._sink(k1, groups1, self._buffer("sink1", field.shape, np.float64))
        taken1 = sink1.sum()
        s1 = self._transform_sink(sink1, "modes1")
        spec_a = etd_predictor(
            em1, spec, dt, phi1, s1, self._buffer("spec_a", spec.shape, spec.dtype)
        )
        V_a = V + dt * k1
        a = self._buffer("inverse", spec.shape, spec.dtype)
        np.copyto(a, spec_a)  # spec_a is needed again below: its inverse from a copy, in place
        a = sd.inverse(a, overwrite=True)
        field_a = self._add(
            field, a, -dt * taken1, out=self._buffer("field_a", field.shape, np.float64)
        )
        recent = (c_in * k1, c_in * k1)
        f2, _, groups2, _ = self._rates(field_a, V_a, state.t + dt, dt, recent, dt)
        k2 = (f2 - 2.0 * k1 - f_t) / W
        k2 = np.maximum(k2, 2.0 * (self.V_min - V) / dt - 3.0 * k1)  # V^{n+1} >= V_min
        k2[~active] = 0.0
        located = self._locate_crossings(V, V_a, k1, k2, f2, dt, active)
        sink2 = self._sink(2.0 * k1 + k2, groups2, self._buffer("sink2", field.shape, np.float64))
        removed = 0.5 * dt * (taken1 + sink2.sum())
        s2 = self._transform_sink(sink2, "modes2")
        increment, modes = etd_corrector(
            spec_a, dt, phi2, s2, s1, spec, self._buffer("inverse", spec.shape, spec.dtype)
        )
        field_new = self._add(field, sd.inverse(increment, overwrite=True), -removed)
        self._attempt = (field_new, modes, (c_in * k1, c_in * (2.0 * k1 + k2)))
        V_new = V + dt * (1.5 * k1 + 0.5 * k2)
        V_new[~active] = 0.0
        error_V = 0.5 * dt * np.abs(k1 + k2)
        if located is not None:
            error_V[located] = 0.0  # the located piece has no embedded estimate (class docstring)
        err = self._error(error_V, V_new, W, active)
        return field_new, V_new, c_in * (1.5 * k1 + 0.5 * k2), err

    def _locate_crossings(self, V, V_a, k1, k2, f2, dt, active):
        """With ``locate_crossings``: the droplets whose predictor passes the jump volume, their k2
        set in place so that the step is the ramp up to the crossing and the stage-2 rate after
        it (class docstring, "Located crossings"); None when off or none crosses."""
        if self.V_jump is None:
            return None
        crossing = active & (V < self.V_jump) & (V_a >= self.V_jump) & (k1 > 0.0)
        if not crossing.any():
            return None
        i = np.flatnonzero(crossing)
        theta = (self.V_jump - V[i]) / (dt * k1[i])  # in (0, 1]: the crossing's fraction of dt
        V_end = self.V_jump + (1.0 - theta) * dt * np.maximum(f2[i], 0.0)
        # 1.5 k1 + 0.5 k2 = (V_end - V)/dt: the field's sink gives exactly what the droplet gains
        k2[i] = 2.0 * ((V_end - V[i]) / dt - 1.5 * k1[i])
        return i

    def _error(self, error_V, V_new, W, active) -> float:
        """The step's error from the embedded estimate ``error_V`` = dt |k1 + k2| / 2 of each
        droplet's volume: the largest relative to 3 V, i.e. |dR| / R. With
        ``error_radius_floor`` |dR| / max(R, floor); with ``error_jump_distance`` a droplet
        below the jump radius R_j has |dR| / max(R, floor, R_j - R): its error relative to how
        far it is from crossing (the same as |dR| / R from R_j / 2 up)."""
        err = np.divide(error_V, 3.0 * V_new, out=np.zeros(len(V_new)), where=active)
        floor, R_jump = self.config.error_radius_floor, self.R_jump_error
        if floor is not None or R_jump is not None:
            R = sphere_radius(np.where(active, V_new, 0.0))
            scale = R if floor is None else np.maximum(R, floor)
            if R_jump is not None:
                scale = np.where(R < R_jump, np.maximum(scale, R_jump - R), scale)
            err *= np.divide(R, scale, out=np.zeros(len(R)), where=scale > 0.0)
        return float(err.max(initial=0.0))

    def _spectrum(self, field: np.ndarray) -> np.ndarray:
        """Modes of field - mean(field): those the last step left, if this is its field."""
        known, spec = self._modes
        if known is not field:
            spec = self.diffusion.forward((field - field.mean()).astype(self.diffusion.dtype))
            self._modes = (field, spec)
        return spec

    @staticmethod
    def _add(field: np.ndarray, increment: np.ndarray, total: float, out=None) -> np.ndarray:
        """``field + increment`` in float64, the increment's sum corrected to ``total`` (into
        ``out`` if given)."""
        shift = (total - increment.astype(np.float64, copy=False).sum()) / increment.size
        return add_uniform(field, increment, shift, out)

    def _threshold(self, dt: float) -> float:
        """The largest accepted error of a step dt: ``error_tolerance``, times (tau/dt)^2 for a
        step longer than tau = ``long_step_time`` (see the class docstring, "Long steps")."""
        tol, tau = self.config.error_tolerance, self.config.long_step_time
        return tol if tau is None or dt <= tau else tol * (tau / dt) ** 2

    def _step_factor(self, err: float, dt: float) -> float:
        """rho: the step rho dt whose error (~ dt^2, as the estimate's) meets
        :meth:`_threshold` -- (tol/err)^(1/2) up to tau, (tol tau^2/(err dt^2))^(1/4) beyond."""
        tol, tau = self.config.error_tolerance, self.config.long_step_time
        rho = math.sqrt(tol / err)
        if tau is None or rho * dt <= tau:
            return rho
        return max(tau / dt, (tol * (tau / dt) ** 2 / err) ** 0.25)

    def _advance(self, state, dt):
        while True:
            field, V, q, err = self._try(state, dt)
            if err <= self._threshold(dt) or dt <= min(1e-9 * self.config.dt_max, _DT_FLOOR_S):
                self.error_last = err
                # the next step starts from field: reuse its modes (the mean, mode 0, is dropped)
                field_new, spec, self.ramp = self._attempt
                spec.flat[0] = 0.0
                self._modes = (field_new, spec)
                return field, V, q, dt
            # rejected: retry with the step the error asks for (at most half of this one)
            smaller = snap_to_ladder(
                dt * max(0.2, 0.9 * self._step_factor(err, dt)), self.config.dt_max
            )
            dt = self._proposal = min(smaller, 0.5 * dt)

    def _propose(self, state):
        cfg = self.config
        if self.dt_last is None or self.error_last is None:
            return snap_to_ladder(min(cfg.dt_initial, cfg.dt_max), cfg.dt_max)
        factor = min(
            2.0, max(0.2, 0.9 * self._step_factor(max(self.error_last, 1e-300), self.dt_prev))
        )
        dt = self.dt_prev * factor
        if self.dt_prev < self.dt_last:  # the loop shortened the step to land on a time
            dt = max(dt, self.dt_last)
        return snap_to_ladder(min(cfg.dt_max, dt), cfg.dt_max)
