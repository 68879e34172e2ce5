"""The last stage of every hybrid-controller tick: the torque that leaves, and the safe hold.

Every output passes :meth:`TorqueOutput.emit` or the kernel's own output function: τ rounded to
``TORQUE_DECIMALS`` (1e-9 N·m) and clipped to this tick's torque and torque-rate box, so
|τ| ≤ τ̄ and |τ − τ_prev| ≤ ρ dt hold on every tick, in every fallback; a non-finite τ is
replaced by τ_prev (or zeros before the first command). The emitted τ becomes τ_prev of the
next tick's rate box (:meth:`TorqueOutput.remember`).

:meth:`TorqueOutput.hold` is the safe hold of every failure path (:mod:`.safe_hold`): gravity
compensation, joint damping without its push on the surface, tip damping along the normal and
− J_nᵀ f_hold with f_hold ramped to zero at the force rate, faded in from the last torque — or,
for a joint above 1.05 × its speed limit in free space, proportional braking at the boxes'
limit; q unknown: the last torque. An approach timeout and an implausible force sensor
(:mod:`kdtransfer.control.shared.tick_monitor`) end in the hold too.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from kdtransfer.control.hybrid.kernel.output_function import ACTIVE_LIMITS, TORQUE_DECIMALS
from kdtransfer.control.hybrid.limits import TorqueLimit
from kdtransfer.control.hybrid.safe_hold import SafeHold
from kdtransfer.control.hybrid.tick_output import INFO_KEYS
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import (
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    ControlOutput,
)

NAN = float("nan")


class TorqueOutput:
    """τ_prev, the final clip and the safe hold of one controller.

    Args:
        torque_limit: the controller's torque limit (its ``tau_prev`` parameter is the kernel's
            rate-box centre: :meth:`remember` writes it).
        safe_hold: the hold law.
        out: the buffer the kernel's output function writes τ into (reused for every output).
        force_rate: N/s, the ramp of f_hold to zero.
        dt: control period, s.
    """

    def __init__(
        self,
        torque_limit: TorqueLimit,
        safe_hold: SafeHold,
        out: FloatArray,
        force_rate: float,
        dt: float,
    ) -> None:
        self.torque_limit, self.safe_hold, self.out = torque_limit, safe_hold, out
        self.force_rate, self.dt = force_rate, dt
        self._prev_param = torque_limit.values["tau_prev"]
        self.reset()

    def reset(self) -> None:
        self.tau_prev: FloatArray | None = None
        self.torque_limit.set_previous(None)
        self.safe_hold.sent(None)  # the next hold is a new entry
        self.f_hold = 0.0  # N, the pressing force a hold starts from
        self.last_q: FloatArray | None = None  # the last valid tick's q (the hold's fallback)

    def remember(self, tau: FloatArray) -> FloatArray:
        """τ becomes τ_prev of the next tick's torque-rate box; returns a copy."""
        prev = self._prev_param  # the torque limit's τ_prev parameter (a kernel input)
        if self.tau_prev is None:
            self.torque_limit.set_previous(tau)  # switches the rate box on
        else:
            prev[...] = tau  # the rate box is already on: only its centre moves
        self.tau_prev = prev
        return tau.copy()

    def emit(
        self, tau: FloatArray, lo: FloatArray | None = None, hi: FloatArray | None = None
    ) -> FloatArray:
        """Round to 1e-9 N·m, clip to the torque and torque-rate box (``lo``/``hi`` if this
        tick's box is already computed), remember it as τ_prev, return a copy."""
        out = self.out
        if not math.isfinite(math.fsum(tau.tolist())):
            tau = self.tau_prev if self.tau_prev is not None else np.zeros(out.shape)
            lo = hi = None
        np.round(tau, TORQUE_DECIMALS, out=out)
        if lo is None or hi is None:
            self.torque_limit.clip(out, self.tau_prev, out)
        else:
            np.minimum(out, hi, out=out)
            np.maximum(out, lo, out=out)
        return self.remember(out)

    def hold(
        self,
        status: ControllerStatus,
        q: FloatArray | None,
        v: FloatArray | None,
        reason: str,
        flags: ControlFlag,
        phase: ContactPhase,
        force_bias: float,
        t_start: float,
        surface: tuple[float, tuple[float, float]] = (NAN, (NAN, NAN)),
    ) -> ControlOutput:
        """The safe hold's output (:mod:`.safe_hold`): at q (unknown: the last valid q; none
        ever: the last torque), without damping terms when v is unknown. ``surface``: the
        surface estimate for ``info`` (contact height m, slope)."""
        hold = self.safe_hold
        try:
            self.f_hold = max(0.0, self.f_hold - self.force_rate * self.dt)
            q_use = q if q is not None else self.last_q
            if q_use is None:
                tau = self.tau_prev if self.tau_prev is not None else np.zeros(self.out.shape)
                hold.sent(None)
                out = self.emit(tau)
            else:
                out = self.emit(hold.torque(q_use, v, self.f_hold, self.tau_prev))
                hold.sent(out)
        except Exception:  # even the hold must not raise
            out = self.emit(self.tau_prev if self.tau_prev is not None else np.zeros(len(self.out)))
            hold.sent(None)
        info: dict[str, Any] = dict.fromkeys(INFO_KEYS, NAN)
        info.update(
            phase=phase,
            qp_status="",
            relaxed=False,
            active_limits=dict.fromkeys(ACTIVE_LIMITS, NAN),
            tip=[NAN, NAN, NAN],
            force_bias=force_bias,
            braking=hold.braking,
            reason=str(reason),
            f_hold=self.f_hold,
            iterations=0,
            tick_us=(time.perf_counter() - t_start) * 1e6,
            surface_height=surface[0],
            surface_slope=surface[1],
        )
        return ControlOutput(out, status, info, None, flags)
