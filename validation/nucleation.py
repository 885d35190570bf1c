"""Droplets that nucleate during a run (SI section "Numerical Simulations with Nucleation").

The SI lets "a droplet nucleate with probability p_nuc at each time step"; that depends on the step.
Here nucleation is a Poisson process of rate p_nuc (1/s) in the whole box, independent of dt: the
waiting times are exponential with mean 1/p_nuc, the sites uniform in the box and the thresholds
drawn as in :func:`~elastocav.validation.droplets.sample_droplets`. All events are drawn before the
run from one seed, so a seed gives the same events for any step size, and the events before a time
t do not depend on t_end (the draws come in fixed blocks). A new droplet appears with R = ell/2 by
default (the SI: "appears with R < ell"); the solver takes its material from the field around it.

Schema of :class:`NucleationEvents`: ``times`` (K,) in s, increasing; ``positions`` (K, 3) in um;
``thresholds`` (K,) as in :class:`~elastocav.validation.droplets.Droplets`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from elastocav.parameters import Parameters
from elastocav.validation.droplets import resolve_seed

__all__ = ["NucleationEvents", "sample_nucleation"]

_BLOCK = 256  # events drawn per block: fixed, so the first events do not depend on t_end


@dataclass(frozen=True, eq=False)
class NucleationEvents:
    """Times, sites and thresholds of droplets that appear during a run."""

    times: np.ndarray
    """(K,) nucleation times in s, increasing."""
    positions: np.ndarray
    """(K, 3) sites in um, inside [0, L)^3."""
    thresholds: np.ndarray
    """(K,) P_cav^(i) in Pa (Breakage) or ell_i in um (Neo-Hookean)."""
    radius: float
    """Radius of a droplet when it appears, in um (the SI: R < ell)."""
    rate: float
    """p_nuc: nucleation rate in the whole box, in 1/s."""
    seed: int | None = None
    """Seed the events were drawn with (None: given by hand)."""

    def __post_init__(self) -> None:
        times = np.asarray(self.times, dtype=float).reshape(-1)
        pos = np.asarray(self.positions, dtype=float).reshape(-1, 3)
        thr = np.asarray(self.thresholds, dtype=float).reshape(-1)
        if not (len(times) == len(pos) == len(thr)):
            raise ValueError(
                f"parameter times: {len(times)} times, {len(pos)} positions, {len(thr)} thresholds"
            )
        if np.any(np.diff(times) < 0) or np.any(times <= 0):
            raise ValueError("parameter times: must be > 0 and increasing")
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"parameter radius={self.radius!r} outside the allowed range: > 0")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "thresholds", thr)

    def __len__(self) -> int:
        return len(self.times)


def sample_nucleation(
    params: Parameters,
    box_length: float,
    *,
    rate: float,
    t_end: float,
    radius: float | None = None,
    rng=None,
) -> NucleationEvents:
    """Draw the nucleation events of a Poisson process of rate ``rate`` on (0, t_end].

    The number of events is Poisson(rate * t_end); given it, the times are uniform on (0, t_end].

    Args:
        params: model parameters (pressure law and its thresholds, ell).
        box_length: L in um.
        rate: p_nuc in 1/s (the SI: 0.5 1/s), in the whole box.
        t_end: last time in s.
        radius: R of a new droplet in um; default ell/2.
        rng: Generator, integer seed or None; the seed used is recorded in the result.
    """
    if not (math.isfinite(rate) and rate >= 0):
        raise ValueError(f"parameter rate={rate!r} outside the allowed range: finite >= 0")
    if not (math.isfinite(t_end) and t_end >= 0):
        raise ValueError(f"parameter t_end={t_end!r} outside the allowed range: finite >= 0")
    seed = resolve_seed(rng)
    gen = np.random.default_rng(seed)
    times, positions, thresholds = [], [], []
    t_last = 0.0
    while rate > 0 and t_last <= t_end:
        gaps = gen.exponential(1.0 / rate, size=_BLOCK)
        block_t = t_last + np.cumsum(gaps)
        block_x = gen.uniform(0.0, box_length, size=(_BLOCK, 3))
        block_thr = params.material.sample_thresholds(gen, _BLOCK)
        keep = block_t <= t_end
        times.append(block_t[keep])
        positions.append(block_x[keep])
        thresholds.append(block_thr[keep])
        t_last = float(block_t[-1])
    return NucleationEvents(
        times=np.concatenate(times) if times else np.zeros(0),
        positions=np.concatenate(positions) if positions else np.zeros((0, 3)),
        thresholds=np.concatenate(thresholds) if thresholds else np.zeros(0),
        radius=0.5 * params.ell if radius is None else float(radius),
        rate=float(rate),
        seed=seed,
    )
