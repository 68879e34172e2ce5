"""The admittance controller's last word on the joint command: the hard clip and the safe retreat.

**Joint clip** (:class:`JointClip`), applied to every command, last: with the previous
command first |q̇ − q̇_prev| ≤ ``JOINT_ACCEL_LIMIT``·dt; then, always winning, |q̇| ≤ v̄ (the
limits table's joint speeds) and, when q is known, q⁻ ≤ q + q̇ dt ≤ q⁺ (q̇ = 0 always allowed).

**Safe retreat** (:func:`retreat_speed`, :class:`Retreat`): a tick that cannot be trusted
commands no motion except a retreat along n̂ at v_n ≥ 0 (m/s):

* a distrusted force sensor (the tip's ``height`` given): up to ``PRE_MIN_HEIGHT`` at the lift
  speed, the last ``LIFT_BAND_M`` by the bounded P-law, whatever the force says;
* while the pen still presses (f_hold > 0, the force reference when the tick failed) the hold
  force ramps to zero at the phase machine's ``force_rate``, f_hold ← max(0, f_hold − ḟ dt),
  and the tip follows by the admittance law towards that ramp (retreat only); with no usable
  force reading it unloads open loop at ``force_rate / unload_stiffness``;
* a reading above the ``loss_threshold`` with nothing to unload: the admittance law on the
  excess, K_a (f − f_loss), bounded by the normal speed bound.

The joint velocity of the retreat is the damped least-squares solution
q̇ = Jᵀ (J Jᵀ + λ I)⁻¹ (v_n n̂, 0) of the tip Jacobian J (λ = ``SAFE_JACOBIAN_DAMPING``, m²),
then the joint clip without the rate limit.
"""

from __future__ import annotations

import math
import time

import numpy as np

from kdtransfer.control.admittance.info import blank_info
from kdtransfer.control.admittance.law import AdmittanceGains, normal_velocity
from kdtransfer.control.admittance.limits import JOINT_ACCEL_LIMIT, PRE_MIN_HEIGHT
from kdtransfer.control.admittance.tip_motion import LIFT_BAND_M
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase, ControlFlag, ControllerStatus, ControlOutput
from kdtransfer.robot.limits import JointLimits
from kdtransfer.robot.model import RobotModel

SAFE_JACOBIAN_DAMPING = 1e-6  # λ of the damped least squares of the retreat, m²


class JointClip:
    """The joint clip of the module docstring for ``limits`` at period ``dt`` (s). Plain
    Python floats: cheaper than NumPy calls at size 6."""

    def __init__(self, limits: JointLimits, dt: float) -> None:
        self.dt = dt
        self.v_max = limits.velocity.tolist()
        self.q_lo = limits.position_lower.tolist()
        self.q_hi = limits.position_upper.tolist()

    def __call__(
        self, qdot: FloatArray, q: FloatArray | None, prev: FloatArray | None = None
    ) -> FloatArray:
        """``qdot`` (rad/s) rate-limited against ``prev`` (if given), then clipped to the
        speed limits and, with ``q`` (rad), to the position limits one period ahead."""
        out = qdot.tolist()
        vmax = self.v_max
        if prev is not None:
            step = JOINT_ACCEL_LIMIT * self.dt
            for i, p in enumerate(prev.tolist()):
                out[i] = min(p + step, max(p - step, out[i]))
        if q is None:
            for i, x in enumerate(out):
                out[i] = min(vmax[i], max(-vmax[i], x))
            return np.array(out)
        inv = 1.0 / self.dt
        for i, (x, qi) in enumerate(zip(out, q.tolist(), strict=True)):
            lo = max(-vmax[i], min(0.0, (self.q_lo[i] - qi) * inv))
            hi = min(vmax[i], max(0.0, (self.q_hi[i] - qi) * inv))
            out[i] = min(hi, max(lo, x))
        return np.array(out)


