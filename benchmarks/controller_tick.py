"""Controller tick time: where it goes, and how it compares with a naive implementation.

Usage:
    python -m benchmarks.controller_tick  # full run (~1 min)
    python -m benchmarks.controller_tick --quick  # shorter run (~10 s)

A nominal drawing run of the Kinova Gen2 (approach, press 8 N, 10 cm min-jerk line, release)
is recorded in closed loop on the rigid-contact plant of ``kdtransfer.sim.rigid_contact``.
Its states and setpoints are then replayed, open loop and in order, through

* ``HybridForcePositionController`` as shipped: the QP in closed form inside the kernel where
  no joint-acceleration or torque bound is active (``control/hybrid/kernel/closed_form.py``), the
  persistent
  warm-started ProxSuite object on the other ticks,
* the same controller with ``closed_form=False`` (ProxSuite on every tick), and with
  ``ProxSuiteRebuiltBackend`` and ``QpSolversBackend("proxqp")`` on every tick (what the
  persistent solver buys inside the same lean tick),
* :class:`NaiveController` below, the baseline of issue 5: the same QP, built each tick from
  fresh NumPy arrays (separate Pinocchio calls for M, h, J, J̇v; ``np.block``/``vstack``), solved
  by ``qpsolvers.solve_qp(..., solver="proxqp")`` at the same tolerance (eps_abs 1e-9).

All variants are interleaved over repetitions; each repetition is one pass of consecutive
ticks through a fresh controller, and every statistic pools all ticks of all passes (median,
p99, p99.9, max: a slow tick counts; nothing is best-of). The load average is printed with
the machine's description. The tick is split with the controller's
own ``info`` timers: dynamics (input type checks, copies into the kernel input, Pinocchio),
build (the compiled tick kernel — value checks, phases, force PI, tasks, QP assembly — and the
time-stamp checks), solve (ProxSuite update + solve; 0 on a closed-form tick, whose solve is
part of the kernel), safety (output kernel, info). The share spent in the Python interpreter is
1 − (time of the compiled kernels alone) / (tick); the kernels of a closed-form tick are
``pin.computeAllTerms`` and the controller's two CasADi functions
(``control/hybrid/kernel/graph.py``),
timed on the recorded inputs; ProxSuite's ``update`` + ``solve`` are timed too.
"""

from __future__ import annotations

import argparse
import cProfile
import gc
import io
import math
import pstats
import time
from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin
import qpsolvers
from proxsuite import proxqp

import kdtransfer as kd
from benchmarks.common import (
    DrawingRun,
    QPSequence,
    Report,
    best_of_reps,
    drawing_run,
    fmt,
    info_array,
    nominal_length,
    pct,
    recording_controller,
    replay,
)
from kdtransfer.control import (
    ContactPhase,
    ControllerStatus,
    ControlOutput,
    HybridGains,
    JointTask,
    PhaseSettings,
    SurfaceFrame,
    TouchdownSettings,
    default_tasks,
)
from kdtransfer.control.hybrid import controller as hybrid
from kdtransfer.control.hybrid import defaults as _D
from kdtransfer.control.hybrid.limits.joint_limits import (
    BRAKING_ACCELERATION_RAD_S2,
    POSITION_MARGIN_RAD,
    SPEED_MARGIN,
)
from kdtransfer.control.hybrid.limits.speed_bound import REVERSAL_SHARE
from kdtransfer.control.hybrid.solvers import (
    ProxSuiteBackend,
    ProxSuiteRebuiltBackend,
    QpSolversBackend,
)
from kdtransfer.control.hybrid.tick_output import CLOSED_FORM
from kdtransfer.control.shared import tick_monitor as _M
from kdtransfer.control.shared.contact_law_function import ContactLaws
from kdtransfer.control.shared.touchdown import landing_speed

NAME = "controller_tick"
TARGET_MEDIAN_US = 60.0  # issue 5: median dynamics + build + solve
TARGET_RATIO = 4.0  # issue 5: at least this much faster than the naive baseline
# issue 18: the default step() 1.15x faster than at the start of its speed-up, judged by the
# ratio to the naive baseline (17.83x then: benchmarks/results/controller_tick.md at f7da107)
RATIO_BEFORE, TARGET_SPEEDUP = 17.83, 1.15
PROXQP_OPTIONS = {"eps_abs": 1e-9, "eps_rel": 0.0}  # the controller's backend tolerance
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
OURS = "ours (closed form, else ProxSuite warm)"  # as shipped
OURS_QP = "ours, ProxSuite warm on every tick"  # closed_form=False
USER_1 = "ours + 1 user joint task"
USER_3 = "ours + 3 user joint tasks"
NO_ITERATIONS = {"ours + qpsolvers proxqp"}  # QpSolversBackend does not report iterations

