"""Joint position and velocity limits as joint-acceleration bounds that stay feasible in
discrete time (after del Prete, "Joint position and velocity bounds in discrete-time
acceleration/torque control of robot manipulators", RA-L 2018; our own formulation).

With step dt, position limits [q⁻, q⁺] shrunk by ``margin``, speed limit v̄ (the arm's limit
times ``SPEED_MARGIN``: headroom for what the model does not know — contact forces, actuator
dynamics — so the measured speed stays within the true limit) and a braking acceleration ā
(rad/s²) the bounds on q̈ are the intersection of

* velocity:   q̈⁻_v ≤ q̈ ≤ q̈⁺_v, the rate-aware speed bound (:mod:`.speed_bound`)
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

The velocity bound is the rate-aware speed bound of :mod:`.speed_bound`: q̈ is bounded so that
the velocity can still be held at v̄ given how fast the torque-rate box lets q̈ be taken back.
It also caps the other q̈ limits of a task set (:meth:`JointLimit.within_speed_band`), and the
relaxed problem keeps it hard while it softens the position and user bounds
(:mod:`kdtransfer.control.hybrid.solvers.soft_limits`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from kdtransfer.control.contracts.limit import Limit
from kdtransfer.control.hybrid.limits.speed_bound import inverse_reversal_rate, speed_bounds, within
from kdtransfer.control.shared.limit_margins import POSITION_MARGIN_RAD
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.robot.limits import JointLimits

BRAKING_ACCELERATION_RAD_S2 = 8.0  # ā: our choice, well inside what the Gen2's torques give
SPEED_MARGIN = 0.93  # v̄ = SPEED_MARGIN × the joint speed limit
RETURN_SPEED_FRACTION = 0.1  # v_ret / v̄: back into the range from outside it


if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


class JointLimit(Limit):
    """Bounds on the q̈ part of the QP box (the position part soft in the relaxed problem, the
    speed band, :meth:`numeric_speed_bounds`, kept hard there while the torque box can hold it).

    ``rate_aware`` False: the one-tick speed bound (no torque-rate box to respect)."""

    block = "qdd"

    def __init__(
        self,
        limits: JointLimits,
        dt: float,
        braking: float = BRAKING_ACCELERATION_RAD_S2,
        margin: float = POSITION_MARGIN_RAD,
        rate_aware: bool = True,
    ) -> None:
        nv = len(limits.velocity)
        spec = {"q_lo": nv, "q_hi": nv, "v_max": nv, "braking": 1, "dt": 1, "inv_tau_step": nv}
        super().__init__(spec)
        self.nv = nv
        self.set("q_lo", limits.position_lower + margin)
        self.set("q_hi", limits.position_upper - margin)
        self.set("v_max", limits.velocity * SPEED_MARGIN)
        self.set("braking", braking)
        self.set("dt", dt)
        # 1/(ρ dt), 1/(N·m): the inverse torque-rate step (0: no rate box, the one-tick bound)
        self.set("inv_tau_step", 1.0 / (limits.torque_rate * dt) if rate_aware else np.zeros(nv))
        self._numeric: ca.Function | None = None
        self._numeric_speed: ca.Function | None = None

    def bounds(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return self.expressions(s.q, s.v, p, inverse_reversal_rate(s.M, p["inv_tau_step"]))

    @staticmethod
    def speed_band(s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """(q̈⁻_v, q̈⁺_v), rad/s²: the rate-aware speed band at the tick's state."""
        return speed_bounds(s.v, p["v_max"], p["dt"], inverse_reversal_rate(s.M, p["inv_tau_step"]))

    @classmethod
    def within_speed_band(
        cls, s: TickSymbols, p: Mapping[str, ca.SX], lo: ca.SX, hi: ca.SX
    ) -> tuple[ca.SX, ca.SX]:
        """The intersected q̈ bounds (lo, hi) of a task set with limits of its own, moved into
        the speed band (:func:`.speed_bound.within`): no other limit can push a joint past
        its speed limit, as the kernel's "ub wins" rule would let a user's upper bound below
        the band do."""
        return within(lo, hi, *cls.speed_band(s, p))

    @staticmethod
    def expressions(
        q: ca.SX, v: ca.SX, p: Mapping[str, ca.SX], inv_delta: ca.SX | None = None
    ) -> tuple[ca.SX, ca.SX]:
        """(lower, upper) joint-acceleration bounds, rad/s², with the speed bound for the
        inverse reversal rate ``inv_delta`` (:func:`.speed_bound.inverse_reversal_rate`;
        None: the one-tick speed bound)."""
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
        speed_lo, speed_hi = speed_bounds(v, vm, dt, inv_delta)
        hi = ca.fmin(
            ca.fmin(speed_hi, pos_hi),
            (ca.sqrt(two_a * ca.fmax(room_hi, 0.0)) - v) * inv_dt,
        )
        lo = ca.fmax(
            ca.fmax(speed_lo, pos_lo),
            (-ca.sqrt(two_a * ca.fmax(room_lo, 0.0)) - v) * inv_dt,
        )
        return ca.fmin(lo, hi), hi

    def _symbols(self) -> tuple[ca.SX, ca.SX, ca.SX, dict[str, ca.SX]]:
        qs, vs, ms = (
            ca.SX.sym("q", self.nv),
            ca.SX.sym("v", self.nv),
            ca.SX.sym("M", self.nv, self.nv),
        )
        return qs, vs, ms, {k: ca.SX.sym(k, int(np.size(val))) for k, val in self.values.items()}

    def numeric_bounds(
        self, q: FloatArray, v: FloatArray, M: FloatArray | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """The bounds for one state, evaluated numerically (tests and diagnostics). With the
        joint-space inertia ``M`` (kg·m², symmetric) the kernel's rate-aware bounds; without
        it the one-tick speed bound (what the safe hold checks its law against)."""
        if self._numeric is None:
            qs, vs, ms, syms = self._symbols()
            lo, hi = self.expressions(qs, vs, syms, inverse_reversal_rate(ms, syms["inv_tau_step"]))
            lo1, hi1 = self.expressions(qs, vs, syms)
            self._numeric = ca.Function(
                "joint_bounds", [qs, vs, ms, *syms.values()], [lo, hi, lo1, hi1]
            )
        rate_aware = M is not None
        m = np.asarray(M, float) if rate_aware else np.eye(self.nv)
        out = self._numeric(np.asarray(q, float), np.asarray(v, float), m, *self.values.values())
        lo_dm, hi_dm = (out[0], out[1]) if rate_aware else (out[2], out[3])
        return np.asarray(lo_dm).ravel(), np.asarray(hi_dm).ravel()

    def numeric_speed_bounds(self, v: FloatArray, M: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(q̈⁻_v, q̈⁺_v), rad/s²: the rate-aware speed band alone for the velocity ``v``
        (rad/s) and the inertia ``M`` (kg·m², symmetric), the part of the bounds the relaxed
        problem keeps hard."""
        if self._numeric_speed is None:
            _, vs, ms, syms = self._symbols()
            inv_delta = inverse_reversal_rate(ms, syms["inv_tau_step"])
            lo, hi = speed_bounds(vs, syms["v_max"], syms["dt"], inv_delta)
            self._numeric_speed = ca.Function(
                "joint_speed_bounds",
                [vs, ms, syms["v_max"], syms["dt"], syms["inv_tau_step"]],
                [lo, hi],
            )
        val = self.values
        lo_dm, hi_dm = self._numeric_speed(v, M, val["v_max"], val["dt"], val["inv_tau_step"])
        return np.asarray(lo_dm).ravel(), np.asarray(hi_dm).ravel()