def retreat_speed(
    f_hold: float,
    f_meas: float | None,
    height: float | None,
    g: AdmittanceGains,
    s: PhaseSettings,
    dt: float,
) -> tuple[float, float]:
    """(v_n m/s, the next f_hold N) of the safe retreat (module docstring): ``f_hold`` the
    force still being unloaded (N), ``f_meas`` the usable tared reading (N) or None,
    ``height`` the tip height (m) when the force sensor is distrusted, else None."""
    unloading = f_hold > 0.0
    f_hold = max(0.0, f_hold - s.force_rate * dt)
    v_n = 0.0
    if height is not None:  # up to the pre-contact height, whatever the force says
        dz = PRE_MIN_HEIGHT - height
        v_n = g.lift_speed if dz > LIFT_BAND_M else max(0.0, min(g.lift_speed, g.k_lift * dz))
    elif unloading and f_meas is not None:  # admittance to the falling hold force
        v_n = max(0.0, normal_velocity(f_hold, f_meas, g, -s.force_rate))
    elif unloading:  # no usable force reading: unload open loop at the force rate
        v_n = min(g.max_normal_speed, s.force_rate / g.unload_stiffness)
    elif f_meas is not None and f_meas > s.loss_threshold:  # still pressed
        v_n = min(g.max_normal_speed, g.admittance * (f_meas - s.loss_threshold))
    return v_n, f_hold


class Retreat:
    """The retreat's joint velocity (module docstring) for ``robot`` along the unit outward
    normal ``normal`` (world)."""

    def __init__(self, robot: RobotModel, normal: FloatArray, clip: JointClip) -> None:
        self.robot = robot
        self.normal = np.array(normal, dtype=float)
        self.clip = clip
        self._step6 = np.zeros(6)

    def joint_velocity(self, q: FloatArray, v_n: float) -> FloatArray | None:
        """Clipped q̇ (rad/s) moving the tip at ``v_n`` (m/s) along n̂ from q (rad), or None
        when the damped least squares gives a non-finite result."""
        jac = self.robot.tip_jacobian(q)
        self._step6[:3] = self.normal * v_n
        jjt = jac @ jac.T
        jjt.flat[::7] += SAFE_JACOBIAN_DAMPING
        qdot = jac.T @ np.linalg.solve(jjt, self._step6)
        if not math.isfinite(float(qdot @ qdot)):
            return None
        return self.clip(qdot, q)


class SafeOutput:
    """The safe output of the module docstring: owns ``f_hold`` (N), the force still being
    unloaded (the controller sets it to its force reference after every valid tick).

    Args:
        retreat: the retreat's joint velocity.
        gains: the controller's gains; ``settings``: its phase settings; ``dt``: period, s.
        f_max: the controller's force ceiling (N, for ``info``); ``solver``: its IK backend.
    """

    def __init__(
        self,
        retreat: Retreat,
        gains: AdmittanceGains,
        settings: PhaseSettings,
        dt: float,
        f_max: float,
        solver: str,
    ) -> None:
        self.retreat = retreat
        self.gains, self.settings, self.dt = gains, settings, dt
        self.f_max, self.solver = f_max, solver
        self.f_hold = 0.0

    def output(
        self,
        status: ControllerStatus,
        q: FloatArray | None,
        f_meas: float | None,
        reason: str,
        flags: ControlFlag,
        height: float | None,
        phase: ContactPhase,
        f_bias: float,
    ) -> ControlOutput:
        """The hold tick: the retreat for the usable ``q`` (rad) and tared ``f_meas`` (N) —
        or, with ``height`` (m), the open-loop retreat of a distrusted sensor — with the
        ``info`` of a hold (``reason``, ``phase``, ``f_bias`` N). Never raises."""
        t_start = time.perf_counter()
        nv = self.retreat.robot.nv
        out = np.zeros(nv)
        v_n = 0.0
        try:
            v_n, self.f_hold = retreat_speed(
                self.f_hold, f_meas, height, self.gains, self.settings, self.dt
            )
            if q is not None and v_n > 0.0:
                qdot = self.retreat.joint_velocity(q, v_n)
                if qdot is not None:
                    out = qdot
        except Exception:  # even the safe output must not raise
            out = np.zeros(nv)
        if not math.isfinite(float(out @ out)):
            out = np.zeros(nv)
        info = blank_info(self.solver)
        info.update(
            phase=phase,
            reason=reason,
            f_max=self.f_max,
            f_bias=f_bias,
            f_hold=self.f_hold,
            v_normal=v_n,
            tick_us=(time.perf_counter() - t_start) * 1e6,
            flags=flags,
        )
        return ControlOutput(np.zeros(nv), status, info, out, flags)
