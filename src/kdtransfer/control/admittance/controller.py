"""Velocity-level admittance controller: mink differential IK in the plane, admittance along n̂.

For arms driven through joint-velocity commands (the real Gen2's 100 Hz interface). Each tick:

1. the state and setpoint pass the same
   :class:`~kdtransfer.control.shared.input_checks.InputChecker` as the
   torque controller; the requested force is capped at f_max = (1 − ``CAP_HEADROOM``)·cap
   and the force reading tared (:mod:`~kdtransfer.control.admittance.monitor`);
2. the *stage*: before a stroke's first contact, a pen off the told normal or a tip away from
   the first setpoint is first re-posed (``"pre_contact"``, see
   :mod:`~kdtransfer.control.admittance.limits`), then ``"approach"`` (``"timeout"`` after
   ``approach_timeout``); from contact on
   the
   :class:`~kdtransfer.control.shared.phases.ContactPhaseMachine` decides (``"contact"``, ``"lift"``)
   and turns the desired and measured forces into a phase and a rate-limited force reference;
3. the tip velocity wanted in the surface frame is, in the plane,
   v_xy = sat(v_ref) + k_xy·sat(p_ref − p_xy) (errors and feed-forward saturated, the sum bounded
   by min(``max_plane_speed``, 0.2 m/s)) and, along the normal, by phase: APPROACH −v_approach
   (impact-limited); RAMP_UP / DRAW / RAMP_DOWN the admittance law of
   :mod:`~kdtransfer.control.admittance.law`; LIFT +v_lift up to the hover height, then
   k_lift (h_hover − h); in ``"pre_contact"`` a bounded P-law to the pre-contact pose. The
   whole tip velocity is bounded in norm (0.2 m/s) and rate (1 m/s²);
4. the target of mink's position FrameTask (see :mod:`~kdtransfer.control.admittance.ik`) is
   where the tip should be one period later, p + v dt; the orientation target is a
   rate-limited step towards the pen-perpendicular rotation (yaw kept at its first value);
5. one mink QP (with mink's ConfigurationLimit and VelocityLimit) gives q̇; it is rate-limited
   (|Δq̇| ≤ ``JOINT_ACCEL_LIMIT``·dt) and clipped last to |q̇| ≤ ``robot.limits.velocity`` and to
   q⁻ ≤ q + q̇ dt ≤ q⁺;
6. the flags of :class:`~kdtransfer.interface.messages.ControlFlag` are set as documented in
   :mod:`~kdtransfer.control.admittance.monitor`; ``info`` has its fixed keys
   (``INFO_KEYS`` there) on every tick.

**Solver.** ``solver="daqp"`` through qpsolvers (as mink intends): a dual active-set method,
exact on these dense 6-variable problems, with no tolerance to tune. Measured with
``python benchmarks/admittance_step.py`` (450 ticks of a 12 cm line, load average 4.8 on the
2 shared cores): the QP solve alone costs the same with daqp, ProxQP or quadprog (53.8, 53.7,
55.4 µs median: the qpsolvers call dominates), and the plain mink step (329 µs) is dominated by
building the problem. But ProxQP at its default tolerances is off by up to 0.65 rad/s on 200
random ticks with active velocity limits (3e-5 rad/s only with eps_abs = 1e-10, eps_rel = 0):
Δq = q̇·dt is of order 1e-3 rad, so its default absolute tolerance is loose here. quadprog
matches daqp to 1e-14 but needs a strictly positive-definite Hessian (here only the small
damping λ guarantees it). The step's cost against the plain mink step is in README's
benchmark table.

In contact, a measured force below the phase machine's contact threshold means the contact has
not built up (or has faded): the normal velocity is then at least the approach speed into the
surface. Contact loss is the phase machine's (``loss_time`` 3 ticks at 100 Hz), and the
reaction is its LIFT phase with status ``CONTACT_LOST``.

``step`` never raises. Invalid input, stale references, IK failures and an implausible force
sensor (then an open-loop retreat to ``PRE_MIN_HEIGHT``) give the *safe output*:
no motion except, while the pen still presses, a retreat along n̂ that unloads the contact with
the force reference ramped to zero at the phase machine's force rate (the admittance law
towards that ramp, retreat only; open loop at the rate over ``unload_stiffness`` when the
force reading is unusable); with no usable joint state the output is zero.
``ControlOutput.tau`` is always zeros.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from kdtransfer.control.admittance.ik import PenTipIK
from kdtransfer.control.admittance.law import AdmittanceGains, normal_velocity
from kdtransfer.control.admittance.limits import (
    JOINT_ACCEL_LIMIT,
    JOINT_SPEED_ACTIVE,
    PLANE_ERROR_LIMIT,
    PRE_CONTACT_GAIN,
    PRE_CONTACT_REACH,
    PRE_CONTACT_SPEED,
    PRE_DONE_DISTANCE,
    PRE_DONE_TILT,
    PRE_ENTRY_DISTANCE,
    PRE_ENTRY_TILT,
    PRE_MAX_HEIGHT,
    PRE_MIN_HEIGHT,
    PRE_TIMEOUT,
    TIP_ACCEL_LIMIT,
    TIP_SPEED_LIMIT,
    bound_velocity,
    impact_speed_limit,
    pen_tilt,
    rotation_step,
    saturate,
)
from kdtransfer.control.admittance.monitor import (
    CAP_HEADROOM,
    DEGRADED_TIME,
    FORCE_ERROR_ABS,
    FORCE_ERROR_REL,
    FROZEN_MIN_SPEED,
    FROZEN_TICKS,
    IMPLAUSIBLE_TICKS,
    LIMIT_ACTIVE_TIME,
    NEGATIVE_FORCE_TOL,
    PATH_ERROR_LIMIT,
    STALL_FRACTION,
    STALL_TICKS,
    TARE_MIN_HEIGHT,
    TARGET_DISTANCE_LIMIT,
    ForceTare,
    Timer,
    blank_info,
    depth_tolerance,
)
from kdtransfer.control.shared.contact_law_function import ContactLaws
from kdtransfer.control.shared.input_checks import MAX_MEASURED_FORCE, InputChecker
from kdtransfer.control.shared.limit_margins import check_force_cap
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.setpoint_clock import SetpointClock
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import (
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    ControlOutput,
    RobotState,
)
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel

SAFE_JACOBIAN_DAMPING = 1e-6  # λ of the damped least squares of the retreat, m²
LIFT_BAND_M = 0.002  # below hover − this, LIFT moves up at full lift speed
DEFAULT_APPROACH_TIMEOUT = 6.0  # s: from PRE_MAX_HEIGHT to max_search below at 1 cm/s


def default_phases(dt: float) -> PhaseSettings:
    """PhaseSettings with the contact debounce kept near 3 ms whatever the period."""
    return PhaseSettings(debounce=max(1, round(3e-3 / dt)), loss_time=max(0.015, 3.0 * dt))


class AdmittanceController:
    """Joint-velocity controller for a pen on a plane (see the module docstring).

    Args:
        robot: the Kinova Gen2 (``kd.robot.kinova_gen2()``; limits and the MJCF for mink).
        dt: control period, s, in [1e-3, 0.05] (1e-2: the Gen2's 100 Hz velocity interface).
        surface: the plane as the controller believes it (default: the scene's mat).
        force_cap: the most normal force ever requested, N, in [0.1, 50].
        gains: :class:`AdmittanceGains` (default ``AdmittanceGains.for_period(dt)``).
        phases: :class:`PhaseSettings` (default :func:`default_phases`).
        posture: posture-task reference, rad (default: the first valid state's q).
        solver: qpsolvers backend of the mink QP (default "daqp", see the module docstring).
        solver_options: keyword arguments for the backend (tolerances, iteration limits).
        stale_timeout: s without a new setpoint time before holding (``STALE_SETPOINT``).
        latch_timeout: s without a new setpoint time before ``FAULT_LATCHED`` (needs ``reset``).
    """

    command = "velocity"  # the simulator drives the arm through its velocity servo

    def __init__(
        self,
        robot: RobotModel,
        dt: float = 0.01,
        surface: SurfaceFrame | None = None,
        force_cap: float = 15.0,
        gains: AdmittanceGains | None = None,
        phases: PhaseSettings | None = None,
        posture: np.ndarray | None = None,
        solver: str = "daqp",
        solver_options: dict[str, Any] | None = None,
        stale_timeout: float = 0.05,
        latch_timeout: float = 0.25,
        approach_timeout: float = DEFAULT_APPROACH_TIMEOUT,
    ) -> None:
        if not isinstance(robot, RobotModel):
            raise ParameterError("robot must be a kdtransfer RobotModel (kd.robot.kinova_gen2())")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 1e-3 <= dt <= 0.05):
            raise ParameterError(f"dt must be in [1e-3, 0.05] s, got {dt}")
        if surface is not None and not isinstance(surface, SurfaceFrame):
            raise ParameterError("surface must be a SurfaceFrame or None")
        if gains is not None and not isinstance(gains, AdmittanceGains):
            raise ParameterError("gains must be an AdmittanceGains or None")
        if phases is not None and not isinstance(phases, PhaseSettings):
            raise ParameterError("phases must be a PhaseSettings or None")
        ok_timeout = isinstance(approach_timeout, (int, float)) and math.isfinite(approach_timeout)
        if not (ok_timeout and 0.1 <= approach_timeout <= 60.0):
            raise ParameterError(
                f"approach_timeout must be in [0.1, 60] s, got {approach_timeout!r}"
            )
        self.approach_timeout = float(approach_timeout)
        self.clock = SetpointClock(dt, stale_timeout, latch_timeout)
        self.robot = robot
        self.nv = nv = robot.nv
        self.dt = float(dt)
        self.surface = SurfaceFrame() if surface is None else surface
        self.force_cap = check_force_cap(force_cap)
        self.f_max = (1.0 - CAP_HEADROOM) * self.force_cap  # ceiling of the force reference
        self.gains = AdmittanceGains.for_period(self.dt) if gains is None else gains
        self.approach_speed = min(self.gains.approach_speed, impact_speed_limit(self.force_cap))
        self._plane_speed = min(self.gains.max_plane_speed, TIP_SPEED_LIMIT)
        self.stale_timeout = self.clock.stale_timeout
        self.latch_timeout = self.clock.latch_timeout
        self.checker = InputChecker(robot.limits)
        self.machine = ContactLaws(phases or default_phases(self.dt), self.dt, f_cap=self.force_cap)
        self.ik = PenTipIK(robot, self.gains, solver, solver_options, 1.0)
        self.tare = ForceTare()
        self._force_timer = Timer(self.dt)
        self._path_timer = Timer(self.dt)
        self._limit_timer = Timer(self.dt)
        self.solver = solver
        self._posture_given = posture is not None
        if posture is not None:
            post = np.asarray(posture, dtype=float)
            if post.shape != (nv,) or not np.all(np.isfinite(post)):
                raise ParameterError(f"posture must be a finite vector of shape ({nv},)")
            self.ik.set_posture(post)
        lim = robot.limits
        self._v_max_l = lim.velocity.tolist()
        self._v_max = lim.velocity.copy()
        self._q_lo_l = lim.position_lower.tolist()
        self._q_hi_l = lim.position_upper.tolist()
        self._rs = self.surface.rotation.copy()
        self._rt = np.ascontiguousarray(self._rs.T)
        self._origin = self.surface.origin.copy()
        self._normal = self.surface.normal.copy()
        self._step6 = np.zeros(6)
        self.reset()

    # ------------------------------------------------------------------ lifecycle
    def reset(self) -> None:
        """Back to the state right after construction (phases, faults, posture, yaw, tare,
        stages, latched sensor fault)."""
        self.machine.reset()
        self.clock.reset()
        self._posture_set = self._posture_given
        self._yaw_set = False
        self._last_state_t: float | None = None
        self._f_hold = 0.0
        self._f_ref_prev = 0.0
        self._goal_rot = np.eye(3)
        self._stage = "free"
        self._h_pre = PRE_MIN_HEIGHT
        self._approach_time = 0.0
        self._contacted = False
        self._pre_time = 0.0
        self._pre_incomplete = False
        self._implausible = False
        self._implausible_ticks = 0
        self._frozen_ticks = 0
        self._f_last = math.nan
        self._stall = (0, 0.0, math.nan)  # ticks, commanded descent (m), height at the start
        self._v_prev = np.zeros(3)
        self._qdot_prev = np.zeros(self.nv)
        self._omega = 0.0
        self._flags = ControlFlag.NONE
        self.tare.reset()
        for timer in (self._force_timer, self._path_timer, self._limit_timer):
            timer.t = 0.0

    @property
    def phase(self) -> ContactPhase:
        return self.machine.phase

    @property
    def latched(self) -> bool:
        """A latched fault (references stale for ``latch_timeout``): holds until ``reset()``."""
        return self.clock.latched

    # ------------------------------------------------------------------ the tick
    def step(self, state: Any, setpoint: Any) -> ControlOutput:
        """One control tick → joint velocities in ``qdot``. Never raises."""
        try:
            return self._step(state, setpoint)
        except Exception as exc:  # last line of defence: a bug must not reach the robot
            return self._safe(ControllerStatus.SAFE_HOLD, None, None, f"internal error: {exc!r}")

    def _step(self, state: Any, setpoint: Any) -> ControlOutput:
        t_start = time.perf_counter()
        self._flags = ControlFlag.NONE
        parsed = self.checker.state(state)
        if isinstance(parsed, str):
            return self._safe(ControllerStatus.INVALID_STATE, *self._usable(state, parsed), parsed)
        q, _v, f_raw, _tan = parsed
        st = _finite_or_none(getattr(state, "t", None))
        if st is not None and self._last_state_t is not None and st < self._last_state_t:
            return self._safe(ControllerStatus.INVALID_STATE, q, f_raw, "state time went back")
        self._last_state_t = st
        if not self._posture_set:
            self.ik.set_posture(q)
            self._posture_set = True
        if self.latched:
            return self._safe(ControllerStatus.FAULT_LATCHED, q, f_raw, "latched: call reset()")
        sp = self.checker.setpoint(setpoint)
        if isinstance(sp, str):
            return self._safe(ControllerStatus.INVALID_SETPOINT, q, f_raw, sp)
        p_ref, v_ref, a_ref, f_req = sp
        stale = self.clock.check(setpoint.t)
        if stale is not None:
            return self._safe(stale[0], q, f_raw, stale[1])
        flags = ControlFlag.NONE
        if f_req > self.f_max:
            flags |= ControlFlag.FORCE_CAPPED
        f_des = min(f_req, self.f_max)
        v_ref_x, v_ref_y = float(v_ref[0]), float(v_ref[1])
        if math.hypot(v_ref_x, v_ref_y) > TIP_SPEED_LIMIT or (
            math.hypot(float(a_ref[0]), float(a_ref[1])) > TIP_ACCEL_LIMIT
        ):
            flags |= ControlFlag.REFERENCE_INFEASIBLE
        v_ref_x, v_ref_y, _ = saturate(v_ref_x, v_ref_y, TIP_SPEED_LIMIT)

        # kinematics, stage, phase
        pos, xmat = self.ik.update(q)
        rot = xmat.reshape(3, 3)
        ps = self._rt @ (pos - self._origin)
        x, y, h = float(ps[0]), float(ps[1]), float(ps[2])
        if not self._yaw_set:
            self._goal_rot = self._pen_rotation(rot)
            self._yaw_set = True
        mach, g, dt = self.machine, self.gains, self.dt
        ex, ey = float(p_ref[0]) - x, float(p_ref[1]) - y
        dist = math.hypot(ex, ey)
        f_meas = f_raw - self.tare.bias
        tilt = pen_tilt(rot, self._normal)
        self._sensor_check(f_meas, x, y, h)
        if self._implausible:
            flags |= ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
            return self._safe(
                ControllerStatus.SAFE_HOLD, q, None, "force sensor implausible", flags, h
            )
        stage = self._stage_of(f_des, tilt, dist, h)
        if stage == "pre_contact":
            phase = mach.update(f_des, 0.0, h)  # no contact detection while re-posing
        elif stage == "timeout":
            phase = mach.phase
        else:
            if stage == "approach" and h > TARE_MIN_HEIGHT and not self._contacted:
                self.tare.sample(f_raw)
                f_meas = f_raw - self.tare.bias
            phase = mach.update(f_des, f_meas, h)
            if mach.in_contact:
                self._contacted = True
                stage = "contact"
            elif phase is ContactPhase.LIFT:
                stage = "lift"
            elif stage == "free":
                stage = "approach"
        if (dist > TARGET_DISTANCE_LIMIT and mach.in_contact) or dist > PRE_CONTACT_REACH:
            flags |= ControlFlag.REFERENCE_INFEASIBLE
        rate = mach.s.force_rate  # ḟ_ref, bounded: f_ref jumps when contact is found or lost
        f_rate = max(-rate, min(rate, (mach.f_ref - self._f_ref_prev) / dt))
        self._f_ref_prev = mach.f_ref

        # wanted tip velocity (surface frame), then its Cartesian bounds (world)
        limited = False
        if stage == "pre_contact":
            ez = self._h_pre - h
            vx, vy, vz = PRE_CONTACT_GAIN * ex, PRE_CONTACT_GAIN * ey, PRE_CONTACT_GAIN * ez
            n = math.sqrt(vx * vx + vy * vy + vz * vz)
            if n > PRE_CONTACT_SPEED:
                vx, vy, vz = (c * PRE_CONTACT_SPEED / n for c in (vx, vy, vz))
            v_n = vz
        else:
            sx, sy, limited = saturate(ex, ey, PLANE_ERROR_LIMIT)
            vx, vy = v_ref_x + g.k_xy * sx, v_ref_y + g.k_xy * sy
            vx, vy, lim2 = saturate(vx, vy, self._plane_speed)
            limited = limited or lim2
            if stage == "timeout":  # back up to the pre-contact height and wait there
                dz = self._h_pre - h
                v_n = max(-g.lift_speed, min(g.lift_speed, g.k_lift * dz))
            else:
                v_n = self._normal_speed(phase, f_meas, f_rate, h)
        v_s = np.array([vx, vy, v_n])
        v_w = self._rs @ v_s
        v_prev = self._v_prev
        if stage == "contact":  # the admittance law's normal speed is not rate limited
            v_prev = v_prev + self._normal * float((v_w - v_prev) @ self._normal)
        v_w, lim3 = bound_velocity(v_w, v_prev, dt)
        limited = limited or lim3
        self._v_prev = v_w
        vx, vy, v_n = (float(c) for c in self._rt @ v_w)
        self.ik.set_position(pos + v_w * dt)
        target, self._omega = rotation_step(rot, self._goal_rot, g.k_rot, dt, self._omega)
        self.ik.set_orientation(target)
        t_build = time.perf_counter()
        try:
            qdot = self.ik.solve(dt)
        except Exception as exc:  # mink.NoSolutionFound or a solver error
            return self._safe(ControllerStatus.SAFE_HOLD, q, f_meas, f"IK failed: {exc!r}", flags)
        t_solve = time.perf_counter()
        if not math.isfinite(float(qdot @ qdot)):
            return self._safe(ControllerStatus.SAFE_HOLD, q, f_meas, "IK returned non-finite q̇")
        out = self._clip(qdot, q, self._qdot_prev)  # rate limit, then the hard limits
        self._qdot_prev = out
        clipped = bool(np.any(out != qdot))
        at_limit = bool(np.any(np.abs(out) >= JOINT_SPEED_ACTIVE * self._v_max))
        self._f_hold = mach.f_ref if mach.in_contact else 0.0
        flags |= self._monitor(stage, phase, f_meas, dist, limited or clipped or at_limit)
        status = ControllerStatus.CONTACT_LOST if mach.lost else ControllerStatus.OK
        self._flags = flags
        t_end = time.perf_counter()
        info = blank_info(self.solver)
        info.update(
            phase=phase,
            stage=stage,
            reason="contact lost" if mach.lost else "",
            f_ref=mach.f_ref,
            f_max=self.f_max,
            f_bias=self.tare.bias,
            f_hold=self._f_hold,
            force_error=mach.f_ref - f_meas if mach.in_contact else 0.0,
            path_error=dist,
            v_normal=v_n,
            v_plane=(vx, vy),
            tip_speed=float(np.linalg.norm(v_w)),
            clipped=clipped,
            limited=limited,
            build_us=(t_build - t_start) * 1e6,
            solve_us=(t_solve - t_build) * 1e6,
            tick_us=(t_end - t_start) * 1e6,
            tip=ps.tolist(),
            flags=flags,
        )
        return ControlOutput(np.zeros(self.nv), status, info, out, flags)

    def _stage_of(self, f_des: float, tilt: float, dist: float, h: float) -> str:
        """The stage of this tick: "pre_contact", "approach", "timeout" or "free" (in contact
        or lifting: the phase machine decides)."""
        mach = self.machine
        if f_des <= 0.0:
            self._contacted = False  # the stroke is over: the next one starts afresh
            self._pre_incomplete = False
        approaching = f_des > 0.0 and not mach.lost and not mach.in_contact
        if not approaching or self._contacted:
            self._stage = "free"
            self._approach_time = 0.0
            return "free"
        if self._stage == "pre_contact":
            done = (
                tilt <= PRE_DONE_TILT
                and dist <= PRE_DONE_DISTANCE
                and abs(h - self._h_pre) <= PRE_DONE_DISTANCE
            )
            self._pre_time += self.dt
            if not done and self._pre_time <= PRE_TIMEOUT:
                return "pre_contact"
            self._pre_incomplete = not done  # given up: the approach starts from here
        elif (
            self._stage != "approach"
            and self._stage != "timeout"
            and (tilt > PRE_ENTRY_TILT or dist > PRE_ENTRY_DISTANCE)
        ):
            self._stage = "pre_contact"
            self._pre_time = 0.0
            self._h_pre = min(PRE_MAX_HEIGHT, max(PRE_MIN_HEIGHT, h))
            return "pre_contact"
        if self._stage not in ("approach", "timeout"):
            self._stage = "approach"
            self._approach_time = 0.0
            self._h_pre = min(PRE_MAX_HEIGHT, max(PRE_MIN_HEIGHT, h))
        self._approach_time += self.dt
        if self._approach_time > self.approach_timeout:
            self._stage = "timeout"
        return self._stage

    def _sensor_check(self, f_meas: float, x: float, y: float, h: float) -> None:
        """Latch ``_implausible`` (see :mod:`~kdtransfer.control.admittance.monitor`)."""
        s = self.machine.s
        deep = (
            not self._contacted
            and not self.machine.in_contact
            and h < -depth_tolerance(x, y)
            and f_meas < s.contact_threshold
        )
        wrong_sign = f_meas < -NEGATIVE_FORCE_TOL
        self._implausible_ticks = self._implausible_ticks + 1 if (deep or wrong_sign) else 0
        moving = float(self._v_prev @ self._v_prev) > FROZEN_MIN_SPEED**2
        frozen = self.machine.in_contact and moving and f_meas == self._f_last
        self._frozen_ticks = self._frozen_ticks + 1 if frozen else 0
        self._f_last = f_meas
        stalled = False
        if (
            self._stage == "approach"
            and not self.machine.in_contact
            and f_meas < s.contact_threshold
        ):
            n, commanded, h0 = self._stall
            if n == 0:
                h0 = h
            n, commanded = n + 1, commanded + self.approach_speed * self.dt
            if n > STALL_TICKS:
                stalled = (h0 - h) < STALL_FRACTION * commanded
                n, commanded, h0 = 0, 0.0, h
            self._stall = (n, commanded, h0)
        else:
            self._stall = (0, 0.0, math.nan)
        if (
            self._implausible_ticks >= IMPLAUSIBLE_TICKS
            or self._frozen_ticks >= FROZEN_TICKS
            or stalled
        ):
            self._implausible = True

    def _monitor(
        self, stage: str, phase: ContactPhase, f_meas: float, dist: float, limit_active: bool
    ) -> ControlFlag:
        """TRACKING_DEGRADED and APPROACH_TIMEOUT of this tick."""
        flags = ControlFlag.NONE
        drawing = phase is ContactPhase.DRAW
        f_ref = self.machine.f_ref
        f_bad = drawing and abs(f_ref - f_meas) > max(FORCE_ERROR_ABS, FORCE_ERROR_REL * f_ref)
        p_bad = drawing and dist > PATH_ERROR_LIMIT
        t_f = self._force_timer.update(f_bad)
        t_p = self._path_timer.update(p_bad)
        t_l = self._limit_timer.update(limit_active)
        late = self._pre_incomplete and stage == "approach"  # pre-contact pose not reached
        if t_f > DEGRADED_TIME or t_p > DEGRADED_TIME or t_l > LIMIT_ACTIVE_TIME or late:
            flags |= ControlFlag.TRACKING_DEGRADED
        if stage == "timeout":
            flags |= ControlFlag.APPROACH_TIMEOUT
        return flags

    def _usable(self, state: Any, reason: str) -> tuple[np.ndarray | None, float | None]:
        """What of a rejected state can still be used: q (finite, in range ± slack, with a
        valid v) and the force (finite and not absurd)."""
        q = getattr(reason, "q", None)
        if q is None and isinstance(state, RobotState):  # maybe only the forces were bad
            again = self.checker.state(RobotState(state.q, state.v, 0.0))
            q = again[0] if isinstance(again, tuple) else getattr(again, "q", None)
        f = _finite_or_none(getattr(state, "force", None))
        return q, (f if f is not None and abs(f) <= MAX_MEASURED_FORCE else None)

    def _normal_speed(self, phase: ContactPhase, f_meas: float, f_rate: float, h: float) -> float:
        """v_n (m/s, + = away from the surface) for this phase."""
        g, mach = self.gains, self.machine
        if phase is ContactPhase.APPROACH:
            return -self.approach_speed
        if phase is ContactPhase.LIFT:
            dz = mach.lift_height - h
            if dz > LIFT_BAND_M:
                return g.lift_speed
            return max(-g.lift_speed, min(g.lift_speed, g.k_lift * dz))
        v_n = normal_velocity(mach.f_ref, f_meas, g, f_rate)
        if f_meas < mach.s.contact_threshold and phase is not ContactPhase.RAMP_DOWN:
            v_n = min(v_n, -self.approach_speed)  # the force has not built up (yet): approach
        return v_n

    def _pen_rotation(self, rot: np.ndarray) -> np.ndarray:
        """The pen-perpendicular tip rotation with the yaw of ``rot`` (world from tip)."""
        m = self._rt @ rot @ np.diag([1.0, -1.0, -1.0])
        return self.surface.tool_rotation(math.atan2(m[1, 0], m[0, 0]))

    # ------------------------------------------------------------------ outputs
    def _clip(
        self, qdot: np.ndarray, q: np.ndarray | None, prev: np.ndarray | None = None
    ) -> np.ndarray:
        """With ``prev`` first |q̇ − prev| ≤ ``JOINT_ACCEL_LIMIT``·dt; then, always winning,
        |q̇| ≤ v̄ and, when q is known, q⁻ ≤ q + q̇ dt ≤ q⁺ (0 always allowed). Plain Python
        floats: cheaper than NumPy calls at size 6."""
        out = qdot.tolist()
        vmax = self._v_max_l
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
            lo = max(-vmax[i], min(0.0, (self._q_lo_l[i] - qi) * inv))
            hi = min(vmax[i], max(0.0, (self._q_hi_l[i] - qi) * inv))
            out[i] = min(hi, max(lo, x))
        return np.array(out)

    def _safe(
        self,
        status: ControllerStatus,
        q: np.ndarray | None,
        f_meas: float | None,
        reason: str,
        flags: ControlFlag = ControlFlag.NONE,
        height: float | None = None,
    ) -> ControlOutput:
        """Zero motion but, while pressing, a retreat along n̂ with the force ramped down; with
        ``height`` (m, a distrusted force sensor) an open-loop retreat to PRE_MIN_HEIGHT."""
        t_start = time.perf_counter()
        nv = self.nv
        out = np.zeros(nv)
        v_n = 0.0
        try:
            g, s = self.gains, self.machine.s
            unloading = self._f_hold > 0.0
            self._f_hold = max(0.0, self._f_hold - s.force_rate * self.dt)
            if height is not None:  # up to the pre-contact height, whatever the force says
                dz = PRE_MIN_HEIGHT - height
                v_n = (
                    g.lift_speed if dz > LIFT_BAND_M else max(0.0, min(g.lift_speed, g.k_lift * dz))
                )
            elif unloading and f_meas is not None:  # admittance to the falling hold force
                v_n = max(0.0, normal_velocity(self._f_hold, f_meas, g, -s.force_rate))
            elif unloading:  # no usable force reading: unload open loop at the force rate
                v_n = min(g.max_normal_speed, s.force_rate / g.unload_stiffness)
            elif f_meas is not None and f_meas > s.loss_threshold:  # still pressed
                v_n = min(g.max_normal_speed, g.admittance * (f_meas - s.loss_threshold))
            if q is not None and v_n > 0.0:
                jac = self.robot.tip_jacobian(q)
                self._step6[:3] = self._normal * v_n
                jjt = jac @ jac.T
                jjt.flat[::7] += SAFE_JACOBIAN_DAMPING
                qdot = jac.T @ np.linalg.solve(jjt, self._step6)
                if math.isfinite(float(qdot @ qdot)):
                    out = self._clip(qdot, q)
        except Exception:  # even the safe output must not raise
            out = np.zeros(nv)
        if not math.isfinite(float(out @ out)):
            out = np.zeros(nv)
        self._v_prev = np.zeros(3)
        self._qdot_prev = out
        self._omega = 0.0
        self._flags = flags
        info = blank_info(self.solver)
        info.update(
            phase=self.machine.phase,
            reason=reason,
            f_max=self.f_max,
            f_bias=self.tare.bias,
            f_hold=self._f_hold,
            v_normal=v_n,
            tick_us=(time.perf_counter() - t_start) * 1e6,
            flags=flags,
        )
        return ControlOutput(np.zeros(nv), status, info, out, flags)


def _finite_or_none(x: Any) -> float | None:
    try:
        f = float(x)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None
