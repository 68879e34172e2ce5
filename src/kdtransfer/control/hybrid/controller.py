"""The hybrid force/position whole-arm QP controller (torque level, one QP per tick).

Every tick solves one QP in x = [q̈ (rad/s²), τ (N·m), f_n (N)]: the tasks' weighted least
squares subject to the exact rigid-body dynamics with the contact force, the joint
position/velocity bounds on q̈, the torque and torque-rate box and 0 ≤ f_n ≤ f_cap in contact
(f_n = 0 in free space); :mod:`.kernel.graph` states it in full, with the friction model.
The controller is built from a list of tasks and limits (:mod:`kdtransfer.control.contracts`;
:func:`~.defaults.default_tasks` and :func:`~.defaults.default_limits` are today's set: in-plane
PD tracking, normal motion by phase, pen axis perpendicular to the surface, posture, normal
force; joint, torque and force-cap limits). Where no joint-acceleration or torque bound is
active at the optimum the kernel's closed form solves the QP exactly (:mod:`.kernel.closed_form`);
the other ticks go to one persistent, warm-started QP backend (:mod:`.solvers`, ProxSuite by
default): torque or rate saturation, joint limits, faults.

All of the tick's arithmetic (value checks, contact laws, task rows, dynamics, bounds) runs
in one compiled CasADi function (:mod:`.kernel.graph`), reading Pinocchio's data in place and
writing the QP buffers; the contact laws' state lives there only (:mod:`.law_state`).

A tick reads: load (state and setpoint into the kernel's inputs) → dynamics (one Pinocchio
call) → kernel → validate (the checks the kernel's values decide) → solve (closed form, the
backend, the relaxed problem) → emit (:mod:`.outputs`).

``step`` never raises: invalid input, stale references, QP failures and contact loss all end
in a defined output (:mod:`.validation` decides, :mod:`.outputs` emits: the relaxed problem of
:mod:`.solvers.soft_limits`, the last torque for ``max_qp_failures`` ticks, or the safe hold of
:mod:`.safe_hold`), clipped to the torque and torque-rate box last (|τ| ≤ τ̄ always), with its
:class:`~kdtransfer.interface.messages.ControlFlag` set (``ControlOutput.flags``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import pinocchio as pin

from kdtransfer.control.contracts.limit import Limit
from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.contracts.task import Task
from kdtransfer.control.hybrid.arguments import check_arguments
from kdtransfer.control.hybrid.defaults import default_limits, default_tasks, law_settings
from kdtransfer.control.hybrid.gains import HybridGains
from kdtransfer.control.hybrid.kernel.bound import TickKernel
from kdtransfer.control.hybrid.kernel.output_function import ACTIVE_LIMITS
from kdtransfer.control.hybrid.kernel.qp_layout import QPLayout
from kdtransfer.control.hybrid.kernel.task_set import TaskSet
from kdtransfer.control.hybrid.law_state import LawStateReadout
from kdtransfer.control.hybrid.limits import ForceLimit, JointLimit, TorqueLimit
from kdtransfer.control.hybrid.outputs import NAN, TorqueOutput
from kdtransfer.control.hybrid.safe_hold import SafeHold
from kdtransfer.control.hybrid.solvers import ProxSuiteBackend, QPBackend, QPSolution
from kdtransfer.control.hybrid.solvers.soft_limits import SoftJointLimitQP
from kdtransfer.control.hybrid.tasks import PlanePositionTask, PostureTask
from kdtransfer.control.hybrid.tick_output import (
    CLOSED_FORM,
    OUT,
    STATE_AT,
    STATE_INDEX,
    solved_info,
)
from kdtransfer.control.hybrid.validation import TickValidator
from kdtransfer.control.shared.contact_laws import PHASES
from kdtransfer.control.shared.input_checks import V_SLACK, InputChecker, InvalidInput
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.setpoint_clock import SetpointClock
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.control.shared.tick_monitor import TARE_HEIGHT_M, TickMonitor, as_flag
from kdtransfer.control.shared.touchdown import TouchdownSettings
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.controller import CommandKind
from kdtransfer.interface.messages import (
    ControlFlag,
    ControllerStatus,
    ControlOutput,
    RobotState,
    Setpoint,
)
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel

REGULARISATION = 1e-8  # ε on the whole decision vector
_SOFT, _TIMEOUT = int(ControlFlag.JOINT_LIMIT_SOFT), int(ControlFlag.APPROACH_TIMEOUT)
_IXY = slice(STATE_INDEX.ix, STATE_INDEX.iy + 1)  # the in-plane integral in the state
_NO_FLAGS, _NO_ACTIVE = ControlFlag.NONE, [NAN] * len(ACTIVE_LIMITS)
_OK, _LOST = ControllerStatus.OK, ControllerStatus.CONTACT_LOST
_RELAXED = ControllerStatus.QP_RELAXED
# the entries of the kernel's tick output read every tick (indices into its list)
_PHASE, _F_REF, _LOST_AT = OUT.phase, OUT.f_ref, OUT.lost
_X, _Y, _Z, _U, _CLOSED = OUT.x_s, OUT.y_s, OUT.z_s, OUT.u, OUT.closed_form
_DIST, _SPEED, _ACCEL = OUT.ref_distance, OUT.ref_speed, OUT.ref_accel
_clock, _finite, _all_terms = time.perf_counter, math.isfinite, pin.computeAllTerms


class HybridForcePositionController(LawStateReadout):
    """Torque-level hybrid position/force controller for a pen on a surface.

    Args:
        robot: the arm (Pinocchio model with a tip frame and limits).
        dt: control period, s, in [1e-4, 0.05] (1e-3 for 1 kHz, 1e-2 for the Gen2's 100 Hz).
        surface: the plane as the controller believes it (default: the scene's mat).
        force_cap: the most normal force ever requested, N, in [0.1, 50] (the
            :class:`ForceLimit` of the default limits; with ``limits`` given, theirs).
        gains: :class:`HybridGains` (default: ``HybridGains.for_period(dt)``) of the default
            tasks and of the force PI.
        phases: :class:`PhaseSettings` of the contact laws.
        friction_coefficient: μ̂ of the Coulomb friction model, in [0, 2].
        friction_compensation: "model" (default), "measured" or "none".
        posture: reference posture (default: the first valid state's q).
        backend: QP backend (default: persistent warm-started ProxSuite).
        stale_timeout: s without a new setpoint time before holding (``STALE_SETPOINT``).
        latch_timeout: s without a new setpoint time before ``FAULT_LATCHED`` (needs ``reset``).
        max_qp_failures: ticks the last torque is reused after QP failures before safe hold.
        closed_form: take the kernel's closed-form solution of the QP on ticks where no
            joint-acceleration or torque bound is active (exact; :mod:`.kernel.closed_form`)
            and call the backend only on the others. ``False``: the backend solves every QP.
        approach_timeout: s in APPROACH without contact before ``APPROACH_TIMEOUT`` and the
            safe hold (``math.inf``: never), > 0.
        tasks: the objective's tasks (default :func:`~.defaults.default_tasks`), in the order
            their rows are stacked; must contain one :class:`PlanePositionTask` and one
            :class:`PenAxisTask` (the contact laws read them).
        limits: the bounds (default :func:`~.defaults.default_limits`); must contain one
            :class:`JointLimit`, :class:`TorqueLimit` and :class:`ForceLimit`.
        surface_estimate: :class:`SurfaceEstimateSettings` of the online estimate of the
            surface's slope under the pen (:mod:`kdtransfer.control.shared.surface_law`;
            default: on, its defaults).
        touchdown: :class:`TouchdownSettings` of the touch-down law (landing speed near the
            believed plane, end of the force ramp; :mod:`kdtransfer.control.shared.touchdown`).
    """

    command: CommandKind = "torque"

    def __init__(
        self,
        robot: RobotModel,
        dt: float = 1e-3,
        surface: SurfaceFrame | None = None,
        force_cap: float = 15.0,
        gains: HybridGains | None = None,
        phases: PhaseSettings | None = None,
        friction_coefficient: float = 0.3,
        friction_compensation: str = "model",
        posture: FloatArray | None = None,
        backend: QPBackend | None = None,
        stale_timeout: float = 0.05,
        latch_timeout: float = 0.25,
        max_qp_failures: int = 5,
        closed_form: bool = True,
        approach_timeout: float = 10.0,
        tasks: Sequence[Task] | None = None,
        limits: Sequence[Limit] | None = None,
        touchdown: TouchdownSettings | None = None,
        surface_estimate: SurfaceEstimateSettings | None = None,
    ) -> None:
        posture = check_arguments(
            robot, dt, surface, gains, phases, friction_coefficient, friction_compensation,
            posture, backend, max_qp_failures, closed_form, approach_timeout, touchdown,
            surface_estimate,
        )  # fmt: skip
        self.surface_estimate = surface_estimate or SurfaceEstimateSettings()
        self.touchdown = touchdown or TouchdownSettings()
        self.robot, self.dt, self.nv, self.layout = robot, float(dt), robot.nv, QPLayout(robot.nv)
        self.surface = SurfaceFrame() if surface is None else surface
        self.gains = g = HybridGains.for_period(dt) if gains is None else gains
        for name, hi in (("kp_force", 100.0), ("ki_force", 1e4), ("force_leak", 1e3)):
            check_gain(name, getattr(g, name), 0.0, hi)
        self.phase_settings = phases or PhaseSettings()
        self.friction_compensation, self.mu = friction_compensation, float(friction_coefficient)
        self.clock = SetpointClock(dt, stale_timeout, latch_timeout)
        self.stale_timeout, self.latch_timeout = self.clock.stale_timeout, self.clock.latch_timeout
        self.max_qp_failures, self.closed_form = max_qp_failures, closed_form
        self.approach_timeout, self.checker = float(approach_timeout), InputChecker(robot.limits)
        task_list = default_tasks(robot, self.dt, g) if tasks is None else list(tasks)
        limit_list = default_limits(robot, self.dt, force_cap) if limits is None else list(limits)
        self.task_set = ts = TaskSet(self.checker, tuple(task_list), tuple(limit_list))
        self.tasks, self.limits = ts.tasks, ts.limits
        self.plane, self.force_limit = ts.first(PlanePositionTask), ts.first(ForceLimit)
        self.joint_limit, self.torque_limit = ts.first(JointLimit), ts.first(TorqueLimit)
        self.force_cap = self.force_limit.f_cap
        self._posture_given = posture is not None
        self.backend = backend or ProxSuiteBackend(2 * self.nv + 1, self.nv)
        self._soft = SoftJointLimitQP(self.nv, speed_band=self.joint_limit.numeric_speed_bounds)
        self.monitor = TickMonitor(self.dt, self.force_cap, self.approach_timeout)
        safe_hold = SafeHold(
            robot, self.surface.normal, g.joint_damping_hold, g.kc_normal,
            V_SLACK * robot.limits.velocity, self.dt, speed_limit=robot.limits.velocity,
            joint_bounds=self.joint_limit.numeric_bounds, torque_box=self.torque_limit.box,
        )  # fmt: skip
        settings = law_settings(
            self.phase_settings, g, self.dt, self.force_cap, self.mu, friction_compensation,
            self.touchdown, self.surface_estimate,
        )  # fmt: skip
        self.kernel = k = TickKernel(ts, robot, self.surface, settings, REGULARISATION)
        # the first posture task's reference (a view of the kernel's input, bound above)
        posture_tasks = [t for t in ts.tasks if isinstance(t, PostureTask)]
        self._posture = posture_tasks[0].q_ref if posture_tasks else None
        if posture is not None and self._posture is not None:
            self._posture[:] = posture
        self.params, self._state, self._load = k.params, k.state, k.load
        self.H, self.g, self.A_eq, self.b_eq, self.lb, self.ub = k.H, k.g, k.A_eq, k.b_eq, k.lb, k.ub  # fmt: skip  # noqa: E501
        self._lb_tau, self._ub_tau = k.lb[self.nv : 2 * self.nv], k.ub[self.nv : 2 * self.nv]
        self._tick_out, self._x_ok, self._active, self._x = k.tick_out, k.x_ok, k.active, k.x
        self._next_state = k.tick_out[STATE_AT:]  # the laws' next state, in the tick output
        self._model, self._data = robot.model, robot.data
        self._closed = QPSolution(self._x, True, 0, 0.0, CLOSED_FORM)
        self._eval_tick, self._eval_output = k.eval_tick, k.eval_output
        self._i_force = k.i_force
        ps = self.phase_settings
        self.output = TorqueOutput(self.torque_limit, safe_hold, k.tau, ps.force_rate, self.dt)
        self._validator = TickValidator(self.checker, self.clock, self.monitor, ps, self.output)
        self._check = self._validator.check
        self.reset()

    # ------------------------------------------------------------------ lifecycle
    def reset(self) -> None:
        """Back to the state right after construction (phases, integrators, faults, warm start)."""
        self.backend.reset()
        self._soft.reset()
        self.monitor.reset()
        self.output.reset()
        self._state[:] = 0.0  # APPROACH, no reference, no contact height, integral 0, …
        self.clock.reset()
        self._validator.reset()
        self._qp_failures = 0
        self._posture_set = self._posture_given or self._posture is None
        self._tip_z = -math.inf  # tip height of the last valid tick (none yet: no tare)
        self._t_start = time.perf_counter()

    # ------------------------------------------------------------------ the tick
    def step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        """One control tick. Never raises; see the module docstring for the fallbacks, and
        README's "Writing your own loop" for the rules a loop of your own follows (this method
        calls ``pin.computeAllTerms`` on ``robot.data``: your plant needs a ``pin.Data`` of its
        own)."""
        try:
            return self._step(state, setpoint)
        except Exception as exc:  # last line of defence: a bug must not reach the robot
            return self._hold(ControllerStatus.SAFE_HOLD, None, None, f"internal error: {exc!r}")

    def _step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        # load: the state and setpoint into the kernel's inputs (fast path: no conversion)
        self._t_start = t_start = _clock()
        loaded = self._load(state, setpoint)
        if isinstance(loaded, InvalidInput):  # a rejected state
            return self._hold(ControllerStatus.INVALID_STATE, loaded.q, loaded.v, loaded.reason)
        q, v, f_raw, f_des, sp_error = loaded
        mon = self.monitor
        f_meas = f_raw
        # tare in free space (kdtransfer.control.shared.tick_monitor); NaN is rejected below
        if (mon.bias != 0.0 or mon.tare_outlier or self._tip_z > TARE_HEIGHT_M) and _finite(f_raw):
            f_meas = mon.tare(f_raw, self.phase, self._tip_z)
            if f_meas != f_raw:
                self.params[self._i_force] = f_meas
        if not self._posture_set and self._posture is not None:
            self._posture[...] = q  # (an invalid state's q is replaced by the next valid one's)

        # dynamics (one Pinocchio call), then the kernel: checks, contact laws, QP data
        _all_terms(self._model, self._data, q, v)
        t_dyn = _clock()
        self._eval_tick()
        vals = self._tick_out.tolist()

        # validate what the kernel decided, then the time stamps and latched faults
        rejected = self._check(vals, state, setpoint, q, v, sp_error, f_meas)
        if rejected is not None:
            if self._validator.state_accepted:
                self._posture_set = True
            return self._hold(rejected.status, rejected.q, rejected.v, rejected.reason)
        self._posture_set = True
        self._state[...] = self._next_state  # a valid tick: the laws advance
        code = vals[_PHASE]
        self._tip_z = vals[_Z]
        t_build = _clock()

        # solve: the closed form where exact, else the backend, else the relaxed problem
        relaxed = False
        if vals[_CLOSED] == 1.0 and self.closed_form:
            sol = self._closed  # x is self._x, written by the kernel: exact, no bound active
        else:
            sol = self.backend.solve(self.H, self.g, self.A_eq, self.b_eq, self.lb, self.ub)
            if not sol.success:  # the joint limits become soft bounds (τ and f boxes stay hard)
                relaxed = True
                sol = self._soft.solve(self.H, self.g, self.A_eq, self.b_eq, self.lb, self.ub, v)
        t_solve = _clock()
        solved = sol.success and sol.x is not None
        if solved:
            if sol.x is not self._x:
                self._x[...] = sol.x
            self._eval_output()  # τ rounded and clipped to this tick's box; x finite?
            solved = self._x_ok.item(0) == 1.0  # not a backend claiming success with a bad x
        if not solved:
            self._qp_failures += 1
            if self._qp_failures > self.max_qp_failures or self.output.tau_prev is None:
                return self._hold(ControllerStatus.SAFE_HOLD, q, v, "QP failed repeatedly")

        # emit: flags, the torque, info
        phase = PHASES[int(code)]
        active = self._active.tolist() if solved else _NO_ACTIVE
        flags = mon.flags(
            phase, f_des, f_meas, vals[_F_REF], vals[_DIST], vals[_SPEED], vals[_ACCEL],
            vals[_X], vals[_Y], vals[_Z], active[0] > 0.0 or active[1] > 0.0,
        )  # fmt: skip
        if relaxed and self._soft.slack_active:
            flags |= _SOFT
        if flags & _TIMEOUT or mon.sensor_fault:  # decided before this tick's torque is kept
            why = "approach timeout" if flags & _TIMEOUT else "force sensor"
            return self._hold(ControllerStatus.SAFE_HOLD, q, v, why, as_flag(flags))
        output = self.output
        if solved:
            self._qp_failures = 0
            out = output.remember(output.out)
            status = _RELAXED if relaxed else _LOST if vals[_LOST_AT] > 0.5 else _OK
        else:  # the last torque, clipped to this tick's box
            out = output.emit(output.tau_prev, self._lb_tau, self._ub_tau)  # type: ignore[arg-type]
            status = _RELAXED
        in_contact = 1.0 <= code <= 3.0
        f_cmd = max(vals[_U], 0.0)
        output.f_hold = f_cmd if in_contact else 0.0
        info = solved_info(
            vals, phase, f_cmd, f_meas if in_contact else None, self._x.item(-1) if solved else NAN,
            None if sol is self._closed else sol, relaxed,
            self._soft.max_slack if relaxed else 0.0, active,
            (t_start, t_dyn, t_build, t_solve), mon.bias,
        )  # fmt: skip
        return ControlOutput(out, status, info, None, as_flag(flags) if flags else _NO_FLAGS)

    def _hold(
        self,
        status: ControllerStatus,
        q: FloatArray | None,
        v: FloatArray | None,
        reason: str,
        flags: ControlFlag = ControlFlag.NONE,
    ) -> ControlOutput:
        """The safe hold (:meth:`.outputs.TorqueOutput.hold`); the in-plane path integral is
        cleared: it belongs to the tracking the hold interrupts."""
        self._state[_IXY] = 0.0
        if self.monitor.sensor_fault:
            flags |= ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
        c_h = self.contact_height
        slope = (float(self._state[STATE_INDEX.gx]), float(self._state[STATE_INDEX.gy]))
        return self.output.hold(
            status, q, v, reason, flags, self.phase, self.monitor.bias, self._t_start,
            (NAN if c_h is None else c_h, slope),
        )  # fmt: skip
