"""The hybrid controller's safe hold: a QP-free torque that never presses harder than the fault.

The hold law (q, v measured; f_hold ≥ 0 the pressing force the hold keeps, ramped down by the
caller; n̂ the surface's outward normal)

    τ_hold = g(q) − D v_s − J_nᵀ (f_hold + Λ_n (k_n J_n v_s − J_n M⁻¹ D v_s))

with v_s = clip(v, ±v_max) (an absurd reading cannot command much torque), D per joint at most
``DAMPING_STEP_MAX`` M_ii / dt (a damping whose step D dt / M_ii nears 2 makes a zero-order-hold
loop oscillate: at 100 Hz the wrist joints' inertia is that small), J_n = n̂ᵀ J_lin the
normal row of the tip Jacobian, Λ_n = (J_n M⁻¹ J_nᵀ)⁻¹ the tip's effective mass along n̂ (kg)
and k_n the normal damping rate (1/s). It is joint damping D v_s with its normal part
J_nᵀ Λ_n J_n M⁻¹ D v_s — the force the damping of a sliding arm puts on the surface — replaced by
tip damping Λ_n k_n v_n along the normal: on a rigid contact the arm presses with
f_hold + Λ_n k_n v_n (less while it sinks into the surface), not f_hold plus whatever the
braking of the slide projects onto the normal. The velocity terms are clipped to ±D v_max per
joint, the bound of plain saturated joint damping. Without v the law is g(q) − J_nᵀ f_hold.

Bumpless transfer: on the first held tick the difference Δ = τ_prev − τ_hold between the last
output and the law is kept, and the output is τ_hold + β Δ with β falling linearly from 1 to 0
over ``fade`` seconds. Switching at once (τ_prev → τ_hold in one tick) drops the tangential
drive that balanced friction: on a compliant surface the normal force dips, the pen sinks and
the force then overshoots the value at the fault
(``tests/reliability/test_closed_loop_faults.py`` checks that the hold never presses harder).
The price: the last output's drive goes on, fading, for ``fade`` seconds (the arm brakes a
little later).

Braking with authority: when a joint is faster than its speed limit v̄, or when the law above
would accelerate a joint past its discrete-time joint-limit bounds q̈⁻(q, v) ≤ q̈ ≤ q̈⁺(q, v)
(:mod:`~kdtransfer.control.hybrid.limits.joint_limits`, evaluated with the free-space model
q̈ = M⁻¹ (τ − h)), the hold brakes instead, along −v:

    τ_brake(α) = h(q, v) − J_nᵀ f_hold − α M(q) v,   α* = the largest α ≤ 1/T_b, T_b = 2 dt,
                 with τ⁻ ≤ τ_brake(α) ≤ τ⁺ (the torque and torque-rate box of this tick)

i.e. q̈ = −α v in free space: every joint decelerates in proportion, so braking one joint never
speeds up another through the inertia coupling (clipping the torque of a one-tick stop per joint
would), and α* is the fastest proportional stop the boxes allow. The box is linear in α per
joint, so α* is the minimum over joints of their upper ends (an interval intersection; if the
boxes exclude every α ≥ 0, α* = 0 and the controller's final clip takes the nearest torque).
No fade. It brakes once the condition has held on ``BRAKE_AFTER_TICKS`` consecutive held ticks
(a single absurd velocity sample does not command the full torque box). Worst-case stopping
time from a joint speed v₀ (per joint, with a_min = (τ̄ − |h|) / M_ii the least braking
acceleration the box leaves, Δτ₀ the torque swing from the last command to the braking torque):

    t_stop ≤ Δτ₀ / ρ + |v₀| / a_min          (s; Δτ₀ ≤ 2 τ̄)

Once every joint is within its limit and the law's q̈ within the bounds, the law above resumes.

A hold is *entered* when the last torque sent is not the one this object computed last (a
valid tick, a reset, a tick with q unknown came in between): detected by comparing ``tau_prev``
with the remembered output, so the controller needs no extra bookkeeping.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.robot.model import RobotModel

if TYPE_CHECKING:
    from collections.abc import Callable

HOLD_FADE_S = 0.05  # s, bumpless transfer from the last torque to the hold law
BRAKE_TICKS = 2.0  # T_b / dt of the braking law
DAMPING_STEP_MAX = 0.5  # D dt / M_ii: joint damping that a zero-order hold keeps stable
BRAKE_AFTER_TICKS = 2  # consecutive held ticks with the braking condition before it brakes
_MIN_INV_MASS = 1e-9  # 1/kg: J_n M⁻¹ J_nᵀ below this, the tip cannot move along n̂


class SafeHold:
    """Hold-law torques with a bumpless fade from the last output (see the module docstring).

    Args:
        robot: the arm (Pinocchio model and data; the data is overwritten).
        normal: the surface's outward unit normal n̂, world frame.
        damping: D, joint damping, N·m·s/rad (scalar or per joint).
        normal_rate: k_n, tip damping along n̂, 1/s.
        v_max: per-joint velocity saturation of the damping, rad/s.
        dt: control period, s.
        fade: bumpless-transfer time, s (0: switch at once).
        speed_limit: v̄, per-joint speed limit, rad/s (default: ``v_max``).
        joint_bounds: (q, v) → (q̈⁻, q̈⁺), the joint-limit acceleration bounds (rad/s²);
            None: only the speed limit triggers braking.
        torque_box: τ_prev → (τ⁻, τ⁺), this tick's torque and torque-rate box (N·m);
            None: unbounded (the caller clips).
    """

    def __init__(
        self,
        robot: RobotModel,
        normal: FloatArray,
        damping: float | FloatArray,
        normal_rate: float,
        v_max: FloatArray,
        dt: float,
        fade: float = HOLD_FADE_S,
        speed_limit: FloatArray | None = None,
        joint_bounds: Callable[[FloatArray, FloatArray], tuple[FloatArray, FloatArray]]
        | None = None,
        torque_box: Callable[[FloatArray | None], tuple[FloatArray, FloatArray]] | None = None,
    ) -> None:
        self.robot = robot
        self.normal = np.asarray(normal, dtype=float)
        self.damping = np.broadcast_to(np.asarray(damping, dtype=float), (robot.nv,)).copy()
        self.normal_rate = float(normal_rate)
        self.v_max = np.asarray(v_max, dtype=float)
        self.tau_damp_max = self.damping * self.v_max
        self.dt = float(dt)
        self.fade_ticks = max(fade / dt, 1.0)
        self.speed_limit = self.v_max if speed_limit is None else np.asarray(speed_limit, float)
        self.joint_bounds = joint_bounds
        self.torque_box = torque_box
        self.brake_time = BRAKE_TICKS * dt
        self.braking = False  # the last torque() call braked
        self._over_ticks = 0  # consecutive held ticks with the braking condition
        self._sent: FloatArray | None = None  # the last torque this hold produced
        self._offset = np.zeros(robot.nv)
        self._k = 0  # held ticks since entry

    def law(self, q: FloatArray, v: FloatArray | None, f_hold: float) -> FloatArray:
        """τ_hold, N·m (before the fade and the controller's torque/rate clip)."""
        model, data = self.robot.model, self.robot.data
        tau = np.array(pin.computeGeneralizedGravity(model, data, q))
        jac = pin.computeFrameJacobian(
            model, data, q, self.robot.tip_frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        j_n = self.normal @ jac[:3]
        f_n = f_hold
        if v is not None:
            v_s = np.clip(v, -self.v_max, self.v_max)
            m = pin.crba(model, data, q)
            m = np.triu(m) + np.triu(m, 1).T
            # sampled-data stability: damping D_i dt / M_ii ≤ DAMPING_STEP_MAX per joint
            damping = np.minimum(self.damping, DAMPING_STEP_MAX * np.diag(m) / self.dt)
            tau_damp = -damping * v_s
            minv_jn = np.linalg.solve(m, j_n)  # M⁻¹ J_nᵀ
            inv_mass = float(j_n @ minv_jn)
            if inv_mass > _MIN_INV_MASS:
                lam = 1.0 / inv_mass
                # replace the damping's normal force by damping of the tip's normal speed
                f_damp = lam * (self.normal_rate * float(j_n @ v_s) + float(minv_jn @ tau_damp))
                tau_damp -= j_n * f_damp
            np.clip(tau_damp, -self.tau_damp_max, self.tau_damp_max, out=tau_damp)
            tau += tau_damp
        tau -= j_n * f_n
        return tau

    def brake(
        self,
        q: FloatArray,
        v: FloatArray,
        tau_law: FloatArray,
        f_hold: float,
        tau_prev: FloatArray | None = None,
    ) -> FloatArray | None:
        """τ_brake (module docstring) if braking is needed for ``tau_law``, else None."""
        model, data = self.robot.model, self.robot.data
        over = bool(np.any(np.abs(v) > self.speed_limit))
        if self.joint_bounds is not None and not over:
            lo, hi = self.joint_bounds(q, v)
            qdd = pin.aba(model, data, q, v, tau_law)
            over = bool(np.any(qdd < lo - 1e-9) or np.any(qdd > hi + 1e-9))
        self._over_ticks = self._over_ticks + 1 if over else 0
        if self._over_ticks < BRAKE_AFTER_TICKS:
            return None
        base = np.array(pin.rnea(model, data, q, v, np.zeros_like(v)))  # h(q, v)
        if f_hold > 0.0:
            jac = pin.computeFrameJacobian(
                model, data, q, self.robot.tip_frame_id, pin.LOCAL_WORLD_ALIGNED
            )
            base -= (self.normal @ jac[:3]) * f_hold
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        c = m @ v  # τ_brake(α) = base − α c
        alpha = 1.0 / self.brake_time
        if self.torque_box is not None:
            lo_t, hi_t = self.torque_box(tau_prev)
            alpha = proportional_brake(base, c, lo_t, hi_t, alpha)
        return base - alpha * c

    def torque(
        self, q: FloatArray, v: FloatArray | None, f_hold: float, tau_prev: FloatArray | None
    ) -> FloatArray:
        """The hold's torque this tick: τ_brake when braking is needed, else τ_hold + β Δ
        (module docstring), N·m."""
        tau = self.law(q, v, f_hold)
        if self._sent is None or tau_prev is None or not np.array_equal(tau_prev, self._sent):
            self._over_ticks = 0  # a new hold entry
        braked = self.brake(q, v, tau, f_hold, tau_prev) if v is not None else None
        self.braking = braked is not None
        if braked is not None:
            self._k = int(self.fade_ticks)  # a brake ends any fade
            return braked
        entering = (
            self._sent is None or tau_prev is None or not np.array_equal(tau_prev, self._sent)
        )
        if entering:
            self._k = 0
            if tau_prev is None:
                self._offset[:] = 0.0
            else:
                np.subtract(tau_prev, tau, out=self._offset)
        self._k += 1
        beta = max(0.0, 1.0 - self._k / self.fade_ticks)
        if beta > 0.0:
            tau += beta * self._offset
        return tau

    def sent(self, tau: FloatArray | None) -> None:
        """Remember the torque actually output (after the clip), or None when the output was
        not this hold's (the next hold tick then starts a new fade)."""
        self._sent = None if tau is None else tau.copy()


def proportional_brake(
    base: FloatArray, c: FloatArray, lo: FloatArray, hi: FloatArray, alpha_max: float
) -> float:
    """The largest α in [0, alpha_max] with lo ≤ base − α c ≤ hi (per component); 0 when no
    α ≥ 0 fits (the module docstring's α*)."""
    upper = alpha_max
    lower = 0.0
    for b_i, c_i, l_i, h_i in zip(base.tolist(), c.tolist(), lo.tolist(), hi.tolist(), strict=True):
        if c_i > 1e-12:
            upper = min(upper, (b_i - l_i) / c_i)
            lower = max(lower, (b_i - h_i) / c_i)
        elif c_i < -1e-12:
            upper = min(upper, (b_i - h_i) / c_i)
            lower = max(lower, (b_i - l_i) / c_i)
    if upper < lower:  # no α satisfies every joint's box: the least distorted stop is α = 0
        return max(0.0, min(upper, alpha_max)) if upper >= 0.0 else 0.0
    return max(upper, 0.0)
