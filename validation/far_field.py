r"""The rate of change of each droplet's far field, for the far-field correction of ``sphere``.

The correction (:mod:`~elastocav.validation.coupling`, "Far-field correction") reads droplet i's
far field at its centre, :math:`c_\mathrm{read} - m_{2,i}\,\dot c_{\mathrm{far},i}/(6D)`. The
rate :math:`\dot c_{\mathrm{far},i}` comes from the run itself, not from the protocol: from the
background :math:`b_i` that drove the droplet's flux at the first evaluation of every accepted
step (:attr:`~elastocav.validation.exchange.Exchange.background`, the kernel average of the far
field, before the correction), filtered and extrapolated:

* **Filter.** :math:`\bar b` follows :math:`\dot{\bar b} = (b - \bar b)/T_i` with
  :math:`T_i = m_{2,i}/D` (the diffusion time across the kernel), integrated exactly for b linear
  between the samples; the rate is :math:`r = (b - \bar b)/T_i`. For a linear trend
  :math:`b = b_0 + k t` this is k exactly (no lag); otherwise :math:`r = \dot b - T\ddot b + \dots`.
  Why a filter and not the secant over the last step: b holds the steady self-field of the
  *current* flux, which follows a change of the correction at once,
  :math:`\partial b/\partial(\text{shift}) = -\beta/(1-\beta)`, :math:`\beta = 4\pi g R/h`; a
  secant over a step dt would feed the correction back into itself with gain
  :math:`\beta/(1-\beta)\,m_2/(6 D\,dt)`, which the short steps at a cavitation make > 1 (measured:
  Fig. 3 160 um scene, |rate| 0.03 -> 0.7 -> 20 /s within three steps of 0.01 s at t = 188 s).
  Through the filter the gain is at most :math:`\beta/(1-\beta)\,m_2/(6 D T) = \beta/(6(1-\beta))`
  per step (0.12 at beta = 0.42), so the recursion converges. A droplet's own cavitation
  transient (its q jumps, its read's steady self-field with it) enters the rate smoothed over T.
* **Extrapolation.** A step uses the rate at the time of the field it reads, extrapolated
  linearly from the last two samples (a rate held over the next step would lag it by O(dt) and
  make etd2 first order in the correction term). The extrapolation reaches at most twice the
  last sample interval ahead (a fixed-step etd2 stage 2 reaches exactly that), which bounds the
  feedback through the slope: with the per-step gain 0.12 and weights 3 and 2 of the last two
  rates the recursion's roots stay below 0.7 in modulus.

The estimate's error is the filter's lag of a curving trend, O(T d^2b/dt^2), independent of
dt (the filter is fixed), so the scheme keeps its order in dt; relative to the correction it is
T/tau_c, tau_c the time over which the far field's rate changes (hundreds of s in the quench,
T = 1-30 s). A droplet without history (padding, or just nucleated) gets rate 0 until it has
two samples. All state is in :meth:`memory` (checkpoints resume bit for bit).
"""

from __future__ import annotations

import numpy as np

__all__ = ["FarFieldRate"]


class FarFieldRate:
    """Filtered rate of change of each droplet's background (module docstring)."""

    def __init__(self):
        self.last: np.ndarray | None = None  # last sample b (NaN: padding)
        self.filtered: np.ndarray | None = None  # b-bar at the last sample
        self.rate: np.ndarray | None = None  # r at the last sample
        self.rate_before: np.ndarray | None = None  # r at the sample before
        self.t_last: float | None = None
        self.t_before: float | None = None

    def at(self, t: float) -> np.ndarray | None:
        """The rate (1/nu/s) at time t >= the last sample, extrapolated; None before any."""
        if self.rate is None:
            return None
        if self.t_before is None or self.t_last is None or not self.t_last > self.t_before:
            return self.rate
        interval = self.t_last - self.t_before
        ahead = min(max(t - self.t_last, 0.0), 2.0 * interval)
        return self.rate + (self.rate - self.rate_before) * (ahead / interval)

    def update(self, t: float, background: np.ndarray, m2: np.ndarray, D: float) -> None:
        """Take the sample ``background`` (NaN for padding) of the step that began at t."""
        b = np.asarray(background, dtype=float)
        if self.last is None or self.t_last is None:
            # the first sample, or the first after a restart: the filter starts here, the rates
            # (if any) are held until the next sample
            if self.rate is None:
                self.rate = np.zeros(len(b))
            self.rate_before = self.rate.copy()
            self.last, self.filtered = b.copy(), b.copy()
            self.t_last, self.t_before = t, None
            return
        if not t > self.t_last:
            return  # the same time again (no step in between): nothing to add
        dt = t - self.t_last
        T = np.maximum(m2 / D, 1e-300)
        x = dt / T
        e = np.exp(-x)
        # exact for b linear between the samples: c = 1 - (1 - e)/x (-> x/2 for small x)
        small = x < 1e-8
        c = np.where(small, 0.5 * x, 1.0 - np.divide(1.0 - e, x, out=np.ones_like(x), where=~small))
        known = np.isfinite(self.last) & np.isfinite(b)
        filtered = np.where(
            known, e * self.filtered + (1.0 - e) * self.last + (b - self.last) * c, b
        )
        rate = np.where(known, (b - filtered) / T, 0.0)
        self.rate_before = np.where(known, self.rate, 0.0)  # a new droplet: no slope yet
        self.rate = rate
        self.last, self.filtered = b.copy(), filtered
        self.t_before, self.t_last = self.t_last, t

    def restart(self) -> None:
        """A droplet nucleated: its material left the field at once, a jump of every nearby
        background that is no far-field trend. Keep the rates, restart the filter at the next
        sample (the rates are held until the one after)."""
        self.last = self.filtered = None
        self.t_last = self.t_before = None

    def memory(self) -> dict:
        """Arrays and times for a checkpoint (None where there is none yet)."""
        return {
            "far_last": self.last,
            "far_filtered": self.filtered,
            "far_rate": self.rate,
            "far_rate_before": self.rate_before,
            "far_t_last": self.t_last,
            "far_t_before": self.t_before,
        }

    def restore(self, memory: dict) -> None:
        """Inverse of :meth:`memory`."""
        self.last = memory.get("far_last")
        self.filtered = memory.get("far_filtered")
        self.rate = memory.get("far_rate")
        self.rate_before = memory.get("far_rate_before")
        self.t_last = memory.get("far_t_last")
        self.t_before = memory.get("far_t_before")
