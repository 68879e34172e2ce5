"""Torque and torque-rate bounds on the τ part of the box.

    max(−τ̄, τ_prev − ρ dt) ≤ τ ≤ min(τ̄, τ_prev + ρ dt)

with τ̄ the safety torque (N·m, :mod:`kdtransfer.robot.limits`) and ρ the torque rate (N·m/s).
τ_prev is the torque sent at the previous tick (always inside ±τ̄, so the box is never empty).
Before the first command (``τ_prev`` unknown: parameter ``rate_on`` = 0) only ±τ̄ applies.
The box is a CasADi expression in the tick kernel; :meth:`TorqueLimit.clip` is the same box
in NumPy for outputs computed outside the QP (the safe hold).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from kdtransfer.control.contracts.limit import Limit
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.robot.limits import JointLimits

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


class TorqueLimit(Limit):
    """The torque and torque-rate box on τ (hard)."""

    block = "tau"

    def __init__(self, limits: JointLimits, dt: float, rate_limit: bool = True) -> None:
        nv = len(limits.torque)
        super().__init__({"tau_max": nv, "step_max": nv, "tau_prev": nv, "rate_on": 1})
        self.tau_max = limits.torque.copy()
        self.step_max = limits.torque_rate * dt
        self.rate_limit = rate_limit
        self.set("tau_max", self.tau_max)
        self.set("step_max", self.step_max)

    def set_previous(self, tau_prev: FloatArray | None) -> None:
        """τ_prev of the next tick's box (None: no previous command, only ±τ̄)."""
        on = tau_prev is not None and self.rate_limit
        self.values["rate_on"][0] = 1.0 if on else 0.0
        if tau_prev is not None:
            self.values["tau_prev"][:] = tau_prev

    def bounds(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return self.expressions(p)

    @staticmethod
    def expressions(p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """(lower, upper) torque bounds, N·m."""
        tau_max, step, prev = p["tau_max"], p["step_max"], p["tau_prev"]
        on = p["rate_on"] > 0.5
        lo = ca.if_else(on, ca.fmax(-tau_max, prev - step), -tau_max)
        hi = ca.if_else(on, ca.fmin(tau_max, prev + step), tau_max)
        return lo, hi

    def box(self, tau_prev: FloatArray | None) -> tuple[FloatArray, FloatArray]:
        """The same box in NumPy."""
        lo, hi = -self.tau_max, self.tau_max
        if tau_prev is not None and self.rate_limit:
            lo = np.maximum(lo, tau_prev - self.step_max)
            hi = np.minimum(hi, tau_prev + self.step_max)
        return lo, hi

    def clip(self, tau: FloatArray, tau_prev: FloatArray | None, out: FloatArray) -> bool:
        """Project ``tau`` into the box (into ``out``); True if anything was clipped."""
        lo, hi = self.box(tau_prev)
        clipped = bool(np.any(tau > hi) or np.any(tau < lo))
        np.minimum(tau, hi, out=out)
        np.maximum(out, lo, out=out)
        return clipped
