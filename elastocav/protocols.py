"""Cooling protocols: the saturation concentration c_sat(t) (Eq. [quench] and its multi-rate forms).

A protocol is piecewise linear in time: c_sat starts at c0, decreases with rate alpha_k on segment k
and stays at c0 - delta_c once it gets there. The linear quench of Eq. [quench] is the one-segment
case; the double quench of Fig. 5 and the triple quench of SI Fig. [Triple_quench] have two and three
segments. Because c_sat is piecewise linear, its value, its rate and its time integral are exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["CoolingProtocol"]


@dataclass(frozen=True)
class CoolingProtocol:
    """Piecewise-linear decrease of c_sat from ``c0`` to ``c0 - delta_c``.

    Args:
        c0: initial saturation concentration (1/nu).
        delta_c: total decrease (1/nu), > 0 and < c0.
        rates: rates alpha_k (1/(s nu)) of the segments, all > 0.
        switch_times: times (s) at which rate k+1 takes over; ``len(rates) - 1`` increasing values.
    """

    c0: float
    delta_c: float
    rates: tuple[float, ...]
    switch_times: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        rates = tuple(float(a) for a in self.rates)
        switches = tuple(float(t) for t in self.switch_times)
        if not rates or any(not (math.isfinite(a) and a > 0) for a in rates):
            raise ValueError(
                f"parameter rates={self.rates!r}: need at least one rate, each finite > 0"
            )
        if len(switches) != len(rates) - 1:
            raise ValueError(
                f"parameter switch_times={self.switch_times!r}: need len(rates)-1 = {len(rates) - 1} values"
            )
        if any(not math.isfinite(t) for t in switches) or any(
            b <= a for a, b in zip((0.0, *switches), switches, strict=False)
        ):
            raise ValueError(
                f"parameter switch_times={self.switch_times!r}: must be finite, > 0, increasing"
            )
        if not (0 < self.delta_c < self.c0):
            raise ValueError(
                f"parameter delta_c={self.delta_c!r} outside the allowed range (0, c0={self.c0})"
            )
        object.__setattr__(self, "rates", rates)
        object.__setattr__(self, "switch_times", switches)
        # breakpoints (t_k, c_k) of the piecewise-linear c_sat, ending where c0 - delta_c is reached
        times, values = [0.0], [float(self.c0)]
        c_end = self.c0 - self.delta_c
        for k, a in enumerate(rates):
            t_next = switches[k] if k < len(switches) else math.inf
            c_next = values[-1] - a * (t_next - times[-1])
            if c_next <= c_end:
                times.append(times[-1] + (values[-1] - c_end) / a)
                values.append(c_end)
                break
            times.append(t_next)
            values.append(c_next)
        object.__setattr__(self, "_times", np.array(times))
        object.__setattr__(self, "_values", np.array(values))
        # exact integral of c_sat at each breakpoint (trapezoid is exact for linear segments)
        seg = 0.5 * np.diff(self._times) * (self._values[1:] + self._values[:-1])
        object.__setattr__(self, "_cumint", np.concatenate([[0.0], np.cumsum(seg)]))

    @classmethod
    def linear(cls, c0: float, alpha: float, delta_c: float) -> CoolingProtocol:
        """The linear quench of Eq. [quench]: c_sat = c0 - alpha t until c0 - delta_c."""
        return cls(c0=c0, delta_c=delta_c, rates=(alpha,))

    @classmethod
    def from_parameters(cls, params) -> CoolingProtocol:
        """The protocol of a :class:`~elastocav.Parameters` (``alpha`` then ``rate_changes``)."""
        rates = (params.alpha, *(a for _, a in params.rate_changes))
        switches = tuple(t for t, _ in params.rate_changes)
        return cls(c0=params.c0, delta_c=params.delta_c, rates=rates, switch_times=switches)

    @property
    def t_final(self) -> float:
        """Time (s) at which c_sat reaches c0 - delta_c (t_final = delta_c/alpha for Eq. [quench])."""
        return float(self._times[-1])

    @property
    def breakpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """Times (s) and values (1/nu) of c_sat at which its slope changes."""
        return self._times.copy(), self._values.copy()

    def c_sat(self, t):
        """Saturation concentration c_sat(t) in 1/nu (Eq. [quench]); constant before 0 and after t_final."""
        return np.interp(t, self._times, self._values)

    def rate(self, t):
        """-dc_sat/dt in 1/(s nu) at time t (right-continuous; 0 after t_final)."""
        t = np.asarray(t, dtype=float)
        k = np.searchsorted(self._times, t, side="right") - 1
        slopes = np.concatenate([[0.0], -np.diff(self._values) / np.diff(self._times), [0.0]])
        return slopes[np.clip(k + 1, 0, len(slopes) - 1)] * (t >= 0)

    def integral(self, t):
        """Exact integral of c_sat from 0 to t, in s/nu."""
        t = np.asarray(t, dtype=float)
        tc = np.clip(t, 0.0, self.t_final)
        k = np.clip(np.searchsorted(self._times, tc, side="right") - 1, 0, len(self._times) - 2)
        t0, c0 = self._times[k], self._values[k]
        c1 = np.interp(tc, self._times, self._values)
        inside = self._cumint[k] + 0.5 * (tc - t0) * (c0 + c1)
        return (
            inside
            + self._values[-1] * np.maximum(t - self.t_final, 0.0)
            + self.c0 * np.minimum(t, 0.0)
        )

    def time_of(self, c):
        """Earliest time (s) at which c_sat reaches ``c`` (c0 - delta_c <= c <= c0); inverse of c_sat."""
        c = np.asarray(c, dtype=float)
        if np.any((c > self.c0) | (c < self._values[-1])):
            raise ValueError(
                f"parameter c={c!r} outside the allowed range [{self._values[-1]}, {self.c0}] of c_sat"
            )
        # c_sat is strictly decreasing on [0, t_final]: interpolate on the reversed breakpoints
        return np.interp(c, self._values[::-1], self._times[::-1])
