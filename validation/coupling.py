r"""How droplets exchange material with the grid: the convergent ``sphere`` coupling and ``point``.

**point** (the paper's delta sink, Eq. [dilute_field_dynamics]): droplet i reads the cell that
contains it, :math:`c(\vec x_i) = c_\mathrm{cell}`, grows by Eq. [radial_dynamics],
:math:`q_i = c_\mathrm{in}\,dV_i/dt = 4\pi D R_i (c_\mathrm{cell} - c_\mathrm{eq})`, and the same
cell loses :math:`q_i\,dt/h^3`. This does not converge as h -> 0: the cell value contains the
droplet's own depletion, which grows like 1/h and, once R ~ h/3, exceeds the driving force.

**sphere** (default). Treat droplet i as an absorbing (Dirichlet) sphere in a field that is smooth
on the scale of the grid. Quasi-statically its flux is

.. math:: q_i = 4\pi D R_i\,\bigl(c_\mathrm{bg} - c_\mathrm{eq}(P(R_i))\bigr),

with :math:`c_\mathrm{bg}` the *background* concentration: the field without the droplet's own
1/r depletion (this is Eq. [radial_dynamics] with :math:`c(\vec x_i)` read as the far field of the
droplet). On the grid the droplet removes q through a kernel w of width
:math:`\sigma = \max(s_h h, s_R R)`; outside the kernel the discrete field of this sink is the
correct :math:`-q/(4\pi D r)`. Read with the same kernel, the grid value contains the droplet's own
contribution :math:`-q\,g/(D h)`, where g is the kernel's dimensionless lattice self-potential
(:mod:`elastocav.validation.kernels`; 0.2527 for a one-cell kernel). So

.. math:: c_\mathrm{bg} = c_\mathrm{read} + \frac{q g}{D h}
   \;\Rightarrow\;
   q_i = \frac{4\pi D R_i (c_\mathrm{read} - c_\mathrm{eq})}{1 - 4\pi g R_i/h}.

The denominator stays positive because the kernel is at least 1.5 R wide
(:math:`4\pi g R/h \approx 0.42` for a wide Gaussian cut at 2 sigma). Under time stepping, the
self-field present at a read is the history sum of the scheme: with forward Euler (removal and
diffusion in one update) it is exactly the steady value g, with exact diffusion steps the sum
:func:`~elastocav.validation.kernels.compute_history_potential`; both tend to g as dt -> 0 and are
exact for a steady sink. Results then depend on h only through the resolution of the field between
droplets, which converges.

**Overlap correction** (``sphere``; without it: ``sphere_self``). The read also contains the
fields of all other sinks. The sharp-interface point-droplet problem that the model describes
(Eqs. [radial_dynamics], [dilute_field_dynamics] with droplets as points of radius R) gives droplet
i, quasi-statically near it, the background

.. math:: c_\mathrm{bg,i} = c_\mathrm{far,i} - \sum_{j'} \frac{q_{j}}{4\pi D\,|x_i - x_{j'}|},

summed over the neighbours j and the images j' of all droplets (i's own included) at the no-flux
walls (the Neumann Green's function of the box is the free one plus its mirror images; in a
periodic box the copies). The grid carries instead, for each source j', the lattice field of its
smoothed sink, which the read of i's kernel sees as :math:`-q_j\,g_{ij'}/(Dh)`, with
:math:`g_{ij'}` the lattice kernel-kernel potential (:mod:`elastocav.validation.overlap`; the
self-potential integral with folded cross-correlations). Where the two kernels do not overlap,
:math:`g_{ij'} = h/(4\pi r_{ij'})` up to O((sigma/r)^2, (h/r)^2) multipole and lattice terms, so
nothing needs correcting: there the grid *is* the point-droplet field. Where they overlap,
:math:`g_{ij'}` is smaller (smoothed): the droplets feel each other -- and a droplet its own
wall image -- too weakly, by an amount that grows with the kernel width. So subtract what the
grid holds and add the point-point value, for the pairs whose kernel windows overlap
(:math:`r < (K_i + K_j) h`, found with ``scipy.spatial.cKDTree``, ``boxsize`` when periodic):

.. math:: c_\mathrm{bg,i} = c_\mathrm{read,i} + \frac{1}{Dh}\Bigl[g_i q_i
   + \sum_{j'} M_{ij'}\,q_j\Bigr],\qquad
   M_{ij'} = g_{ij'} - \frac{h}{4\pi\,\max(r_{ij'}, R_i + R_j)}.

With :math:`q_i = 4\pi D R_i (c_\mathrm{bg,i} - c_\mathrm{eq,i})` and the linearly implicit
:math:`c_\mathrm{eq}` of the fast integrator this is the sparse symmetric system

.. math:: \Bigl[\frac{h}{4\pi R_i} - g_i - M_{ii}
   + \theta\,\frac{D h\,\Delta t\,c_\mathrm{eq,i}'}{c_\mathrm{in}}\Bigr] q_i
   - \sum_{j\ne i} M_{ij}\,q_j = D h\,(c_\mathrm{read,i} - c_\mathrm{eq,i}),

:math:`M_{ii}` the droplet's own wall images; solved by conjugate gradients (sparse LU if they
stall). Droplets without overlapping partners keep the closed form above. The bound
:math:`r \ge R_i + R_j` (touching spheres) keeps the system positive definite; closer droplets are
outside the point-droplet model anyway.

Why this converges to the point-droplet problem and is independent of the kernel: after the
correction every interaction at distance below the kernel reach is the exact point one, and every
interaction beyond it is carried by the grid, which there equals the point field up to the
lattice error of the discrete Laplacian (O(h^2), vanishing as h -> 0). What is left of the
kernel is how the droplet samples the smooth far field; the far-field correction removes that.

**Far-field correction** (``sphere`` with ``SolverConfig.far_field_correction``, the default;
off: the kernel-average read, ``sphere`` before it). Eq. [radial_dynamics] asks for
:math:`c(\vec x_i)`, the far field *at the droplet's centre*. After the self and pair corrections
the background is instead the kernel average :math:`\langle c_\mathrm{far}\rangle_w =
\sum_j w_j c_\mathrm{far}(\vec x_j)` of the smooth field :math:`c_\mathrm{far}` that the droplet's
own and its near neighbours' 1/r fields leave. Expand about :math:`\vec x_i`: the weights sum to 1
and their first moments vanish (a Gaussian centred on :math:`\vec x_i`, to its lattice sampling),
so with :math:`\langle (x-x_i)_a (x-x_i)_b\rangle_w = \delta_{ab} m_2/3` (separable, the same
width on each axis),

.. math:: \langle c_\mathrm{far}\rangle_w = c_\mathrm{far}(\vec x_i)
   + \frac{m_2}{6}\nabla^2 c_\mathrm{far} + O(m_2^2\nabla^4 c_\mathrm{far}),\qquad
   m_{2,i} = \langle|\vec x - \vec x_i|^2\rangle_w .

A harmonic field is read exactly (mean-value property); but between droplets Eq.
[dilute_field_dynamics] has no sink, so :math:`D\nabla^2 c_\mathrm{far} = \partial_t
c_\mathrm{far}`, and

.. math:: c_\mathrm{far}(\vec x_i) = \langle c_\mathrm{far}\rangle_w
   - \frac{m_{2,i}}{6D}\,\partial_t c_\mathrm{far}(\vec x_i).

The flux solve therefore takes :math:`c_\mathrm{read} - m_{2,i}\,\dot c_{\mathrm{far},i}/(6D)`
in place of :math:`c_\mathrm{read}`. :math:`m_{2,i}` is the second moment of droplet i's sampled
weights (unfolded: at a no-flux wall the kernel reads the even extension of the field, which is as
smooth); for a Gaussian of width sigma cut at 2 sigma, :math:`m_2 = 3\sigma^2 v`, v = 0.774.
:math:`\dot c_{\mathrm{far},i}` comes from the run (:mod:`~elastocav.validation.far_field`: the
filtered rate of change of the background that drove droplet i's flux at each accepted step,
extrapolated to the stage's time), not from the protocol: the quench rate alpha would be wrong
before the droplets take up the quench (before cavitation the field does not move), for a
multi-rate or non-linear protocol, and wherever a neighbour's depletion passes. The background it
tracks holds the neighbours' quasi-static fields too, :math:`-\sum_j q_j/(4\pi D r_{ij})`, which
are harmonic at i and belong not in the correction; their rate is :math:`\dot q_j/(4\pi D r)`,
relative to :math:`\dot c_\mathrm{far}` about :math:`\xi^2 R/(D t r) \approx 0.02` in the late
Fig. 3 quench (a quasi-static supersaturation :math:`\sim\dot c\,\xi^2/D`, :math:`R/r<1`, growth
over t ~ 500 s), so it is left in.

Why it matters: relative to the driving force the term is :math:`m_2/(6\xi^2)`, with
:math:`\xi = (4\pi n \langle R\rangle)^{-1/2}` the screening length of the emulsion (43 um in the
Fig. 3 scene: 0.15 at s_R = 3, 0.04 at s_R = 1.5). Under the quench (:math:`\partial_t c < 0`)
the kernel average reads too little in proportion to :math:`\sigma_i^2 \propto R_i^2`, so large
droplets grow too slowly: without the correction std R / <R> falls by 3.4 % from s_R = 1.2 to 3
and the default s_R = 1.5 read it 1.2 % low; with it the spread is 0.60 % over s_R 1.2-3 and
0.20 % over h 2.5-5 um (bench/bench_convergence.md; section "Why the polydispersity still moves with
the kernel width" has the diagnosis). The remaining error is O((m_2/6\xi^2)^2) and the filter's
lag (0.38 % of std R / <R> between s_R 1.2 and 3 in the 60 um scene of
tests/validation/test_convergence.py, where m2/(6 xi^2) = 0.18); as h -> 0 at fixed s_R the rest
is the error of the field between droplets, which converges.

Time dependence: the pair field present at a read is, like the self-field, a history sum of the
scheme; it is treated the same way (exact for a steady sink): the steady :math:`g_{ij'}` with
forward Euler, the history sum with exact diffusion steps. The point-point term is the
quasi-static one; pairs are at most 2 (K_i + K_j) h ~ 60 um apart, which diffusion crosses in
r^2/(6D) <= 12 s, short against the growth time of the droplets (~100 s). Kernel widths wider
than s_h snap up to a ladder s_h 2^(k/16), so pair potentials stay valid for many steps.

Measured (tests/validation/test_coupling.py, bench/bench_validation.py): one droplet follows the
quasi-static law within 1 % for h = 4R ... R/4 (point: 30-80 % too slow). Fig. 3 scene, 200 um box,
seed 1, 1501 droplets: sphere_self gives 37 cavitated droplets and mean R = 9.016 um for h = 5, 4
and 2.5 um; the point sink with forward Euler (the paper's method) gives 66, 73 and 96. The
kernel-width and grid convergence of the corrected coupling: bench/bench_convergence.md.
"""

