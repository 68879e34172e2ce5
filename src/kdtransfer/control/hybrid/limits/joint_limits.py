"""Joint position and velocity limits as joint-acceleration bounds that stay feasible in
discrete time (after del Prete, "Joint position and velocity bounds in discrete-time
acceleration/torque control of robot manipulators", RA-L 2018; our own formulation).

With step dt, position limits [q⁻, q⁺] shrunk by ``margin``, speed limit v̄ (the arm's limit
times ``SPEED_MARGIN``: headroom for what the model does not know — contact forces, actuator
dynamics — so the measured speed stays within the true limit) and a braking acceleration ā
(rad/s²) the bounds on q̈ are the intersection of

* velocity:   (−v̄ − v)/dt ≤ q̈ ≤ (v̄ − v)/dt
* position:   2 (q⁻ − q − v dt)/dt² ≤ q̈ ≤ 2 (q⁺ − q − v dt)/dt²
* viability:  the next velocity must still allow stopping before the limit with ā:
              v + q̈ dt ≤ √(2 ā max(q⁺ − q − v dt, 0))  (and symmetrically at q⁻)

Outside the shrunk range (q itself past q⁺, e.g. a start on the joint's stop, inside
``margin``) the position bound would ask for the whole distance back within one tick,
2 |q⁺ − q_next| / dt² — a jerk of thousands of rad/s² that a torque-rate box cannot follow and
that drives the coupled joints past their speed limits. There it asks instead for a return at
the speed v_ret = ``RETURN_SPEED_FRACTION`` v̄,

    q̈ ≤ max(2 (q⁺ − q − v dt)/dt², (−v_ret − v)/dt)   (q > q⁺; symmetrically at q⁻)

which never lets the joint move further out. Inside the range (q ≤ q⁺ while q + v dt > q⁺)
the one-tick stop of the position bound stays: it is what keeps the joint inside. If the
bounds still cross (lower bound above the upper one), the upper bound wins, which is the
braking direction for an arm past its upper limit and is always a valid value.
The bounds are CasADi expressions, compiled into the controller's tick kernel.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from kdtransfer.control.contracts.limit import Limit
from kdtransfer.control.shared.limit_margins import POSITION_MARGIN_RAD
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.robot.limits import JointLimits

BRAKING_ACCELERATION_RAD_S2 = 8.0  # ā: our choice, well inside what the Gen2's torques give
SPEED_MARGIN = 0.97  # v̄ = SPEED_MARGIN × the joint speed limit
RETURN_SPEED_FRACTION = 0.1  # v_ret / v̄: back into the range from outside it


if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


class JointLimit(Limit):
    """Bounds on the q̈ part of the QP box (soft in the relaxed problem)."""

    block = "qdd"

    def __init__(
        self,
        limits: JointLimits,
        dt: float,
        braking: float = BRAKING_ACCELERATION_RAD_S2,
        margin: float = POSITION_MARGIN_RAD,
    ) -> None:
        nv = len(limits.velocity)
        super().__init__({"q_lo": nv, "q_hi": nv, "v_max": nv, "braking": 1, "dt": 1})
        self.nv = nv
        self.set("q_lo", limits.position_lower + margin)
        self.set("q_hi", limits.position_upper - margin)
        self.set("v_max", limits.velocity * SPEED_MARGIN)
        self.set("braking", braking)
        self.set("dt", dt)
        self._numeric: ca.Function | None = None

    def bounds(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return self.expressions(s.q, s.v, p)

    @staticmethod
    def expressions(q: ca.SX, v: ca.SX, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """(lower, upper) joint-acceleration bounds, rad/s²."""
        dt, vm, two_a = p["dt"], p["v_max"], 2.0 * p["braking"]
        inv_dt = 1.0 / dt
        q_next = q + v * dt
        room_hi = p["q_hi"] - q_next
        room_lo = q_next - p["q_lo"]
        v_ret = RETURN_SPEED_FRACTION * vm
        pos_hi = 2.0 * inv_dt * inv_dt * room_hi
        pos_hi = ca.if_else(q > p["q_hi"], ca.fmax(pos_hi, (-v_ret - v) * inv_dt), pos_hi)
        pos_lo = -2.0 * inv_dt * inv_dt * room_lo
        pos_lo = ca.if_else(q < p["q_lo"], ca.fmin(pos_lo, (v_ret - v) * inv_dt), pos_lo)
        hi = ca.fmin(
            ca.fmin((vm - v) * inv_dt, pos_hi),
            (ca.sqrt(two_a * ca.fmax(room_hi, 0.0)) - v) * inv_dt,
        )
        lo = ca.fmax(
            ca.fmax((-vm - v) * inv_dt, pos_lo),
            (-ca.sqrt(two_a * ca.fmax(room_lo, 0.0)) - v) * inv_dt,
        )
        return ca.fmin(lo, hi), hi

    def numeric_bounds(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The bounds for one state, evaluated numerically (tests and diagnostics)."""
        if self._numeric is None:
            qs, vs = ca.SX.sym("q", self.nv), ca.SX.sym("v", self.nv)
            syms = {k: ca.SX.sym(k, int(np.size(val))) for k, val in self.values.items()}
            lo, hi = self.expressions(qs, vs, syms)
            self._numeric = ca.Function("joint_bounds", [qs, vs, *syms.values()], [lo, hi])
        args = [np.asarray(q, float), np.asarray(v, float), *self.values.values()]
        lo_dm, hi_dm = self._numeric(*args)
        return np.asarray(lo_dm).ravel(), np.asarray(hi_dm).ravel()
