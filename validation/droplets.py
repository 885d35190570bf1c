"""Initial droplet configurations: immobile droplets at uniform random positions.

Schema: ``positions`` (N, 3) in um, ``thresholds`` (N,) -- the per-droplet parameter of the pressure
law: the cavitation pressure P_cav^(i) in Pa (Breakage) or the mesh size ell_i in um (Neo-Hookean).
All droplets start at R_i(0) = ell (the paper's initial condition).

The thresholds come from the law, :meth:`elastocav.materials.Material.sample_thresholds`: Breakage
P_cav^(i) uniform in [P_cav_min, P_cav_min + eta] (the distribution whose cumulative function is
Eq. [Cummulative_distribution]), Neo-Hookean ell_i uniform in [ell, ell_max] (Fig. 2 caption).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from elastocav.parameters import Parameters

__all__ = ["Droplets", "resolve_seed", "sample_droplets"]


def resolve_seed(rng) -> int:
    """A recorded integer seed from ``rng`` (Generator, int seed, or None: fresh)."""
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(2**63 - 1))
    if rng is None:
        return int(np.random.SeedSequence().entropy % (2**63 - 1))
    return int(rng)


@dataclass(frozen=True, eq=False)
class Droplets:
    """Positions and pressure-law thresholds of N immobile droplets."""

    positions: np.ndarray
    """(N, 3) droplet centres in um, inside [0, L)^3."""
    thresholds: np.ndarray
    """(N,) P_cav^(i) in Pa (Breakage) or ell_i in um (Neo-Hookean)."""
    seed: int | None = None
    """Seed the configuration was drawn with (None: given by hand)."""

    def __post_init__(self) -> None:
        pos = np.asarray(self.positions, dtype=float).reshape(-1, 3)
        thr = np.asarray(self.thresholds, dtype=float).reshape(-1)
        if len(pos) != len(thr):
            raise ValueError(f"parameter thresholds: {len(thr)} values for {len(pos)} positions")
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "thresholds", thr)

    def __len__(self) -> int:
        return len(self.thresholds)


def sample_droplets(
    params: Parameters, box_length: float, *, rng=None, count: int | None = None
) -> Droplets:
    """Draw droplets uniformly in the cube [0, L)^3.

    Args:
        params: model parameters (pressure law, m, thresholds).
        box_length: L in um.
        rng: Generator, integer seed or None; the seed used is recorded in the result.
        count: fixed number of droplets; None draws it from Poisson(m L^3).
    """
    seed = resolve_seed(rng)
    gen = np.random.default_rng(seed)
    volume = box_length**3
    n = int(gen.poisson(params.m * volume)) if count is None else int(count)
    if n < 0:
        raise ValueError(f"parameter count={count!r} outside the allowed range: >= 0")
    positions = gen.uniform(0.0, box_length, size=(n, 3))
    thresholds = params.material.sample_thresholds(gen, n)
    return Droplets(positions=positions, thresholds=thresholds, seed=seed)
