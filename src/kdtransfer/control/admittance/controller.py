"""Velocity-level admittance controller: mink differential IK in the plane, admittance along n̂.

For arms driven through joint-velocity commands (the real Gen2's 100 Hz interface). Each tick:

1. the state and setpoint pass the checks of :mod:`~kdtransfer.control.admittance.inputs`
   (the same :class:`~kdtransfer.control.shared.input_checks.InputChecker` as the torque
   controller, then the time stamps); the requested force is capped at
   f_max = (1 − ``CAP_HEADROOM``)·cap (:mod:`~kdtransfer.control.admittance.flags`);
2. the contact side (:mod:`~kdtransfer.control.admittance.contact_tick`): the force reading
   tared and checked (:mod:`~kdtransfer.control.admittance.force_sensor`), then the *stage*
   (:mod:`~kdtransfer.control.admittance.stages`: before a stroke's first contact, a pen off
   the told normal or a tip away from the first setpoint is first re-posed (``"pre_contact"``),
   then ``"approach"`` (``"timeout"`` after ``approach_timeout``); from contact on the
   contact-phase machine decides (``"contact"``, ``"lift"``)) and the shared contact laws
   (:class:`~kdtransfer.control.shared.contact_law_function.ContactLaws`, the hybrid
   controller's own compiled expressions), which turn the desired and measured forces into a
   phase and a rate-limited force reference;
3. the tip velocity wanted in the surface frame, by stage
   (:class:`~kdtransfer.control.admittance.tip_motion.WantedTipVelocity`): in the plane
   v_xy = sat(v_ref) + k_xy·sat(p_ref − p_xy) (errors and feed-forward saturated, the sum
   bounded by min(``max_plane_speed``, 0.2 m/s)) and, along the normal, by phase (in contact
   the admittance law of :mod:`~kdtransfer.control.admittance.law`); in ``"pre_contact"`` a
   bounded P-law to the pre-contact pose. In contact the in-plane command is lifted onto the
   *estimated* surface and the admittance speed is along its normal n̂(g)
   (:mod:`~kdtransfer.control.admittance.surface_estimate`: the hybrid controller's online
   slope estimate, which also gives the normal force f·n̂, the pen-axis target, the contact
   height contact loss is decided against, and ``info["surface_slope"]``); the whole tip
   velocity is bounded in norm (0.2 m/s) and rate (1 m/s²);
4. the target of mink's position FrameTask (see :mod:`~kdtransfer.control.admittance.ik`) is
   where the tip should be one period later, p + v dt; the orientation target is a
   rate-limited step towards the pen-perpendicular rotation (yaw kept at its first value);
5. one mink QP (with mink's ConfigurationLimit and VelocityLimit) gives q̇; it is rate-limited
   and clipped last to the joint speed and position limits
   (:mod:`~kdtransfer.control.admittance.safe_output`);
6. the flags of :class:`~kdtransfer.interface.messages.ControlFlag` are set
   (:mod:`~kdtransfer.control.admittance.flags`); ``info`` has its fixed keys
   (:mod:`~kdtransfer.control.admittance.info`) on every tick.

**Solver.** ``solver="daqp"`` through qpsolvers (as mink intends): a dual active-set method,
exact on these dense 6-variable problems, with no tolerance to tune (README compares the
backends, ``python benchmarks/admittance_step.py``). Contact loss is the phase machine's
(:func:`~kdtransfer.control.admittance.stages.default_phases`); the reaction is its LIFT
phase with status ``CONTACT_LOST``.

``step`` never raises. Invalid input, stale references, IK failures and an implausible force
sensor give the *safe output* (:mod:`~kdtransfer.control.admittance.safe_output`): no motion
except a retreat along n̂ that unloads the contact; with no usable joint state the output is
zero. ``ControlOutput.tau`` is always zeros.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from kdtransfer.control.admittance.arguments import check_arguments, check_posture
from kdtransfer.control.admittance.contact_tick import ContactTick
from kdtransfer.control.admittance.flags import (
    CAP_HEADROOM,
    TARGET_DISTANCE_LIMIT,
    TrackingMonitor,
    request_flags,
)
from kdtransfer.control.admittance.force_sensor import ForceSensorCheck, admittance_tare
from kdtransfer.control.admittance.ik import PenTipIK
from kdtransfer.control.admittance.info import blank_info, surface_info
from kdtransfer.control.admittance.inputs import Rejection, TickInputs
from kdtransfer.control.admittance.law import AdmittanceGains
from kdtransfer.control.admittance.limits import (
    PRE_CONTACT_REACH,
    TIP_SPEED_LIMIT,
    impact_speed_limit,
    pen_rotation,
    pen_tilt,
)
from kdtransfer.control.admittance.safe_output import JointClip, Retreat, SafeOutput
from kdtransfer.control.admittance.stages import (
    DEFAULT_APPROACH_TIMEOUT,
    StrokeStages,
    default_phases,
)
from kdtransfer.control.admittance.surface_estimate import EstimatedSurface
from kdtransfer.control.admittance.tip_command import TipCommand
from kdtransfer.control.admittance.tip_motion import WantedTipVelocity
from kdtransfer.control.shared.contact_law_function import ContactLaws
from kdtransfer.control.shared.limit_margins import check_force_cap
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.interface.messages import (
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    ControlOutput,
    RobotState,
    Setpoint,
)
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel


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
        approach_timeout: s of approach without contact before ``"timeout"``.
        surface_estimate: :class:`SurfaceEstimateSettings` of the online slope estimate
            (default ``SurfaceEstimateSettings()``; ``enabled=False``: the told surface only).
        pen_follows_surface: aim the pen along the estimated normal, not the told one
            (default False: :mod:`~kdtransfer.control.admittance.surface_estimate`).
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
        surface_estimate: SurfaceEstimateSettings | None = None,
        pen_follows_surface: bool = False,
    ) -> None:
        check_arguments(
            robot,
            dt,
            surface,
            gains,
            phases,
            approach_timeout,
            surface_estimate,
            pen_follows_surface,
        )
        self.approach_timeout = float(approach_timeout)
        self.inputs = TickInputs(robot.limits, dt, stale_timeout, latch_timeout)
        self.checker, self.clock = self.inputs.checker, self.inputs.clock
        self.robot = robot
        self.nv = nv = robot.nv
        self.dt = float(dt)
        self.surface = SurfaceFrame() if surface is None else surface
        self.force_cap = check_force_cap(force_cap)
        self.f_max = (1.0 - CAP_HEADROOM) * self.force_cap  # ceiling of the force reference
        self.gains = AdmittanceGains.for_period(self.dt) if gains is None else gains
        self.approach_speed = min(self.gains.approach_speed, impact_speed_limit(self.force_cap))
        self.stale_timeout = self.clock.stale_timeout
        self.latch_timeout = self.clock.latch_timeout
        self.machine = ContactLaws(phases or default_phases(self.dt), self.dt, f_cap=self.force_cap)
        self.ik = PenTipIK(robot, self.gains, solver, solver_options, 1.0)
        self.tare = admittance_tare(self.dt)
        self.stages = StrokeStages(self.dt, self.approach_timeout)
        self.sensor = ForceSensorCheck(
            self.dt, self.approach_speed, self.machine.s.contact_threshold
        )
        self.tracking = TrackingMonitor(self.dt)
        self.solver = solver
        self._posture_given = posture is not None
        if posture is not None:
            self.ik.set_posture(check_posture(posture, nv))
        clip = JointClip(robot.limits, self.dt)
        self.motion = TipCommand(
            self.ik, self.surface, clip, robot.limits.velocity, self.gains.k_rot, self.dt
        )
        self._rt = np.ascontiguousarray(self.surface.rotation.T)
        self._origin = self.surface.origin.copy()
        self._normal = self.surface.normal.copy()
        self.surface_estimate = surface_estimate or SurfaceEstimateSettings()
        self.estimate = EstimatedSurface(
            self.surface,
            self.surface_estimate,
            self.dt,
            self.machine.s.contact_floor,
            pen_follows_surface,
        )
        self.contact = ContactTick(
            self.machine, self.tare, self.stages, self.sensor, self.estimate, self.dt
        )
        plane_speed = min(self.gains.max_plane_speed, TIP_SPEED_LIMIT)
        self.wanted = WantedTipVelocity(self.gains, self.machine, self.approach_speed, plane_speed)
        self._told_goal = np.eye(3)
        retreat = Retreat(robot, self._normal, clip)
        self.safe = SafeOutput(retreat, self.gains, self.machine.s, self.dt, self.f_max, solver)
        self.reset()

    def reset(self) -> None:
        """Back to the state right after construction (phases, faults, posture, yaw, tare,
        stages, latched sensor fault, surface estimate)."""
        self.contact.reset()
        self.inputs.reset()
        self._posture_set = self._posture_given
        self._yaw_set = False
        self.safe.f_hold = 0.0
        self.motion.reset()
        self.tracking.reset()

    @property
    def phase(self) -> ContactPhase:
        return self.machine.phase

    @property
    def latched(self) -> bool:
        """A latched fault (references stale for ``latch_timeout``): holds until ``reset()``."""
        return self.clock.latched

    def step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        """One control tick → joint velocities in ``qdot`` (rad/s). Never raises: anything
        that is not a valid state or setpoint gives a non-OK status and the safe output."""
        try:
            return self._step(state, setpoint)
        except Exception as exc:  # last line of defence: a bug must not reach the robot
            return self._safe(ControllerStatus.SAFE_HOLD, None, None, f"internal error: {exc!r}")

    def _step(self, state: Any, setpoint: Any) -> ControlOutput:
        t_start = time.perf_counter()
        parsed = self.inputs.state(state)
        if isinstance(parsed, Rejection):
            return self._safe(parsed.status, parsed.q, parsed.force, parsed.reason)
        q, v, f_raw, tan = parsed
        if not self._posture_set:
            self.ik.set_posture(q)
            self._posture_set = True
        sp = self.inputs.setpoint(setpoint)
        if isinstance(sp, Rejection):
            return self._safe(sp.status, q, f_raw, sp.reason)
        p_ref, v_ref, a_ref, f_req = sp
        flags = request_flags(f_req, self.f_max, v_ref, a_ref)
        f_des = min(f_req, self.f_max)
        est = self.estimate
        p_xy, v_xy = est.reference(p_ref, v_ref)  # on the estimated plane (map_reference)

        # kinematics, stage, phase
        pos, xmat = self.ik.update(q)
        rot = xmat.reshape(3, 3)
        ps = self._rt @ (pos - self._origin)
        x, y, h = float(ps[0]), float(ps[1]), float(ps[2])
        v_tip = est.tip_velocity_measured(self.ik, v)
        if not self._yaw_set:
            self._told_goal = pen_rotation(self.surface, rot)
            self._yaw_set = True
        mach, dt = self.machine, self.dt
        ex, ey = float(p_xy[0]) - x, float(p_xy[1]) - y
        dist = math.hypot(ex, ey)
        tilt = pen_tilt(rot, est.pen_normal_w)
        speed_sq = float(self.motion.v_prev @ self.motion.v_prev)
        ticked = self.contact.step(f_des, f_raw, tan, (x, y, h), v_tip, tilt, dist, speed_sq)
        if ticked is None:
            flags |= ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
            return self._safe(
                ControllerStatus.SAFE_HOLD, q, None, "force sensor implausible", flags, h
            )
        phase, stage, f_meas, f_rate = ticked
        self.motion.goal_rot = est.pen_goal(self._told_goal)
        if (dist > TARGET_DISTANCE_LIMIT and mach.in_contact) or dist > PRE_CONTACT_REACH:
            flags |= ControlFlag.REFERENCE_INFEASIBLE

        # wanted tip velocity (surface frame), then its Cartesian bounds (world)
        h_pre = self.stages.h_pre
        vx, vy, v_n, limited = self.wanted(stage, phase, ex, ey, h, h_pre, v_xy, f_meas, f_rate)
        contact = stage == "contact"
        v_s = est.tip_velocity(vx, vy, v_n, contact)
        v_w, v_s, bounded = self.motion.set_targets(v_s, contact, pos, rot, est.normal_w)
        limited = limited or bounded
        vx, vy, v_n = (float(c) for c in v_s)
        t_build = time.perf_counter()
        try:
            qdot = self.ik.solve(dt)
        except Exception as exc:  # mink.NoSolutionFound or a solver error
            return self._safe(ControllerStatus.SAFE_HOLD, q, f_meas, f"IK failed: {exc!r}", flags)
        t_solve = time.perf_counter()
        if not math.isfinite(float(qdot @ qdot)):
            return self._safe(ControllerStatus.SAFE_HOLD, q, f_meas, "IK returned non-finite q̇")
        out, clipped, at_limit = self.motion.joint_command(qdot, q)
        self.safe.f_hold = mach.f_ref if mach.in_contact else 0.0
        limit_active = limited or clipped or at_limit
        flags |= self.tracking.flags(
            stage, phase, mach.f_ref, f_meas, dist, limit_active, self.stages.pre_incomplete
        )
        status = ControllerStatus.CONTACT_LOST if mach.lost else ControllerStatus.OK
        t_end = time.perf_counter()
        info = blank_info(self.solver)
        info.update(
            phase=phase,
            stage=stage,
            reason="contact lost" if mach.lost else "",
            f_ref=mach.f_ref,
            f_max=self.f_max,
            f_bias=self.tare.bias,
            f_hold=self.safe.f_hold,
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
            **surface_info(mach.contact_height, est.slope),
        )
        return ControlOutput(np.zeros(self.nv), status, info, out, flags)

    def _safe(
        self,
        status: ControllerStatus,
        q: np.ndarray | None,
        f_meas: float | None,
        reason: str,
        flags: ControlFlag = ControlFlag.NONE,
        height: float | None = None,
    ) -> ControlOutput:
        """The hold tick of :class:`~kdtransfer.control.admittance.safe_output.SafeOutput`."""
        out = self.safe.output(
            status, q, f_meas, reason, flags, height, self.machine.phase, self.tare.bias
        )
        self.motion.hold(out.qdot)
        out.info.update(surface_info(self.machine.contact_height, self.estimate.slope))
        return out
