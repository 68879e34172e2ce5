"""The hybrid force/position whole-arm QP controller (torque level, one QP per tick).

Decision vector x = [q̈, τ, f_n] (see :class:`~kdtransfer.control.context.QPLayout`).
Every tick solves

    min_x  Σ_k w_k ‖A_k x − b_k‖² + ε ‖x‖²
    s.t.   M(q) q̈ − τ − J_cᵀ f_n = −h(q, v) + J_tᵀ f_t          (dynamics, exact)
           q̈⁻ ≤ q̈ ≤ q̈⁺                                         (joint position/velocity)
           max(−τ̄, τ_prev − ρ dt) ≤ τ ≤ min(τ̄, τ_prev + ρ dt)   (torque and torque rate)
           0 ≤ f_n ≤ f_cap  (contact phases)   /   f_n = 0  (free space)

with J_n = n̂ᵀ J_lin the normal row of the tip Jacobian and J_t its in-plane rows. Friction of
the sliding pen is handled one of two ways. By default (``friction_compensation="model"``)
Coulomb's law along the *reference* velocity is part of the contact model: the surface pushes
with f_n (n̂ − μ̂ û), û = v_ref/max(|v_ref|, ε), so J_c = J_n − μ̂ ûᵀ J_t and f_t = 0; the QP knows
friction grows with the force it asks for (so under torque saturation it can lower both).
Using the measured velocity for û would close a high-gain positive velocity loop near stiction.
With ``"measured"`` the state's tangential force enters as a known disturbance f_t and J_c = J_n.
Tasks (``control/tasks``): in-plane PD tracking,
normal motion (approach / damping / lift by phase), normal force (reference + leaky PI), pen
axis perpendicular to the surface, posture. Where no joint-acceleration or torque bound is
active at the optimum the kernel's closed form solves the QP exactly (``control/closed_form``).
That was every tick of the nominal 8 N and 2 N MuJoCo strokes, and 3,499 of the 3,500 ticks
of ``benchmarks/controller_tick.py``'s run. The other ticks go to one persistent, warm-started
ProxSuite object (``control/solvers``): torque or rate saturation, joint limits, faults.

All of the tick's arithmetic — value checks, contact phases, force PI, height target,
friction, task rows, dynamics and bounds — runs in one compiled CasADi function
(``control/kernel.py``) that reads Pinocchio's data in place and writes the QP buffers. The
phase machine's and the PI's state live in the kernel's parameter vector; ``self.machine``
(a :class:`ContactPhaseMachine`) and ``self.force_pi`` mirror it after every valid tick
(phase, f_ref, lost, contact height; the integral) and hold the settings.

``step`` never raises. Invalid input, stale references, QP failures and contact loss all end
in a defined output: the relaxed problem (:mod:`.solvers.soft_limits`: joint limits as soft
bounds, the torque, rate and force boxes hard), the last torque for at most
``max_qp_failures`` ticks, or the *safe hold* (:mod:`.safe_hold`): gravity compensation, joint
damping without its push on the surface, tip damping along the normal and − J_nᵀ f_hold with
f_hold ramped to zero at the force rate, faded in from the last torque over 50 ms — or, for a
joint above 1.05 × its speed limit in free space, proportional braking at the boxes' limit.
An approach timeout and an implausible force sensor (:mod:`.honesty`) end in the hold too.
Every output passes the torque and torque-rate clip last, so |τ| ≤ τ̄ always holds, and
carries its :class:`~kdtransfer.control.types.ControlFlag` set (``ControlOutput.flags``).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pinocchio as pin

from kdtransfer.control.context import QPLayout
from kdtransfer.control.gains import HybridGains
from kdtransfer.control.honesty import (
    CARTESIAN_ACCEL_LIMIT_M_S2,
    CARTESIAN_SPEED_LIMIT_M_S,
    TARE_HEIGHT_M,
    TickMonitor,
    as_flag,
)
from kdtransfer.control.kernel import ACTIVE_LIMITS, TICK_OUTPUT, TORQUE_DECIMALS, KernelParts
from kdtransfer.control.limits import ForceLimit, JointLimit, TorqueLimit
from kdtransfer.control.phases import ContactPhaseMachine, PhaseSettings
from kdtransfer.control.safe_hold import SafeHold
from kdtransfer.control.safety import V_SLACK, InputChecker, _invalid
from kdtransfer.control.solvers import ProxSuiteBackend, QPBackend, QPSolution
from kdtransfer.control.solvers.soft_limits import SoftJointLimitQP
from kdtransfer.control.staleness import SetpointClock
from kdtransfer.control.surface import SurfaceFrame
from kdtransfer.control.surface_law import SurfaceEstimateSettings
from kdtransfer.control.tasks import (
    ContactForceTask,
    LeakyForcePI,
    NormalMotionTask,
    PenAxisTask,
    PlanePositionTask,
    PostureTask,
)
from kdtransfer.control.tick_kernel import TickKernel
from kdtransfer.control.tick_logic import PHASE_SETTINGS, PHASES, STATE
from kdtransfer.control.types import (
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    ControlOutput,
)
from kdtransfer.exceptions import ParameterError
from kdtransfer.robot.model import RobotModel

REGULARISATION = 1e-8  # ε on the whole decision vector
# Torques are rounded to TORQUE_DECIMALS (1e-9 N·m, far below any actuator's resolution)
# before the final clip: ProxSuite's summation order depends on where its internal buffers
# happen to be allocated, so two controllers can differ by ~1e-17 N·m on the same QP; rounding
# makes closed-loop runs bit-reproducible across instances and processes.
assert ACTIVE_LIMITS == ("joint", "torque", "torque_rate", "force_cap")  # info's literal
_STATE_AT = TICK_OUTPUT.index(STATE[0])  # where the laws' next state starts in the output
_OVERSPEED = TICK_OUTPUT.index("overspeed")
_SOFT, _TIMEOUT = int(ControlFlag.JOINT_LIMIT_SOFT), int(ControlFlag.APPROACH_TIMEOUT)
_NO_FLAGS = ControlFlag.NONE
_IXY = slice(STATE.index("ix"), STATE.index("iy") + 1)  # the in-plane integral in the state
_INTEGRAL = STATE.index("integral")  # the force PI's integral in the state
_GX = STATE.index("gx")  # the surface slope estimate (gx, gy) in the state
CLOSED_FORM = "closed form"  # info["qp_status"] of a tick solved by the kernel's closed form
NAN = float("nan")
# the keys of every tick's ``info`` (NaN, "" or None where a value does not apply this tick)
INFO_KEYS = (
    "phase",
    "f_ref",
    "f_cmd",
    "force_error",
    "qp_force",
    "iterations",
    "solve_us",
    "qp_status",
    "relaxed",
    "joint_slack",
    "active_limits",
    "dynamics_us",
    "build_us",
    "tick_us",
    "safety_us",
    "tip",
    "force_bias",
    "braking",
    "reason",
    "f_hold",
    "surface_height",  # m, the contact height estimate above the told plane (NaN: none yet)
    "surface_slope",  # (g_x, g_y), the surface slope estimate in the told frame (surface_law)
)
APPROACH_SPEED_M_S = 0.01  # v_touch: downward speed near the surface before contact
APPROACH_FAR_SPEED_M_S = 0.04  # v_far: downward speed far above the surface
APPROACH_SLOW_HEIGHT_M = 0.02  # h_slow: at v_touch below this height (> the 1 cm untold offset)
APPROACH_FAR_HEIGHT_M = 0.05  # h_far: at v_far above this height
PRE_CONTACT_HEIGHT_M = 0.03  # h_pre: a misaligned pen rises to this height before descending
READY_AXIS_ERROR = 0.035  # sin θ (2°): the pen counts as perpendicular
READY_DISTANCE_M = 0.005  # the tip counts as above its reference
APPROACH_PLANE_SPEED_M_S = 0.15  # in-plane speed towards a far target (below the 0.2 m/s cap)
LIFT_SPEED_M_S = 0.02  # upward speed after the stroke or on contact loss
FRICTION_SPEED_EPS_M_S = 2e-3  # smoothing of sign(v) in the Coulomb model
MAX_HEIGHT_LEAD_M = 0.01  # a free-space height target never leads the tip by more than this
EXCESS_FORCE_TO_ACCEL = 0.5  # m/s² per N: a negative force demand becomes a lift (≈ 1/m_tip)


class HybridForcePositionController:
    """Torque-level hybrid position/force controller for a pen on a plane.

    Args:
        robot: the arm (Pinocchio model with a tip frame and limits).
        dt: control period, s, in [1e-4, 0.05] (1e-3 for 1 kHz, 1e-2 for the Gen2's 100 Hz).
        surface: the plane as the controller believes it (default: the scene's mat).
        force_cap: the most normal force ever requested, N, in [0.1, 50].
        gains: :class:`HybridGains` (default: ``HybridGains.for_period(dt)``).
        phases: :class:`PhaseSettings` of the contact state machine.
        friction_coefficient: μ̂ of the Coulomb friction model, in [0, 2].
        friction_compensation: "model" (default), "measured" or "none".
        posture: reference posture (default: the first valid state's q).
        backend: QP backend (default: persistent warm-started ProxSuite).
        stale_timeout: s without a new setpoint time before holding (``STALE_SETPOINT``).
        latch_timeout: s without a new setpoint time before ``FAULT_LATCHED`` (needs ``reset``).
        max_qp_failures: ticks the last torque is reused after QP failures before safe hold.
        closed_form: take the kernel's closed-form solution of the QP on ticks where no
            joint-acceleration or torque bound is active (exact; :mod:`.closed_form`) and
            call the backend only on the others. ``False``: the backend solves every QP.
        approach_timeout: s in APPROACH without contact before ``APPROACH_TIMEOUT`` and the
            safe hold (``math.inf``: never), > 0.
        surface_estimate: :class:`~.surface_law.SurfaceEstimateSettings` of the online
            estimate of the surface's slope under the pen (default: on, its defaults).
    """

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
        posture: np.ndarray | None = None,
        backend: QPBackend | None = None,
        stale_timeout: float = 0.05,
        latch_timeout: float = 0.25,
        max_qp_failures: int = 5,
        closed_form: bool = True,
        approach_timeout: float = 10.0,
        surface_estimate: SurfaceEstimateSettings | None = None,
    ) -> None:
        if not isinstance(robot, RobotModel):
            raise ParameterError("robot must be a kdtransfer RobotModel (kd.robot.kinova_gen2())")
        if not (isinstance(dt, (int, float)) and 1e-4 <= dt <= 0.05):
            raise ParameterError(f"dt must be in [1e-4, 0.05] s, got {dt}")
        if not (
            isinstance(friction_coefficient, (int, float)) and 0.0 <= friction_coefficient <= 2.0
        ):
            raise ParameterError(
                f"friction_coefficient must be in [0, 2], got {friction_coefficient}"
            )
        if friction_compensation not in ("model", "measured", "none"):
            raise ParameterError(
                "friction_compensation must be 'model', 'measured' or 'none', "
                f"got {friction_compensation!r}"
            )
        self.friction_compensation = friction_compensation
        self.clock = SetpointClock(dt, stale_timeout, latch_timeout)
        if not (isinstance(max_qp_failures, int) and 0 <= max_qp_failures <= 100):
            raise ParameterError(
                f"max_qp_failures must be an int in [0, 100], got {max_qp_failures}"
            )
        if not isinstance(closed_form, bool):
            raise ParameterError(f"closed_form must be True or False, got {closed_form!r}")
        self.closed_form = closed_form
        if not (isinstance(approach_timeout, (int, float)) and approach_timeout > 0.0):
            raise ParameterError(
                f"approach_timeout must be a number of seconds > 0, got {approach_timeout!r}"
            )
        self.approach_timeout = float(approach_timeout)
        for name, value, kind in (
            ("surface", surface, SurfaceFrame),
            ("gains", gains, HybridGains),
            ("phases", phases, PhaseSettings),
            ("backend", backend, QPBackend),
            ("surface_estimate", surface_estimate, SurfaceEstimateSettings),
        ):
            if value is not None and not isinstance(value, kind):
                raise ParameterError(f"{name} must be a {kind.__name__} or None, got {value!r}")
        if posture is not None:
            posture = np.asarray(posture, dtype=float) if _is_numeric(posture) else None
            if posture is None or posture.shape != (robot.nv,) or not np.isfinite(posture).all():
                raise ParameterError(
                    f"posture must be a finite array of shape ({robot.nv},) or None"
                )
        self.robot = robot
        self.dt = float(dt)
        self.surface_estimate = surface_estimate or SurfaceEstimateSettings()
        self.surface = SurfaceFrame() if surface is None else surface
        self.force_limit = ForceLimit(force_cap)
        self.force_cap = self.force_limit.f_cap
        self.gains = HybridGains.for_period(dt) if gains is None else gains
        self.mu = float(friction_coefficient)
        self.stale_timeout = self.clock.stale_timeout
        self.latch_timeout = self.clock.latch_timeout
        self.max_qp_failures = max_qp_failures
        nv = robot.nv
        self.nv = nv
        self.layout = layout = QPLayout(nv)
        n = layout.n
        self._i_qp_force = layout.force
        g = self.gains
        self.checker = InputChecker(robot.limits)
        self.machine = ContactPhaseMachine(phases or PhaseSettings(), self.dt)
        self.force_pi = LeakyForcePI(g.kp_force, g.ki_force, g.force_leak, self.force_cap, dt)
        # tasks and limits (their expressions make the compiled tick kernel)
        # far targets are approached at ≤ Kp e_max / Kd = ω e_max / 2 ≤ APPROACH_PLANE_SPEED
        self.plane = PlanePositionTask(
            g.omega_xy**2,
            2 * g.omega_xy,
            g.w_xy,
            ki=g.omega_i_xy * g.omega_xy**2,
            max_error=min(0.02, 2.0 * APPROACH_PLANE_SPEED_M_S / max(g.omega_xy, 1e-9)),
            max_speed=CARTESIAN_SPEED_LIMIT_M_S,
            max_accel=CARTESIAN_ACCEL_LIMIT_M_S2,
        )
        self.normal = NormalMotionTask(
            g.kv_normal, g.omega_normal**2, 2 * g.omega_normal, g.kc_normal, g.w_normal
        )
        self.axis = PenAxisTask(g.omega_axis**2, 2 * g.omega_axis, g.w_axis)
        self.posture = PostureTask(nv, g.omega_posture**2, 2 * g.omega_posture, g.w_posture)
        self.force_task = ContactForceTask(g.w_force)
        self.joint_limit = JointLimit(robot.limits, self.dt)
        self.torque_limit = TorqueLimit(robot.limits, self.dt)
        self._posture_given = posture is not None
        if posture is not None:
            self.posture.q_ref[:] = np.asarray(posture, dtype=float)
        self.backend = backend if backend is not None else ProxSuiteBackend(n, nv)
        self._soft = SoftJointLimitQP(nv)
        self.monitor = TickMonitor(self.dt, self.force_cap, self.approach_timeout)
        self._v_hold_max = V_SLACK * robot.limits.velocity
        self._safe_hold = SafeHold(
            robot,
            self.surface.normal,
            self.gains.joint_damping_hold,
            self.gains.kc_normal,
            self._v_hold_max,
            self.dt,
            speed_limit=robot.limits.velocity,
            joint_bounds=self.joint_limit.bounds,
            torque_box=self.torque_limit.box,
        )
        self._bind_kernel()
        self.reset()

    def _bind_kernel(self) -> None:
        """Compile (or fetch) the tick kernel and bind it to this controller's tasks, limits
        and buffers (:class:`~.tick_kernel.TickKernel`); alias what the tick uses."""
        self.kernel_parts = parts = KernelParts(
            checker=self.checker,
            plane=self.plane,
            normal=self.normal,
            axis=self.axis,
            posture=self.posture,
            force=self.force_task,
            force_limit=self.force_limit,
            joint_limit=self.joint_limit,
            torque_limit=self.torque_limit,
        )
        self.kernel = k = TickKernel(
            parts, self.robot, self.surface, self._law_settings(), REGULARISATION
        )
        nv = self.nv
        self.params, self._state, self._load = k.params, k.state, k.load
        self.H, self.g, self.A_eq, self.b_eq, self.lb, self.ub = (
            k.H,
            k.g,
            k.A_eq,
            k.b_eq,
            k.lb,
            k.ub,
        )
        self._lb_qdd, self._ub_qdd = k.lb[:nv], k.ub[:nv]
        self._lb_tau, self._ub_tau = k.lb[nv : 2 * nv], k.ub[nv : 2 * nv]
        self._tick_out, self._tau_out, self._x_ok, self._active, self._x = (
            k.tick_out,
            k.tau,
            k.x_ok,
            k.active,
            k.x,
        )
        self._closed = QPSolution(self._x, True, 0, 0.0, CLOSED_FORM)
        self._eval_tick, self._eval_output = k.eval_tick, k.eval_output
        self._i_force = k._i_force
        self._tau_prev_param = self.torque_limit.values["tau_prev"]

    def _law_settings(self) -> dict[str, dict[str, float]]:
        """The settings of the per-tick laws (contact phases, force PI, motion, friction)."""
        ps, pi = self.machine.s, self.force_pi
        return {
            "phases": {
                **{k: getattr(ps, k) for k in PHASE_SETTINGS if k != "dt"},
                "dt": self.dt,
            },
            "pi": {"kp": pi.kp, "ki": pi.ki, "leak": pi.leak, "cap": self.force_cap},
            "motion": {
                "v_approach": APPROACH_SPEED_M_S,
                "v_lift": LIFT_SPEED_M_S,
                "max_lead": MAX_HEIGHT_LEAD_M,
                "excess_to_accel": EXCESS_FORCE_TO_ACCEL,
                "mu": self.mu,
                "friction_model": float(self.friction_compensation == "model"),
                "friction_measured": float(self.friction_compensation == "measured"),
                "speed_eps": FRICTION_SPEED_EPS_M_S,
                "v_far": APPROACH_FAR_SPEED_M_S,
                "h_slow": APPROACH_SLOW_HEIGHT_M,
                "h_far": APPROACH_FAR_HEIGHT_M,
                "h_pre": PRE_CONTACT_HEIGHT_M,
                "ready_axis": READY_AXIS_ERROR,
                "ready_dist": READY_DISTANCE_M,
            },
            "surface": self.surface_estimate.values(),
        }

    # ------------------------------------------------------------------ lifecycle
    def reset(self) -> None:
        """Back to the state right after construction (phases, integrators, faults, warm start)."""
        self.machine.reset()
        self.force_pi.reset()
        self.backend.reset()
        self._soft.reset()
        self.monitor.reset()
        self.tau_prev: np.ndarray | None = None
        self.torque_limit.set_previous(None)
        self._safe_hold.sent(None)  # the next hold is a new entry
        self._state[:] = 0.0  # APPROACH, no reference, no contact height, integral 0, …
        self._last_q: np.ndarray | None = None
        self.clock.reset()
        self._last_state_t: float | None = None
        self._qp_failures = 0
        self._f_hold = 0.0
        self._posture_set = self._posture_given
        self._tip_z = -math.inf  # tip height of the last valid tick (none yet: no tare)
        self._t_start = time.perf_counter()

    @property
    def phase(self) -> ContactPhase:
        return self.machine.phase

    @property
    def latched(self) -> bool:
        """A latched fault (references stale for ``latch_timeout``): holds until ``reset()``."""
        return self.clock.latched

    @property
    def solution(self) -> np.ndarray:
        """The last solved tick's QP solution x = [q̈ (rad/s²), τ (N·m), f_n (N)], from the
        closed form or the backend (a live view: copy it to keep it)."""
        return self._x

    # ------------------------------------------------------------------ the tick
    def step(self, state: Any, setpoint: Any) -> ControlOutput:
        """One control tick. Never raises; see the module docstring for the fallbacks.

        Driving it from a loop of your own (``examples/own_loop.py``): start with the pen
        perpendicular to the surface (``start_posture``); hold the reference at its first
        contact sample until ``phase`` is DRAW, stamping each setpoint with the current time;
        give ``state.force`` as the surface's normal force on the pen (≥ 0) in this
        controller's surface frame; and compute your plant's dynamics on a ``pin.Data`` of its
        own: this method calls ``pin.computeAllTerms`` on ``robot.data``.
        """
        try:
            return self._step(state, setpoint)
        except Exception as exc:  # last line of defence: a bug must not reach the robot
            return self._hold(ControllerStatus.SAFE_HOLD, None, None, f"internal error: {exc!r}")

    def _step(self, state: Any, setpoint: Any) -> ControlOutput:
        self._t_start = t_start = time.perf_counter()
        loaded = self._load(state, setpoint)
        if isinstance(loaded, str):
            return self._hold(
                ControllerStatus.INVALID_STATE,
                getattr(loaded, "q", None),
                getattr(loaded, "v", None),
                loaded,
            )
        q, v, f_raw, f_des, sp_error = loaded
        mon = self.monitor
        f_meas = f_raw
        # tare in free space (:mod:`.honesty`); a NaN reading is rejected below
        if (mon.bias != 0.0 or mon.tare_outlier or self._tip_z > TARE_HEIGHT_M) and math.isfinite(
            f_raw
        ):
            f_meas = mon.tare(f_raw, self.machine.phase, self._tip_z)
            if f_meas != f_raw:
                self.params[self._i_force] = f_meas
        if not self._posture_set:
            # the posture reference is the first valid state's q (an invalid state's q written
            # here is replaced by the next state's, as _posture_set stays False)
            self.posture.q_ref[:] = q

        # dynamics (Pinocchio); then one kernel: value checks, contact phases, force PI,
        # height target, friction, every task row and bound, straight into the QP buffers
        pin.computeAllTerms(self.robot.model, self.robot.data, q, v)
        t_dyn = time.perf_counter()
        self._eval_tick()
        vals = self._tick_out.tolist()
        if vals[0] != 1.0:
            reason = self.checker.state(state)
            if not isinstance(reason, str):
                reason = _invalid("state rejected by the value check", q, v)
            return self._hold(
                ControllerStatus.INVALID_STATE,
                getattr(reason, "q", None),
                getattr(reason, "v", None),
                reason,
            )
        st = state.t
        if st is not None:
            if not isinstance(st, (int, float)) or isinstance(st, bool) or not math.isfinite(st):
                return self._hold(ControllerStatus.INVALID_STATE, q, v, "state time not finite")
            if self._last_state_t is not None and st < self._last_state_t:
                return self._hold(ControllerStatus.INVALID_STATE, q, v, "state time went back")
            self._last_state_t = st
        self._posture_set = True
        if self._last_q is None:
            self._last_q = q.copy()
        else:
            self._last_q[:] = q
        if self.latched:
            return self._hold(ControllerStatus.FAULT_LATCHED, q, v, "latched fault: call reset()")
        if sp_error is not None or vals[1] != 1.0:
            why = sp_error if sp_error is not None else self.checker.setpoint(setpoint)
            if not isinstance(why, str):
                why = "setpoint rejected by the value check"
            return self._hold(ControllerStatus.INVALID_SETPOINT, q, v, why)
        stale = self.clock.check(setpoint.t)
        if stale is not None:
            return self._hold(stale[0], q, v, stale[1])
        if mon.sensor_fault:
            return self._hold(ControllerStatus.SAFE_HOLD, q, v, "force sensor implausible")
        if vals[_OVERSPEED] == 1.0 and f_meas < self.machine.s.contact_threshold:
            # a joint above 1.05 × its speed limit in free space: brake first. In contact the
            # motion may be the surface's push (a step of the table), which braking would
            # fight with the whole torque box: there the QP's soft joint limits act instead.
            return self._hold(ControllerStatus.SAFE_HOLD, q, v, "joint speed above its limit")

        # a valid tick: the laws advance (their next state becomes the current one)
        self._state[:] = self._tick_out[_STATE_AT:]
        _, _, closed, x_s, y_s, z_s, u, ref_dist, ref_speed, ref_accel, _ = vals[:_STATE_AT]
        code, f_ref, c_h, has_c_h, lost = vals[_STATE_AT : _STATE_AT + 5]
        self._tip_z = z_s
        phase = PHASES[int(code)]
        in_contact = 1.0 <= code <= 3.0
        mach = self.machine  # mirror of the kernel's phase state, for callers and diagnostics
        mach.phase, mach.f_ref, mach.lost = phase, f_ref, lost > 0.5
        mach.contact_height = c_h if has_c_h > 0.5 else None
        self.force_pi.integral = vals[_STATE_AT + _INTEGRAL]
        f_cmd = max(u, 0.0)
        t_build = time.perf_counter()
        status = ControllerStatus.CONTACT_LOST if lost > 0.5 else ControllerStatus.OK
        relaxed = False
        slack = 0.0
        if closed == 1.0 and self.closed_form:
            sol = self._closed  # x is self._x, written by the kernel: exact, no bound active
        else:
            sol = self.backend.solve(self.H, self.g, self.A_eq, self.b_eq, self.lb, self.ub)
        if not sol.success:
            # the joint limits become soft bounds (torque and force boxes stay hard)
            relaxed = True
            sol = self._soft.solve(self.H, self.g, self.A_eq, self.b_eq, self.lb, self.ub)
            slack = self._soft.max_slack
        t_solve = time.perf_counter()
        solved = sol.success and sol.x is not None
        if solved:
            if sol.x is not self._x:
                self._x[:] = sol.x
            self._eval_output()  # τ rounded and clipped to this tick's box; x finite?
            solved = self._x_ok[0] == 1.0  # not a backend claiming success with a non-finite x
        if not solved:
            self._qp_failures += 1
            if self._qp_failures > self.max_qp_failures or self.tau_prev is None:
                return self._hold(ControllerStatus.SAFE_HOLD, q, v, "QP failed repeatedly")
        active = self._active.tolist() if solved else [NAN] * len(ACTIVE_LIMITS)
        flags = mon.flags(
            phase,
            f_des,
            f_meas,
            f_ref,
            ref_dist,
            ref_speed,
            ref_accel,
            x_s,
            y_s,
            z_s,
            active[0] > 0.0 or active[1] > 0.0,
        )
        if relaxed and self._soft.slack_active:
            flags |= _SOFT
        if flags & _TIMEOUT or mon.sensor_fault:  # decided before this tick's torque is kept
            why = "approach timeout" if flags & _TIMEOUT else "force sensor"
            return self._hold(ControllerStatus.SAFE_HOLD, q, v, why, as_flag(flags))
        if not solved and self.tau_prev is not None:  # (None went to the hold above)
            out = self._emit(self.tau_prev, self._lb_tau, self._ub_tau)
            status = ControllerStatus.QP_RELAXED
        else:
            self._qp_failures = 0
            out = self._remember(self._tau_out)
            if relaxed:
                status = ControllerStatus.QP_RELAXED
        self._f_hold = f_cmd if in_contact else 0.0
        t_end = time.perf_counter()
        info = {
            "phase": phase,
            "f_ref": f_ref,
            "f_cmd": f_cmd,
            "force_error": f_ref - f_meas if in_contact else 0.0,
            "qp_force": float(self._x[self._i_qp_force]) if solved else NAN,
            "iterations": sol.iterations,
            "solve_us": sol.solve_us,
            "qp_status": sol.status,
            "relaxed": relaxed,
            "joint_slack": slack,
            "active_limits": {
                "joint": active[0],
                "torque": active[1],
                "torque_rate": active[2],
                "force_cap": active[3],
            },
            "dynamics_us": (t_dyn - t_start) * 1e6,
            "build_us": (t_build - t_dyn) * 1e6,
            "tick_us": (t_end - t_start) * 1e6,
            "safety_us": (t_end - t_solve) * 1e6,
            "tip": [x_s, y_s, z_s],
            "surface_height": c_h if has_c_h > 0.5 else NAN,
            "surface_slope": (vals[_STATE_AT + _GX], vals[_STATE_AT + _GX + 1]),
            "force_bias": mon.bias,
            "braking": False,
            "reason": "",
            "f_hold": NAN,
        }
        return ControlOutput(out, status, info, None, as_flag(flags) if flags else _NO_FLAGS)

    # ------------------------------------------------------------------ outputs
    def _remember(self, tau: np.ndarray) -> np.ndarray:
        """τ becomes τ_prev of the next tick's torque-rate box; returns a copy."""
        prev = self._tau_prev_param  # the torque limit's τ_prev parameter (a kernel input)
        if self.tau_prev is None:
            self.torque_limit.set_previous(tau)  # switches the rate box on
        else:
            prev[:] = tau  # the rate box is already on: only its centre moves
        self.tau_prev = prev
        return tau.copy()

    def _emit(self, tau: np.ndarray, lo=None, hi=None) -> np.ndarray:
        """Round to 1e-9 N·m, clip to the torque and torque-rate box (``lo``/``hi`` if this
        tick's box is already computed), remember it as τ_prev, return a copy."""
        out = self._tau_out
        if not math.isfinite(math.fsum(tau.tolist())):
            tau = self.tau_prev if self.tau_prev is not None else np.zeros(self.nv)
            lo = hi = None
        np.round(tau, TORQUE_DECIMALS, out=out)
        if lo is None:
            self.torque_limit.clip(out, self.tau_prev, out)
        else:
            np.minimum(out, hi, out=out)
            np.maximum(out, lo, out=out)
        return self._remember(out)

    def _hold(
        self,
        status: ControllerStatus,
        q,
        v,
        reason: str,
        flags: ControlFlag = ControlFlag.NONE,
    ) -> ControlOutput:
        """Safe hold (:mod:`.safe_hold`): f_hold ramped to zero at the force rate and

            τ = g(q) − D v_s − J_nᵀ (f_hold + Λ_n (k_n J_n v_s − J_n M⁻¹ D v_s)) + β Δ

        with D = ``gains.joint_damping_hold``, v_s = v clipped to 3 × the speed limit, Λ_n the
        tip's effective mass along n̂, k_n = ``gains.kc_normal`` and Δ = τ_prev − τ_hold on the
        first held tick, faded out by β: 1 → 0 over ``HOLD_FADE_S`` = 50 ms. q unknown: at the
        last valid q (no q ever: the last torque); v unknown: no damping terms. The in-plane
        path integral is cleared: it belongs to the tracking the hold interrupts.

        It was g(q) − D v_s − J_nᵀ f_hold. Entered mid-stroke (8 N, pen sliding at 60 mm/s on
        the MuJoCo mat), the contact force rose above its value at the fault although f_hold
        only ramps down, for two reasons. (1) The joint damping braking the slide projects
        onto the normal: Λ_n J_n M⁻¹ D v ≈ 1.1 N of extra push (measured on the logged states),
        hence the damping's normal part is replaced by tip damping k_n along n̂. (2) The
        instant switch drops the tangential drive that balanced friction; the soft contact
        loses ≈ 2 N within 3 ms, the pen sinks and the force overshoots (this was all of it
        when the hold got no v, as on a NaN force reading before the input check passed the
        state's valid q and v on) — hence the fade. Coriolis terms
        (h(q, v) for g(q)) change the peak by < 0.001 N. Peak force during the hold / force
        the tick before, seed 0 (``tests/reliability/test_closed_loop_faults.py``
        ``test_safe_hold_never_presses_harder_than_at_the_fault``):

            scenario                 before            tip damping only   + 50 ms fade
            sensor dropout (NaN)     8.31 N / 8.01 N   8.31 N (no v)      7.97 N (0.995)
            … with q, v passed on    –                 –                  7.99 N (0.997)
            references stale         8.75 N / 7.95 N   7.96 N             7.92 N (0.997)
            QP fails 100 ms          9.40 N / 8.00 N   7.82 N             7.98 N (0.997)

        The fade alone (joint damping kept) needs ≥ 100 ms (80 ms: 8.16 N on the QP failure);
        the tip damping with a 30 ms fade leaves 8.04 N on the dropout; 40-150 ms all pass.
        """
        self._state[_IXY] = 0.0
        hold = self._safe_hold
        try:
            self._f_hold = max(0.0, self._f_hold - self.machine.s.force_rate * self.dt)
            q_use = q if q is not None else self._last_q
            if q_use is None:
                tau = self.tau_prev if self.tau_prev is not None else np.zeros(self.nv)
                hold.sent(None)
                out = self._emit(tau)
            else:
                out = self._emit(hold.torque(q_use, v, self._f_hold, self.tau_prev))
                hold.sent(out)
        except Exception:  # even the hold must not raise
            out = self._emit(self.tau_prev if self.tau_prev is not None else np.zeros(self.nv))
            hold.sent(None)
        if self.monitor.sensor_fault:
            flags |= ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
        info: dict[str, Any] = dict.fromkeys(INFO_KEYS, NAN)
        info.update(
            phase=self.machine.phase,
            qp_status="",
            relaxed=False,
            active_limits=dict.fromkeys(ACTIVE_LIMITS, NAN),
            tip=[NAN, NAN, NAN],
            force_bias=self.monitor.bias,
            braking=hold.braking,
            reason=str(reason),
            f_hold=self._f_hold,
            surface_slope=(float(self._state[_GX]), float(self._state[_GX + 1])),
            iterations=0,
            tick_us=(time.perf_counter() - self._t_start) * 1e6,
        )
        return ControlOutput(out, status, info, None, flags)


def _is_numeric(x: object) -> bool:
    try:
        np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        return False
    return True