from __future__ import annotations

import enum
import math

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from elastocav.validation import kernels
from elastocav.validation.dynamics import compute_fluxes
from elastocav.validation.grid import Box
from elastocav.validation.overlap import PairTable

__all__ = ["Coupling", "DropletCoupling"]


class Coupling(enum.Enum):
    """Droplet-grid coupling."""

    SPHERE = "sphere"  #: background read, self and overlap (pair, wall image) corrections (default)
    SPHERE_SELF = (
        "sphere_self"  #: self-potential correction only (the default before the overlap fix)
    )
    POINT = "point"  #: the paper's point sink in the containing cell (does not converge)


#: wide kernel widths snap up to s_h * 2^(k / WIDTH_LADDER): pair potentials stay valid for many
#: steps (the corrected result does not depend on the width, so rounding it up is harmless)
WIDTH_LADDER = 16


class _PairSystem:
    """Index structure of the coupled flux system of one pair list (module docstring).

    ``own``: pairs of a droplet with its own wall images (rows ``own_i``); ``off``: the other
    pairs with i < j, as local rows ``li`` / columns ``lj`` among ``nodes`` (the droplets that
    have a partner), sorted by row. The system is symmetric (M_ij = M_ji: the lattice and the
    point potentials of a pair are), so each pair is stored once and acts both ways.
    ``active``: only pairs of two active droplets count (padding exerts and feels nothing).
    """

    def __init__(self, i: np.ndarray, j: np.ndarray, active: np.ndarray | None):
        use = np.ones(len(i), bool) if active is None else active[i] & active[j]
        self.own = np.flatnonzero(use & (i == j))
        self.own_i = i[self.own]
        off = np.flatnonzero(use & (i < j))  # the transposes (j, i) carry the same values
        # the droplets with a partner, ascending, and each one's local index: a mask over the
        # droplets (O(pairs + droplets); np.unique sorted all 2 x pairs ends: 168 -> 37 ms a call
        # for the 1.6e6 pairs of the 1 mm box, a call per step; docs/validation_solver.md)
        size = int(max(i.max(initial=-1), j.max(initial=-1))) + 1
        has_partner = np.zeros(size, bool)
        has_partner[i[off]] = True
        has_partner[j[off]] = True
        nodes = np.flatnonzero(has_partner)
        local_of = np.cumsum(has_partner, dtype=np.int64) - 1
        li, lj = local_of[i[off]].astype(np.int32), local_of[j[off]].astype(np.int32)
        order = np.argsort(li, kind="stable")  # rows in order: the solve writes sequentially
        self.nodes, self.off, self.li, self.lj = nodes, off[order], li[order], lj[order]

    def matrix(self, c: np.ndarray):
        """The symmetric coupling matrix C (scipy.sparse) with pair values c."""
        n = len(self.nodes)
        rows, cols = np.concatenate([self.li, self.lj]), np.concatenate([self.lj, self.li])
        return scipy.sparse.csr_matrix((np.concatenate([c, c]), (rows, cols)), shape=(n, n))