# the controller's constants, from its module (not re-typed here)
_H = _D
REG = hybrid.REGULARISATION
UNBOUNDED = 1e5  # rad/s², the naive baseline relaxes by dropping the joint bounds
APPROACH, LIFT = _H.APPROACH_SPEED_M_S, _H.LIFT_SPEED_M_S
FRICTION_EPS = _H.FRICTION_SPEED_EPS_M_S
HEIGHT_LEAD, EXCESS_TO_ACCEL = _H.MAX_HEIGHT_LEAD_M, _H.EXCESS_FORCE_TO_ACCEL
# the controller's saturations and approach law (control/hybrid/defaults.py,
# control/shared/contact_laws.py)
MAX_XY_ERROR = min(0.02, 2.0 * _H.APPROACH_PLANE_SPEED_M_S / 30.0)  # m, at ω_xy = 30 rad/s
V_REF_MAX, A_REF_MAX = _M.CARTESIAN_SPEED_LIMIT_M_S, _M.CARTESIAN_ACCEL_LIMIT_M_S2
MAX_AXIS_ERROR = 0.03  # sin θ, PenAxisTask's default saturation
V_FAR, H_SLOW, H_FAR = (
    _H.APPROACH_FAR_SPEED_M_S,
    _H.APPROACH_SLOW_HEIGHT_M,
    _H.APPROACH_FAR_HEIGHT_M,
)
H_PRE, READY_AXIS, READY_DIST = _H.PRE_CONTACT_HEIGHT_M, _H.READY_AXIS_ERROR, _H.READY_DISTANCE_M
I_LIMIT_XY = 8.0  # m/s², PlanePositionTask's default bound on the integral's acceleration
I_BAND_XY = 0.005  # m, PlanePositionTask's default: integrate only this close to the path