_ITERATIONS = 100

if kernels.numba is not None:

    @kernels.numba.njit(cache=True, nogil=True)
    def _couple(out, li, lj, c, x):  # pragma: no cover - compiled
        # out = C x, each stored pair acting both ways (C symmetric)
        out[:] = 0.0
        for k in range(len(li)):
            out[li[k]] += c[k] * x[lj[k]]
            out[lj[k]] += c[k] * x[li[k]]

    @kernels.numba.njit(cache=True, nogil=True)
    def _dot(x, y):  # pragma: no cover - compiled
        # a plain loop, not np.dot: numba's np.dot calls BLAS, whose threads (OpenBLAS splits a
        # dot above ~1e4 entries) cost 20x on a loaded machine (a 400 um system of 11938
        # nodes: 94 ms per solve with np.dot, 4.7 ms with this loop; 4.4 ms with one BLAS thread)
        s = 0.0
        for k in range(len(x)):
            s += x[k] * y[k]
        return s

    @kernels.numba.njit(cache=True, nogil=True)
    def _cg_compiled(diagonal, li, lj, c, b, tol, iterations):  # pragma: no cover - compiled
        q = b / diagonal
        Cp = np.empty_like(b)
        _couple(Cp, li, lj, c, q)
        r = Cp.copy()  # b - (D - C) q with D q = b
        z = r / diagonal
        p = z.copy()
        rz = _dot(r, z)
        for _ in range(iterations):
            if np.max(np.abs(z)) <= tol * np.max(np.abs(q)):
                return q, True
            _couple(Cp, li, lj, c, p)
            Ap = diagonal * p - Cp
            curvature = _dot(p, Ap)
            if not curvature > 0.0:  # not positive definite: let the direct solve decide
                return q, False
            step = rz / curvature
            q += step * p
            r -= step * Ap
            z = r / diagonal
            rz_new = _dot(r, z)
            p = z + (rz_new / rz) * p
            rz = rz_new
        return q, False