class NaiveController:
    """The controller's QP, written the straightforward way: fresh arrays every tick.

    Same tasks, weights, gains, bounds and phase logic as ``HybridForcePositionController``
    (default settings, friction model "model"); the phase machine and the force PI are the
    library's compiled law function (``ContactLaws``), the tick kernel's own expressions.
    Not a safety-complete controller: invalid input only returns the previous torque.
    ``last_qp`` holds (H, g, A, b, lb, ub) of the latest tick.
    """

    def __init__(
        self,
        robot: kd.robot.RobotModel,
        dt: float = 1e-3,
        force_cap: float = 15.0,
        surface: SurfaceFrame | None = None,
        friction_coefficient: float = 0.3,
        solver: str = "proxqp",
        solver_options: dict | None = None,
    ) -> None:
        self.robot, self.dt, self.cap = robot, dt, force_cap
        self.model = robot.model
        self.data = robot.model.createData()
        self.fid = robot.tip_frame_id
        self.surface = SurfaceFrame() if surface is None else surface
        self.gains = g = HybridGains.for_period(dt)
        self.mu = friction_coefficient
        self.solver = solver
        self.options = PROXQP_OPTIONS if solver_options is None else solver_options
        self.touchdown = TouchdownSettings()
        self.machine = ContactLaws(
            PhaseSettings(), dt, g.kp_force, g.ki_force, g.force_leak, force_cap, self.touchdown
        )
        lim = robot.limits
        self.q_lo = lim.position_lower + POSITION_MARGIN_RAD
        self.q_hi = lim.position_upper - POSITION_MARGIN_RAD
        self.q_ref: np.ndarray | None = None
        self.tau_prev: np.ndarray | None = None
        self.z_target: float | None = None  # free-space height target, None in contact
        self.i_xy = np.zeros(2)  # in-plane integral of the path error, m·s
        self.last_qp: tuple[np.ndarray, ...] | None = None

    @property
    def phase(self) -> ContactPhase:
        return self.machine.phase

    def joint_bounds(
        self, q: np.ndarray, v: np.ndarray, M: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Velocity (rate-aware), position and viability bounds on q̈ (see
        control/hybrid/limits/joint_limits.py and speed_bound.py)."""
        dt, two_a = self.dt, 2.0 * BRAKING_ACCELERATION_RAD_S2
        lim = self.robot.limits
        vmax = SPEED_MARGIN * lim.velocity
        inv_delta = (np.abs(M) / (lim.torque_rate * dt)[:, None]).max(axis=0) / REVERSAL_SHARE
        up, down = (vmax - v) / dt, (vmax + v) / dt
        s_hi = 2 * up / (1 + np.sqrt(1 + 2 * np.maximum(up, 0) * inv_delta))
        s_lo = -2 * down / (1 + np.sqrt(1 + 2 * np.maximum(down, 0) * inv_delta))
        s_lo, s_hi = (
            np.where(up < 0, np.minimum(s_lo, s_hi), s_lo),
            np.where(down < 0, np.maximum(s_hi, s_lo), s_hi),
        )
        q_next = q + v * dt
        room_hi, room_lo = self.q_hi - q_next, q_next - self.q_lo
        via_hi = np.where(room_hi > 0, (np.sqrt(two_a * np.maximum(room_hi, 0)) - v) / dt, -v / dt)
        via_lo = np.where(room_lo > 0, (-np.sqrt(two_a * np.maximum(room_lo, 0)) - v) / dt, -v / dt)
        ub = np.minimum.reduce([s_hi, 2 * room_hi / dt**2, via_hi])
        lb = np.maximum.reduce([s_lo, -2 * room_lo / dt**2, via_lo])
        return np.minimum(lb, ub), ub

    def normal_acceleration(
        self,
        phase: ContactPhase,
        z: float,
        zd: float,
        u: float,
        in_contact: bool,
        ready: bool,
        f_des: float = 0.0,
    ) -> float:
        """Desired normal acceleration (m/s²): in free space a PD on a height target moving at
        the approach/lift speed (never leading the tip by more than HEIGHT_LEAD); in contact
        damping, plus a lift if the force PI asks for a negative push u."""
        g = self.gains
        if phase is ContactPhase.APPROACH or phase is ContactPhase.LIFT:
            if self.z_target is None:
                self.z_target = z
            if phase is ContactPhase.APPROACH and ready:
                blend = min(max((z - H_SLOW) / (H_FAR - H_SLOW), 0.0), 1.0)
                v_touch = float(landing_speed(z, f_des, APPROACH, self.touchdown.values()))
                v_app = v_touch + (V_FAR - v_touch) * blend
                zt = max(self.z_target - v_app * self.dt, z - HEIGHT_LEAD)
                zd_ref = -v_app
            elif phase is ContactPhase.APPROACH:  # not ready: rise to the pre-contact height
                z0 = self.z_target
                if z0 < H_PRE:
                    zt = max(min(z0 + LIFT * self.dt, H_PRE, z + HEIGHT_LEAD), z0)
                    zd_ref = LIFT
                else:
                    zt, zd_ref = z0, 0.0
            else:
                goal = self.machine.lift_height
                zt = min(self.z_target + LIFT * self.dt, goal, z + HEIGHT_LEAD)
                zt = max(zt, min(self.z_target, goal))
                zd_ref = LIFT if zt < goal else 0.0
            self.z_target = zt
            w = g.omega_normal
            return w**2 * (zt - z) + 2 * w * (zd_ref - zd)
        self.z_target = None
        bias = EXCESS_TO_ACCEL * -u if (in_contact and u < 0.0) else 0.0
        return bias - g.kc_normal * zd

    def step(self, state: Any, sp: Any) -> ControlOutput:
        q, v = np.array(state.q, dtype=float), np.array(state.v, dtype=float)
        nv = q.size
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return ControlOutput(self.tau_prev, ControllerStatus.INVALID_STATE, {})
        if self.q_ref is None:
            self.q_ref = q.copy()
        model, data, fid, g, srf = self.model, self.data, self.fid, self.gains, self.surface
        # dynamics: one Pinocchio call per quantity
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        h = np.array(pin.nonLinearEffects(model, data, q, v))
        pin.forwardKinematics(model, data, q, v, np.zeros(nv))
        pose = pin.updateFramePlacement(model, data, fid)
        drift = np.array(pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector)
        J = np.array(pin.computeFrameJacobian(model, data, q, fid, LWA))
        R, n_hat = pose.rotation, srf.normal
        p_s = srf.rotation.T @ (pose.translation - srf.origin)
        twist = J @ v
        v_s = srf.rotation.T @ twist[:3]
        # phases and force command
        f_meas = float(state.force)
        mach = self.machine
        phase = mach.update(min(float(sp.force), self.cap), f_meas, float(p_s[2]))
        in_contact = mach.in_contact
        u = mach.u  # the force PI, stepped with the phase machine
        f_cmd = max(u, 0.0)
        # tasks: rows of S (on the 6-D tip acceleration) with desired accelerations
        p_ref, v_ref, a_ref = (np.asarray(x, dtype=float) for x in (sp.p, sp.v, sp.a))
        e = p_ref - p_s[:2]
        dist = float(np.linalg.norm(e))
        if np.linalg.norm(e) > MAX_XY_ERROR:
            e = e * MAX_XY_ERROR / np.linalg.norm(e)
        if np.linalg.norm(v_ref) > V_REF_MAX:
            v_ref = v_ref * V_REF_MAX / np.linalg.norm(v_ref)
        if np.linalg.norm(a_ref) > A_REF_MAX:
            a_ref = a_ref * A_REF_MAX / np.linalg.norm(a_ref)
        w = g.omega_xy
        ki = g.omega_i_xy * w**2
        a_xy = a_ref + w**2 * e + 2 * w * (v_ref - v_s[:2]) + ki * self.i_xy
        bound = I_LIMIT_XY / max(ki, 1e-300)
        e_raw = p_ref - p_s[:2]
        if np.linalg.norm(e_raw) <= I_BAND_XY:
            self.i_xy = np.clip(self.i_xy + self.dt * e_raw, -bound, bound)
        S_xy = np.hstack([srf.rotation[:, :2].T, np.zeros((2, 3))])
        e_axis = np.cross(R[:, 2], -n_hat)
        ready = float(np.linalg.norm(e_axis)) <= READY_AXIS and dist <= READY_DIST
        f_des = min(float(sp.force), self.cap)
        a_n = self.normal_acceleration(
            phase, float(p_s[2]), float(v_s[2]), u, in_contact, ready, f_des
        )
        S_n = np.concatenate([n_hat, np.zeros(3)])[None, :]
        wa = g.omega_axis
        if np.linalg.norm(e_axis) > MAX_AXIS_ERROR:
            e_axis = e_axis * MAX_AXIS_ERROR / np.linalg.norm(e_axis)
        a_axis = R[:, :2].T @ (wa**2 * e_axis - 2 * wa * twist[3:])
        S_axis = np.hstack([np.zeros((2, 3)), R[:, :2].T])
        S = np.vstack([S_xy, S_n, S_axis])
        a_des = np.concatenate([a_xy, [a_n], a_axis]) - S @ drift
        W = np.diag([g.w_xy, g.w_xy, g.w_normal, g.w_axis, g.w_axis])
        Jt = S @ J
        wp = g.omega_posture
        qdd_post = wp**2 * (self.q_ref - q) - 2 * wp * v
        # QP: x = [q̈, τ, f_n]
        H = np.block(
            [
                [Jt.T @ W @ Jt + (g.w_posture + REG) * np.eye(nv), np.zeros((nv, nv + 1))],
                [np.zeros((nv, nv)), REG * np.eye(nv), np.zeros((nv, 1))],
                [np.zeros((1, 2 * nv)), np.array([[g.w_force + REG]])],
            ]
        )
        f_target = f_cmd if in_contact else 0.0
        gvec = np.concatenate(
            [-(Jt.T @ W @ a_des) - g.w_posture * qdd_post, np.zeros(nv), [-g.w_force * f_target]]
        )
        J_c = Jt[2].copy()
        if in_contact:
            speed = max(math.hypot(v_ref[0], v_ref[1]), FRICTION_EPS)
            J_c -= (self.mu / speed) * (v_ref[0] * Jt[0] + v_ref[1] * Jt[1])
        A = np.hstack([M, -np.eye(nv), -J_c[:, None]])
        b = -h
        qdd_lo, qdd_hi = self.joint_bounds(q, v, M)
        lim = self.robot.limits
        tau_lo, tau_hi = -lim.torque, lim.torque.copy()
        if self.tau_prev is not None:
            tau_lo = np.maximum(tau_lo, self.tau_prev - lim.torque_rate * self.dt)
            tau_hi = np.minimum(tau_hi, self.tau_prev + lim.torque_rate * self.dt)
        lb = np.concatenate([qdd_lo, tau_lo, [0.0]])
        ub = np.concatenate([qdd_hi, tau_hi, [self.cap if in_contact else 0.0]])
        self.last_qp = (H, gvec, A, b, lb, ub)
        x = qpsolvers.solve_qp(H, gvec, A=A, b=b, lb=lb, ub=ub, solver=self.solver, **self.options)
        if x is None:  # relaxed re-solve, as the controller does
            lb2, ub2 = lb.copy(), ub.copy()
            lb2[:nv], ub2[:nv] = -UNBOUNDED, UNBOUNDED
            x = qpsolvers.solve_qp(
                H, gvec, A=A, b=b, lb=lb2, ub=ub2, solver=self.solver, **self.options
            )
        tau = x[nv : 2 * nv] if x is not None else self.tau_prev
        tau = np.clip(tau, tau_lo, tau_hi)
        self.tau_prev = tau.copy()
        return ControlOutput(tau, ControllerStatus.OK, {"phase": phase})


# --------------------------------------------------------------------------- measurements
def record(quick: bool, ticks: int | None) -> tuple[kd.robot.RobotModel, DrawingRun]:
    robot = kd.robot.kinova_gen2()
    q0 = kd.control.start_posture(robot, xy=(-0.06, 0.0), height=0.003)
    n, duration = nominal_length(quick, ticks)
    ctrl = recording_controller(robot)
    run = drawing_run(robot, q0, ctrl, force=8.0, duration=duration, ticks=n)
    return robot, run


def make_variants(robot: kd.robot.RobotModel) -> dict[str, Any]:
    """Factories of the controllers compared (fresh object for every repetition)."""
    n, nv = 2 * robot.nv + 1, robot.nv
    Ctrl = kd.control.HybridForcePositionController
    return {
        OURS: lambda: Ctrl(robot),
        OURS_QP: lambda: Ctrl(robot, closed_form=False),
        "ours + ProxSuite rebuilt": lambda: Ctrl(
            robot, backend=ProxSuiteRebuiltBackend(n, nv), closed_form=False
        ),
        "ours + qpsolvers proxqp": lambda: Ctrl(
            robot,
            backend=QpSolversBackend(n, nv, "proxqp", **PROXQP_OPTIONS),
            closed_form=False,
        ),
        "naive baseline": lambda: NaiveController(robot),
        USER_1: lambda: Ctrl(robot, tasks=[*default_tasks(robot, 1e-3), *_user_tasks(robot, 1)]),
        USER_3: lambda: Ctrl(robot, tasks=[*default_tasks(robot, 1e-3), *_user_tasks(robot, 3)]),
    }


class _JointHold(JointTask):
    """A user task (as a user would write one): q̈_j* = kp (q_ref − q_j) − kd q̇_j, tiny weight."""

    rows = 1

    def __init__(self, joint: int, q_ref: float) -> None:
        super().__init__(1e-6, {"kp": 1, "kd": 1, "q_ref": 1})
        self.joint = joint
        self.set("kp", 25.0)
        self.set("kd", 10.0)
        self.set("q_ref", q_ref)

    def expressions(self, s: Any, p: Any) -> Any:
        A = ca.SX.zeros(1, s.nv)
        A[0, self.joint] = 1.0
        return A, p["kp"] * (p["q_ref"] - s.q[self.joint]) - p["kd"] * s.v[self.joint]


def _user_tasks(robot: kd.robot.RobotModel, k: int, first_joint: int = 0) -> list[JointTask]:
    q0 = kd.control.start_posture(robot)
    return [_JointHold(j, float(q0[j])) for j in range(first_joint, first_joint + k)]


def compile_time(robot: kd.robot.RobotModel) -> dict[str, float]:
    """Seconds to build a controller whose task set is new to this machine (graph, C code,
    compiler, load; an empty kernel cache directory), and again once it is cached."""
    import os
    import tempfile

    old = os.environ.get("KDTRANSFER_CACHE_DIR")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["KDTRANSFER_CACHE_DIR"] = tmp
        try:
            tasks = lambda: [*default_tasks(robot, 1e-3), *_user_tasks(robot, 2, first_joint=4)]  # noqa: E731
            t0 = time.perf_counter()
            kd.control.HybridForcePositionController(robot, tasks=tasks())
            t1 = time.perf_counter()
            kd.control.HybridForcePositionController(robot, tasks=tasks())
            t2 = time.perf_counter()
        finally:
            if old is None:
                os.environ.pop("KDTRANSFER_CACHE_DIR", None)
            else:
                os.environ["KDTRANSFER_CACHE_DIR"] = old
    return {"first": t1 - t0, "cached": t2 - t1}


def measure(run: DrawingRun, factories: dict[str, Any], reps: int) -> dict[str, dict]:
    """Interleaved replays (each a fresh controller and one pass of consecutive ticks); the
    statistics pool every tick of every pass (no best-of selection: a slow tick counts)."""
    walls = {k: [] for k in factories}
    infos = {k: [] for k in factories}
    cpu = {k: [] for k in factories}
    names = list(factories)
    for rep in range(reps):
        order = names[rep % len(names) :] + names[: rep % len(names)]
        for name in order:
            ctrl = factories[name]()
            gc.disable()
            c0 = time.thread_time()
            try:
                w, inf = replay(ctrl, run)
            finally:
                c1 = time.thread_time()
                gc.enable()
            cpu[name].append((c1 - c0) / len(w) * 1e6)
            walls[name].append(np.asarray(w))
            infos[name].extend(inf)
    out = {}
    for name in names:
        chosen = infos[name]
        comp = {
            key: info_array(chosen, key)
            for key in ("dynamics_us", "build_us", "solve_us", "safety_us", "tick_us", "iterations")
        }
        comp["closed_form"] = np.array([i.get("qp_status") == CLOSED_FORM for i in chosen])
        comp["wall_us"] = np.concatenate(walls[name])
        comp["core_us"] = comp["dynamics_us"] + comp["build_us"] + comp["solve_us"]
        comp["cpu_mean_us"] = float(np.median(cpu[name]))  # CPU time of a replay / ticks
        out[name] = comp
    return out


def naive_agreement(robot: kd.robot.RobotModel, run: DrawingRun, ticks: int = 1500) -> dict:
    """Largest differences between the naive baseline's QP and the controller's recorded QP
    over the first ``ticks`` ticks: (H, g, A, b) relative to their size, and the bounds (which
    depend on τ_prev, i.e. on each controller's own solver, to ~1e-9)."""
    naive = NaiveController(robot)
    worst = {"H, g, A, b": 0.0, "bounds": 0.0, "tau": 0.0}
    for k, (st, sp) in enumerate(zip(run.states[:ticks], run.setpoints[:ticks], strict=True)):
        out = naive.step(st, sp)
        ref = run.qps.problem(k)
        for mine, theirs in zip(naive.last_qp[:4], ref[:4], strict=True):
            d = float(np.abs(mine - theirs).max() / (1.0 + np.abs(theirs).max()))
            worst["H, g, A, b"] = max(worst["H, g, A, b"], d)
        for mine, theirs in zip(naive.last_qp[4:], ref[4:], strict=True):
            worst["bounds"] = max(worst["bounds"], float(np.abs(mine - theirs).max()))
        worst["tau"] = max(worst["tau"], float(np.abs(out.tau - run.tau[k]).max()))
    return worst


def native_kernels(
    robot: kd.robot.RobotModel, run: DrawingRun, qps: QPSequence, reps: int
) -> dict[str, float]:
    """Median µs of the compiled kernels alone on the recorded inputs: Pinocchio, ProxSuite
    (wall time of update and solve, and ProxSuite's own ``solve_time``) and the controller's
    three CasADi kernels (re-evaluated on each tick's inputs right after the tick)."""
    model, data = robot.model, robot.model.createData()
    clock = time.perf_counter
    t_pin = np.full((reps, len(run.states)), np.nan)
    n, m = qps.n, qps.n_eq
    t_up = np.full((reps, len(qps)), np.nan)
    t_sol = np.full((reps, len(qps)), np.nan)
    t_own = np.full((reps, len(qps)), np.nan)
    t_cas = np.full((reps, len(run.states)), np.nan)
    for rep in range(reps):
        gc.disable()
        for k, st in enumerate(run.states):
            t0 = clock()
            pin.computeAllTerms(model, data, st.q, st.v)
            t_pin[rep, k] = clock() - t0
        qp = ProxSuiteBackend(n, m)._qp  # a fresh QP object with the backend's settings
        s = qp.settings
        s.compute_timings = True
        H, g, A, b, lb, ub = qps.problem(0)
        qp.init(H, g, A, b, None, None, None, l_box=lb, u_box=ub)
        qp.solve()
        s.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        for i in range(1, len(qps)):
            H, g, A, b, lb, ub = qps.problem(i)
            t0 = clock()
            qp.update(H=H, g=g, A=A, b=b, l_box=lb, u_box=ub, update_preconditioner=False)
            t1 = clock()
            qp.solve()
            t2 = clock()
            t_up[rep, i], t_sol[rep, i] = t1 - t0, t2 - t1
            t_own[rep, i] = qp.results.info.solve_time * 1e-6
        ctrl = kd.control.HybridForcePositionController(robot)
        for k, (st, sp) in enumerate(zip(run.states, run.setpoints, strict=True)):
            ctrl.step(st, sp)
            t0 = clock()
            ctrl._eval_tick()
            ctrl._eval_output()
            t_cas[rep, k] = clock() - t0
        gc.enable()

    def best(a: np.ndarray) -> float:
        return float(np.nanmedian(best_of_reps(a))) * 1e6

    return {
        "pin": best(t_pin),
        "update": best(t_up),
        "solve": best(t_sol),
        "solve_own": best(t_own),
        "casadi": best(t_cas),
    }


def tick_pieces(robot: kd.robot.RobotModel, run: DrawingRun, n: int = 2000) -> list[list[str]]:
    """The pieces of one tick timed alone (median of ``n`` calls, µs), on the state of the
    first DRAW tick of the run (in contact: the friction model and force bounds are active).
    The controller is brought there by replaying the run; the pieces then repeat that tick.
    Timed alone, pieces run faster than inside a tick (warm caches)."""
    ctrl = kd.control.HybridForcePositionController(robot)
    k_draw = next(
        (i for i, p in enumerate(run.phase) if p is ContactPhase.DRAW), len(run.phase) - 1
    )  # a run too short to draw: its last tick
    for st, sp in zip(run.states[: k_draw + 1], run.setpoints[: k_draw + 1], strict=True):
        ctrl.step(st, sp)
    st, sp = run.states[k_draw], run.setpoints[k_draw]
    q, v = st.q, st.v
    model, data = robot.model, robot.data
    g_ = ctrl.gains
    laws = ContactLaws(
        PhaseSettings(), 1e-3, g_.kp_force, g_.ki_force, g_.force_leak, ctrl.force_cap
    )
    for _ in range(PhaseSettings().debounce + 1):  # into contact: the update ramps and checks
        laws.update(8.0, 8.0, 0.0)
    H, g, A, b, lb, ub = ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub

    pieces = [
        (
            "load state + setpoint (type/shape checks, copy into the input)",
            lambda: ctrl._load(st, sp),
        ),
        ("pin.computeAllTerms", lambda: pin.computeAllTerms(model, data, q, v)),
        ("kernel: tick (checks, phases, PI, tasks, bounds → QP buffers)", ctrl._eval_tick),
        (
            "backend.solve (ProxSuite, warm, same QP again)",
            lambda: ctrl.backend.solve(H, g, A, b, lb, ub),
        ),
        ("kernel: output (round, clip, finite)", ctrl._eval_output),
        (
            "(reference) ContactLaws.update: phases + PI, compiled, from Python",
            lambda: laws.update(8.0, 7.9, 0.0),
        ),
    ]
    rows = []
    clock = time.perf_counter
    for label, fn in pieces:
        ts = np.empty(n)
        gc.disable()
        for i in range(n):
            t0 = clock()
            fn()
            ts[i] = clock() - t0
        gc.enable()
        rows.append([label, fmt(float(np.median(ts)) * 1e6, 2)])
    return rows


def profile_top(robot: kd.robot.RobotModel, run: DrawingRun, top: int) -> list[list[str]]:
    """cProfile of one replay through the shipped controller: own time per call (inflated by
    the profiler's per-call overhead; use it for ranking, not absolute numbers)."""
    ctrl = kd.control.HybridForcePositionController(robot)
    prof = cProfile.Profile()
    prof.enable()
    replay(ctrl, run)
    prof.disable()
    stats = pstats.Stats(prof, stream=io.StringIO())
    ticks = len(run.states)
    rows = []
    entries = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)
    total = sum(v[2] for _, v in entries)
    for (file, line, func), (_, ncalls, tottime, _, _) in entries[:top]:
        where = f"{file.rsplit('/', 1)[-1]}:{line}" if line else "built-in"
        rows.append(
            [
                func[:48],
                where,
                fmt(ncalls / ticks, 1),
                fmt(tottime / ticks * 1e6, 2),
                fmt(100 * tottime / total, 1),
            ]
        )
    return rows


def verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="shorter run, fewer repetitions")
    p.add_argument("--reps", type=int, default=None, help="repetitions (default 5, quick 2)")
    p.add_argument("--ticks", type=int, default=None, help="ticks of the recorded run")
    p.add_argument("--profile", type=int, default=None, help="cProfile rows (default 15, quick 0)")
    p.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse(argv)
    reps = args.reps or (2 if args.quick else 5)
    report = Report(NAME, "Controller tick: breakdown and ratio against a naive baseline", argv)
    robot, run = record(args.quick, args.ticks)
    s = run.summary(8.0)
    report.note(
        f"Recorded run: Kinova Gen2, {len(run.states)} ticks at 1 kHz (rigid-contact plant), "
        f"DRAW ticks {s['draw_ticks']}, mean force in DRAW {fmt(s['force_mean'], 2)} N, "
        f"x-tracking RMSE {fmt(s.get('path_rmse', math.nan) * 1e3, 3)} mm. QP: "
        f"{run.qps.n} variables, {run.qps.n_eq} equalities, {run.qps.n} bounds. "
        f"{reps} interleaved passes of consecutive ticks per variant, pooled."
    )
    agree = naive_agreement(robot, run)
    report.note(
        "The naive baseline builds the controller's QP: largest difference over the first "
        f"1500 ticks {agree['H, g, A, b']:.1e} (H, g, A, b, relative), {agree['bounds']:.1e} "
        f"(bounds, via τ_prev), torques {agree['tau']:.1e} N·m."
    )
    res = measure(run, make_variants(robot), reps)
    ours, base = res[OURS], res["naive baseline"]

    rows = []
    tick_med = np.median(ours["tick_us"])
    for label, key in (
        ("dynamics (input type checks + Pinocchio)", "dynamics_us"),
        ("build (compiled tick kernel: checks, phases, PI, tasks, QP)", "build_us"),
        ("solve (ProxSuite update + solve; 0 on closed-form ticks)", "solve_us"),
        ("safety (clip, info)", "safety_us"),
        ("tick (info['tick_us'])", "tick_us"),
        ("step() wall time, caller's view", "wall_us"),
    ):
        x = ours[key]
        rows.append(
            [
                label,
                fmt(pct(x, 50)),
                fmt(pct(x, 99)),
                fmt(pct(x, 99.9)),
                fmt(float(np.nanmax(x))),
                fmt(float(np.mean(x))),
                fmt(100 * np.mean(x) / np.mean(ours["tick_us"])),
            ]
        )
    report.table(
        "Tick breakdown of the shipped controller (µs, all consecutive ticks of all passes)",
        ["part", "p50", "p99", "p99.9", "max", "mean", "share of tick %"],
        rows,
    )

    kern = native_kernels(robot, run, run.qps, reps)
    native = kern["pin"] + kern["casadi"]  # a closed-form tick calls these two
    report.table(
        "Compiled kernels alone on the same inputs (median µs) and the Python share of a "
        "closed-form tick (ProxSuite runs only on ticks with an active q̈/τ bound, or with "
        "closed_form=False)",
        ["kernel", "median µs"],
        [
            ["pin.computeAllTerms", fmt(kern["pin"])],
            ["CasADi tick kernels (tick incl. closed form + output)", fmt(kern["casadi"])],
            ["sum of the compiled kernels of a closed-form tick", fmt(native)],
            ["tick median (as shipped)", fmt(tick_med)],
            [
                "share spent in Python (interpreter + small NumPy calls) %",
                fmt(100 * (1 - native / tick_med)),
            ],
            ["ProxSuite update (6 arrays), when called", fmt(kern["update"])],
            ["ProxSuite solve (warm), when called", fmt(kern["solve"])],
            ["  of which ProxSuite's own solve_time", fmt(kern["solve_own"])],
        ],
    )

    vrows = []
    base_wall = float(np.median(base["wall_us"]))
    for name, r in res.items():
        it = r["iterations"][np.isfinite(r["iterations"])]
        if name in NO_ITERATIONS:
            it = it[:0]
        core = r["core_us"] if np.isfinite(r["core_us"]).any() else r["wall_us"]
        vrows.append(
            [
                name,
                fmt(pct(core, 50)),
                fmt(pct(core, 99)),
                fmt(pct(r["wall_us"], 50)),
                fmt(pct(r["wall_us"], 99)),
                fmt(pct(r["solve_us"], 50)),
                fmt(float(it.mean())) if it.size else "–",
                fmt(float(it.max())) if it.size else "–",
                fmt(r["cpu_mean_us"]),
                fmt(base_wall / pct(r["wall_us"], 50), 2),
            ]
        )
    report.table(
        "Variants on the same ticks (µs; dyn+build+solve from info; the naive baseline has no "
        "inner timers, its column is the wall time)",
        [
            "variant",
            "dyn+build+solve p50",
            "p99",
            "step wall p50",
            "step wall p99",
            "solve p50",
            "iters mean",
            "iters max",
            "CPU µs/tick (mean)",
            "baseline / variant (wall p50)",
        ],
        vrows,
    )

    core_med = pct(ours["core_us"], 50)
    wall_med = pct(ours["wall_us"], 50)
    ratio = base_wall / wall_med
    it = res[OURS_QP]["iterations"]
    it = it[np.isfinite(it)]
    n_closed, n_ticks = int(np.sum(ours["closed_form"])), len(ours["closed_form"])
    cold = res["ours + ProxSuite rebuilt"]["iterations"]
    cold = cold[np.isfinite(cold)]
    report.table(
        "Issue 5 targets",
        ["target", "measured", "verdict"],
        [
            [
                f"median dynamics + build + solve ≤ {TARGET_MEDIAN_US:.0f} µs",
                f"{fmt(core_med)} µs",
                verdict(core_med <= TARGET_MEDIAN_US),
            ],
            [
                f"median full step() ≤ {TARGET_MEDIAN_US:.0f} µs (stricter)",
                f"{fmt(wall_med)} µs",
                verdict(wall_med <= TARGET_MEDIAN_US),
            ],
            [
                f"≥ {TARGET_RATIO:.0f}× faster than the naive baseline (step wall p50)",
                f"{fmt(ratio, 2)}×",
                verdict(ratio >= TARGET_RATIO),
            ],
            [
                "ticks solved in closed form (the rest: ProxSuite)",
                f"{n_closed} of {n_ticks} ({fmt(100 * n_closed / n_ticks, 2)} %)",
                "–",
            ],
            [
                "warm-start iterations mean / p99 / max with ProxSuite on every tick "
                "(cold rebuilt: mean / max)",
                f"{fmt(float(it.mean()), 2)} / {fmt(pct(it, 99))} / {fmt(float(it.max()))} "
                f"({fmt(float(cold.mean()), 2)} / {fmt(float(cold.max()))})",
                "–",
            ],
        ],
    )
    ours_p50 = pct(ours["wall_us"], 50)
    per_task = [
        (pct(res[name]["wall_us"], 50) - ours_p50) / k for name, k in ((USER_1, 1), (USER_3, 3))
    ]
    comp = compile_time(robot)
    report.table(
        "User tasks (issue 18): extra step() wall time per added joint task (p50 difference "
        "over the shipped controller in the same passes, divided by the number of tasks) and "
        "the construction time of a controller with a task set new to this machine",
        ["measure", "value", "target", "verdict"],
        [
            ["per task, 1 user task (µs)", fmt(per_task[0], 2), "≤ 2", verdict(per_task[0] <= 2)],
            ["per task, 3 user tasks (µs)", fmt(per_task[1], 2), "≤ 2", verdict(per_task[1] <= 2)],
            ["first build: graph, C, compile, load (s)", fmt(comp["first"], 2), "≤ 2",
             verdict(comp["first"] <= 2)],
            ["second build, cached (s)", fmt(comp["cached"], 3), "–", "–"],
        ],
    )  # fmt: skip
    report.table(
        "Pieces of the tick timed alone (median µs over 2000 calls, first DRAW tick; in_contact)",
        ["piece", "median µs"],
        tick_pieces(robot, run),
    )
    target = RATIO_BEFORE * TARGET_SPEEDUP
    report.table(
        "Tick speed-up (issue 18): the default step()'s ratio to the naive baseline (wall p50) "
        f"against {RATIO_BEFORE}× before it (at f7da107, load average 0.9)",
        ["measure", "value", "target", "verdict"],
        [
            [
                "baseline / default step() (wall p50)",
                f"{fmt(ratio, 2)}×",
                f"≥ {fmt(target, 1)}× ({TARGET_SPEEDUP} × {RATIO_BEFORE})",
                verdict(ratio >= target),
            ],
            ["speed-up over f7da107 by this ratio", f"{fmt(ratio / RATIO_BEFORE, 2)}×", "–", "–"],
        ],
    )
    n_prof = args.profile if args.profile is not None else (0 if args.quick else 15)
    if n_prof > 0:
        report.table(
            "cProfile of one replay: own time per tick by function (profiler overhead inflates "
            "small calls; for ranking)",
            ["function", "where", "calls/tick", "own µs/tick", "% of profiled"],
            profile_top(robot, run, n_prof),
        )
    report.write(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