def _cg_numpy(diagonal, C, b, tol, iterations):
    """:func:`_cg_compiled` with a scipy.sparse C (the same iterations, to rounding)."""
    q = b / diagonal
    r = C @ q
    z = r / diagonal
    p = z.copy()
    rz = float(r @ z)
    for _ in range(iterations):
        if np.max(np.abs(z)) <= tol * np.max(np.abs(q)):
            return q, True
        Ap = diagonal * p - C @ p
        curvature = float(p @ Ap)
        if not curvature > 0.0:
            return q, False
        step = rz / curvature
        q = q + step * p
        r = r - step * Ap
        z = r / diagonal
        rz_new = float(r @ z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return q, False


def _solve_coupled(
    diagonal: np.ndarray, system: _PairSystem, c: np.ndarray, b: np.ndarray, tol: float = 1e-13
) -> np.ndarray:
    """Solve (diag(a) - C) q = b, C = the ``system``'s pairs with values c.

    Conjugate gradients preconditioned with the diagonal (the matrix is symmetric positive
    definite: module docstring), started from diag(a)^-1 b and stopped when the preconditioned
    residual diag(a)^-1 (b - A q) -- the change a Jacobi sweep would make -- is below ``tol``
    relative to q. Measured spectral radius of diag(a)^-1 C: 0.12-0.26 in the Fig. 3 200 um
    scene, 0.45 in the dense corner m = 1e-2 of app/extremes.py (every kernel overlaps ~340
    others), where Jacobi sweeps needed 36 iterations and conjugate gradients about 20; 0.45 in
    the 400 um Fig. 3 box (11952 nodes), which takes at most 18 iterations (mean 15.7; every
    20th of 2712 solves sampled; none fell back to the direct solve). A
    system that does not converge in 100 iterations gets the sparse direct solve. Compiled
    (numba, on the pair list itself) when installed, else scipy.sparse; the two agree to rounding.
    """
    C = None
    if kernels.numba is not None:
        q, done = _cg_compiled(diagonal, system.li, system.lj, c, b, tol, _ITERATIONS)
    else:
        C = system.matrix(c)
        q, done = _cg_numpy(diagonal, C, b, tol, _ITERATIONS)
    if done:
        return q
    if C is None:
        C = system.matrix(c)
    A = (scipy.sparse.diags(diagonal) - C).tocsc()
    return scipy.sparse.linalg.spsolve(A, b)


class _Group:
    """Kernels of a subset of droplets: folded flat indices, weights, autocorrelations, g.

    ``use``: None, or a mask of the rows that scatter (the static group keeps the rows of the
    droplets whose wider kernels are in a later group: a later group overrides reads and
    self-potentials, and the masked rows scatter nothing).
    """

    def __init__(self, idx, flat, wprod, a, g, s, m2, use=None):
        self.idx, self.flat, self.wprod, self.a, self.g, self.s = idx, flat, wprod, a, g, s
        self.m2 = m2  # second moment <|x - x_i|^2>_w of each kernel, um^2
        self.use = use


class DropletCoupling:
    """Kernels, reads, self-potentials and scatters for droplets at fixed positions.

    Args:
        positions: (N, 3) droplet centres in um.
        box: the grid.
        coupling: :class:`Coupling`.
        width_cells: s_h, smallest kernel width in cells (sphere).
        width_radii: s_R, kernel width in droplet radii once larger (sphere).
        cutoff: kernel cut at cutoff * width (sphere).
    """

    def __init__(
        self,
        positions: np.ndarray,
        box: Box,
        coupling: Coupling,
        *,
        width_cells: float = 1.0,
        width_radii: float = 1.5,
        cutoff: float = 2.0,
    ):
        self.box, self.coupling = box, coupling
        self.width_cells, self.width_radii, self.cutoff = width_cells, width_radii, cutoff
        self.n = box.cells
        self.size = self.n**3
        self.p = positions / box.spacing - 0.5  # index-space positions, (N, 3)
        self.N = len(positions)
        self._hist_cache: dict[tuple[str, float], np.ndarray] = {}
        idx = np.arange(self.N)
        self._system_of: tuple | None = None  # (pair list, active, _PairSystem) of the last call
        self._groups_of: tuple | None = None  # (widths, groups) of the last call of groups()
        self._wide_cache: dict[int, _Group] = {}  # window half-width K -> last group built
        self._g_width = np.full(self.N, np.nan)  # width of each droplet's last self-potential
        self._g_value = np.zeros(self.N)  # and its value
        if coupling is Coupling.POINT:
            js, ws = zip(
                *(kernels.compute_point_weights(self.p[:, d]) for d in range(3)), strict=True
            )
            flat, wprod = kernels.compute_flat(*js, *ws, self.n, box.periodic)
            a = [np.ones((self.N, 1))] * 3
            zero = np.zeros(self.N)
            self._static = _Group(idx, flat, wprod, a, zero, zero, zero)
        else:
            # the static kernels in the order of their cells (x, then y, then z: the field's
            # memory order), not the droplets': consecutive rows of a gather or scatter then
            # touch neighbouring memory (a 1 mm box: 1.9e5 kernels of 64 cells in a 64 MB field)
            cell = np.floor(self.p + 0.5).astype(np.int64)
            order = np.lexsort((cell[:, 2], cell[:, 1], cell[:, 0]))
            self._static = self._build(order, np.full(self.N, float(width_cells)))
        self._pairs = (
            PairTable(positions, box, cutoff, width_cells) if coupling is Coupling.SPHERE else None
        )

    @property
    def static_autocorrelation(self) -> np.ndarray:
        """x-autocorrelations of the static (narrowest) kernels: shared by every narrow group."""
        return self._static.a[0]

    def _build(self, idx: np.ndarray, s: np.ndarray) -> _Group:
        K = max(1, math.ceil(self.cutoff * float(s.max(initial=0.0))))
        js, ws = zip(
            *(kernels.compute_gaussian_weights(self.p[idx, d], s, K) for d in range(3)), strict=True
        )
        flat, wprod = kernels.compute_flat(*js, *ws, self.n, self.box.periodic)
        a = [kernels.autocorrelation(w) for w in ws]
        # <|x - x_i|^2>_w of the sampled weights (unfolded: at a wall the kernel reads the mirror
        # image of the field, whose even extension is as smooth as the field)
        m2 = self.box.spacing**2 * sum(
            np.einsum("ij,ij->i", w, (jd - self.p[idx, d, None]) ** 2)
            for d, (jd, w) in enumerate(zip(js, ws, strict=True))
        )
        # a droplet's self-potential depends on its position and width only (its window K is
        # that of its width's bin): a bin rebuilt because one member widened computes only the
        # members whose width changed (the 480-point quadratures were 16 % of a 400 um run);
        # a kernel's value does not depend on the batch (kernels._overlap), so a resumed run
        # that computes the whole bin repeats the uninterrupted run's bits
        known = self._g_width[idx] == s
        g = np.where(known, self._g_value[idx], 0.0)
        if not known.all():
            new = ~known
            g[new] = kernels.compute_self_potential(*(ad[new] for ad in a))
            self._g_width[idx], self._g_value[idx] = s, g
        return _Group(idx, flat, wprod, a, g, s, m2)

    def widths(self, radii: np.ndarray) -> np.ndarray:
        """Kernel widths s in cells: max(s_h, s_R R / h), snapped up to the ladder (sphere)."""
        s = np.maximum(self.width_cells, self.width_radii * radii / self.box.spacing)
        if self.coupling is Coupling.SPHERE:
            wide = s > self.width_cells * (1 + 1e-12)
            k = np.ceil(WIDTH_LADDER * np.log2(s[wide] / self.width_cells) - 1e-9)
            s[wide] = self.width_cells * 2.0 ** (k / WIDTH_LADDER)
        return s

    def groups(self, radii: np.ndarray) -> list[_Group]:
        """Kernels for the current radii: one static group, plus groups of wider kernels.

        Groups are kept while their widths stay on the same rung of the ladder (most steps, and
        the second stage of a step): only groups whose members or widths changed are rebuilt.
        """
        if self.coupling is Coupling.POINT:
            return [self._static]
        s = self.widths(radii)
        last = self._groups_of
        if last is not None and np.array_equal(s, last[0]):
            return last[1]
        wide = s > self.width_cells * (1 + 1e-12)
        if not wide.any():
            out = [self._static]
        else:
            out = [self._narrow_group(~wide, last)]
            wide_idx = np.flatnonzero(wide)
            # bin widths by window size so kernels of one group share an array shape
            K = np.ceil(self.cutoff * s[wide_idx]).astype(int)
            cache = {}
            for k in np.unique(K):
                sel = wide_idx[k == K]
                old = self._wide_cache.get(int(k))
                if (
                    old is not None
                    and np.array_equal(old.idx, sel)
                    and np.array_equal(old.s, s[sel])
                ):
                    cache[int(k)] = old
                else:
                    cache[int(k)] = self._build(sel, s[sel])
                out.append(cache[int(k)])
            self._wide_cache = cache
        self._groups_of = (s, out)
        return out

    def _narrow_group(self, narrow: np.ndarray, last: tuple | None) -> _Group:
        """The static kernels, scattering for the droplets in ``narrow`` only (no copies)."""
        st = self._static
        use = narrow[st.idx]  # per row of the static group
        if last is not None:
            old = last[1][0]
            if old.use is not None and np.array_equal(old.use, use):
                return old
        return _Group(st.idx, st.flat, st.wprod, st.a, st.g, st.s, st.m2, use=use)

    def read(self, field: np.ndarray, groups: list[_Group]) -> np.ndarray:
        """Kernel reads c_read (N,)."""
        flat_field = field.reshape(-1)
        out = np.empty(self.N)
        for gr in groups:  # later groups override
            out[gr.idx] = kernels.gather(flat_field, gr.flat, gr.wprod)
        return out

    def second_moments(self, groups: list[_Group]) -> np.ndarray:
        """m2_i = <|x - x_i|^2>_w (um^2) of each droplet's kernel (0 for ``point``)."""
        out = np.zeros(self.N)
        for gr in groups:  # later groups override
            out[gr.idx] = gr.m2
        return out

    def self_potential(self, groups: list[_Group], tau: float, scheme: str) -> np.ndarray:
        """Dimensionless self-field g_hist per droplet at the read (0 for ``point``).

        ``scheme``: ``"euler"`` (forward Euler: g) or ``"exact"`` (exact diffusion).
        """
        out = np.zeros(self.N)
        if self.coupling is Coupling.POINT:
            return out
        for i, gr in enumerate(groups):
            if scheme == "euler":
                # forward Euler removes and diffuses in the same update, so the last removal is
                # still undiffused at the next read: the history sum is sum_{n>=0} = g exactly
                out[gr.idx] = gr.g
            elif i == 0:
                # narrow kernels never change: cache their history sums per step size
                key = (scheme, tau)
                full = self._hist_cache.get(key)
                if full is None:
                    st = self._static
                    full = kernels.compute_history_potential(*st.a, tau, st.g)
                    if len(self._hist_cache) > 256:
                        self._hist_cache.clear()
                    self._hist_cache[key] = full
                out[gr.idx] = full  # rows of the static group
            else:
                out[gr.idx] = kernels.compute_history_potential(*gr.a, tau, gr.g)
        return out

    def scatter(
        self, amounts: np.ndarray, groups: list[_Group], out: np.ndarray | None = None
    ) -> np.ndarray:
        """Field (shape of the grid) with amounts[i] * w_ij put into the cells of droplet i;
        ``out``: a float64 grid to write it into (overwritten), else a new one."""
        if out is None:
            out = np.zeros(self.size)
        else:
            out = out.reshape(-1)  # a view (a grid is C-contiguous)
            out.fill(0.0)
        for gr in groups:
            if len(gr.idx):
                a = amounts[gr.idx]
                if gr.use is not None:
                    a = np.where(gr.use, a, 0.0)
                kernels.scatter_add(out, gr.flat, gr.wprod, a)
        return out.reshape(self.box.shape)

    def fluxes(
        self,
        groups: list[_Group],
        radii: np.ndarray,
        c_read: np.ndarray,
        c_eq: np.ndarray,
        dc_dV: np.ndarray,
        *,
        tau: float,
        scheme: str,
        D: float,
        c_in: float,
        dt: float,
        theta: float,
        active: np.ndarray | None = None,
        g_hist: np.ndarray | None = None,
    ) -> np.ndarray:
        """Material fluxes q_i (material/s, > 0 into the droplet) of Eq. [radial_dynamics].

        Self-potential correction for every coupling but ``point``; for ``sphere`` also the
        overlap correction, solved as the sparse symmetric system of the module docstring.
        ``active``: droplets taking part (padding droplets neither feel nor exert corrections).
        ``g_hist``: :meth:`self_potential` of these groups, if the caller has it already.
        """
        h = self.box.spacing
        g = self.self_potential(groups, tau, scheme) if g_hist is None else g_hist
        if self._pairs is None:
            return compute_fluxes(
                radii, c_read, c_eq, dc_dV, g, D=D, c_in=c_in, h=h, dt=dt, theta=theta
            )
        s = np.empty(self.N)
        for gr in groups:
            s[gr.idx] = gr.s
        i, j, op, g_lattice = self._pairs.potentials(s, tau if scheme == "exact" else None)
        correction = g_lattice - self._pairs.point_potentials(i, j, op, radii)
        system = self._system(i, j, active)
        # a droplet and its own wall images: a change of its self-potential
        g = g + np.bincount(system.own_i, correction[system.own], minlength=self.N)
        q = compute_fluxes(radii, c_read, c_eq, dc_dV, g, D=D, c_in=c_in, h=h, dt=dt, theta=theta)
        if len(system.nodes):
            nodes = system.nodes
            R = radii[nodes]
            diagonal = h / (4.0 * math.pi * R) - g[nodes] + theta * D * h * dt * dc_dV[nodes] / c_in
            q[nodes] = _solve_coupled(
                diagonal, system, correction[system.off], D * h * (c_read[nodes] - c_eq[nodes])
            )
        return q

    def _system(self, i: np.ndarray, j: np.ndarray, active: np.ndarray | None) -> _PairSystem:
        """The index structure of the flux system for this pair list (kept while it is valid)."""
        last = self._system_of
        if (
            last is not None
            and last[0] is i
            and (active is None) == (last[1] is None)
            and (active is None or np.array_equal(active, last[1]))
        ):
            return last[2]
        system = _PairSystem(i, j, active)
        self._system_of = (i, None if active is None else active.copy(), system)
        return system
