"""The joint-speed promise under task sets and limits of the user's, in closed loop (MuJoCo), at
1 kHz and the Gen2's 100 Hz: the measured |v_i| stays within 1.02 × its limit (the off-nominal
harness's tolerance) on every physics tick, with the safety invariants of
:func:`kdtransfer.sim.invariants.check_episode`.

Before the rate-aware speed bound and the relaxed problem that keeps it hard, each case drove
joints far past their limits at 1 kHz (measured on the same scenarios): a pen-yaw task with
no error saturation asked a 90° turn, 2.9 × (a wrist and the base, QP_RELAXED then the safe
hold); a joint task pulling the base 1 rad away at kp 400, 4.9 × at 1 kHz and 2.0 × at 100 Hz;
the elbow held within ±0.2 rad of its start by a limit of the user's, which the 12 cm line
needs to leave, 1.26 × (the wrist). The one-tick bound let a q̈ through that the torque-rate
box could not take back in time, and the relaxed problem softened every q̈ bound at once.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import casadi as ca
import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import JointTask, default_limits, default_tasks
from kdtransfer.sim.invariants import SAFETY, check_episode
from kdtransfer.sim.off_nominal import trace_from_result

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SPEED_TOLERANCE = 1.02  # measured |v_i| / its limit (the off-nominal harness's tolerance)
RATES = (1000.0, 100.0)


def _example(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class JointPull(JointTask):
    """q̈_j* = kp (q_ref − q_j) − 2 √kp q̇_j on joint j: no saturation, the demand grows with
    the distance (a task that breaks README's rule, on purpose)."""

    rows = 1

    def __init__(self, joint: int, q_ref: float, kp: float, weight: float) -> None:
        super().__init__(weight, {"kp": 1, "q_ref": 1})
        self.joint = joint
        self.set("kp", kp)
        self.set("q_ref", q_ref)

    def expressions(self, s, p):
        A = ca.SX.zeros(1, s.nv)
        A[0, self.joint] = 1.0
        qj, vj = s.q[self.joint], s.v[self.joint]
        return A, p["kp"] * (p["q_ref"] - qj) - 2.0 * ca.sqrt(p["kp"]) * vj


def _check(robot, res, frame, ctrl, exempt: tuple[str, ...] = ()) -> float:
    """Every safety invariant but ``exempt`` holds on every tick; returns max |v_i| / limit."""
    trace = trace_from_result(
        res, frame, force_cap=ctrl.force_cap, approach_timeout=ctrl.approach_timeout
    )
    rep = check_episode(trace, robot.limits, "speed promise")
    failed = {k: v for k, v in rep.violations.items() if k in SAFETY and k not in exempt}
    assert not failed, rep.summary()
    ratio = float(np.max(np.abs(res.v) / robot.limits.velocity))
    assert ratio <= SPEED_TOLERANCE, ratio
    return ratio


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::kdtransfer.sim.StrokeNotStartedWarning")
@pytest.mark.parametrize("rate", RATES)
def test_an_unbounded_pen_yaw_task_keeps_the_joint_speeds(rate):
    """examples/whiteboard_pen_yaw.py's task with its saturation opened (e_max = 1: the error
    sin ψ itself), asked a 90° turn at kp 100 on the whiteboard."""
    wy = _example("whiteboard_pen_yaw")
    robot = kd.robot.kinova_gen2()
    board = kd.control.SurfaceFrame.from_normal(*wy.BOARD)
    dt = 1.0 / rate
    scn = kd.sim.Scenario.line_drawing(force=8.0, duration=3.0, surface=board, controller_rate=rate)
    tasks = default_tasks(robot, dt)
    tasks.append(wy.PenYawTask((0.0, 0.0, 1.0), 100.0, 20.0, 0.3, max_error=1.0))
    ctrl = kd.control.HybridForcePositionController(robot, dt, surface=board, tasks=tasks)
    res = kd.sim.simulate(scn, controller=ctrl)
    # the case is the one it claims: the pen starts a quarter turn from the wanted direction
    x_t = np.asarray(res.tip_rot)[0][:, 0]
    assert abs(float(x_t @ np.array([0.0, 0.0, 1.0]))) < 0.1
    _check(robot, res, board, ctrl)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::kdtransfer.sim.StrokeNotStartedWarning")
@pytest.mark.parametrize("rate", RATES)
def test_a_joint_task_with_a_growing_demand_keeps_the_joint_speeds(rate):
    """A joint task pulling the base 1 rad from where it starts at kp 400 (400 rad/s² asked)."""
    robot = kd.robot.kinova_gen2()
    dt = 1.0 / rate
    frame = kd.control.SurfaceFrame()
    q0 = kd.control.start_posture(robot, frame)
    pull = JointPull(0, float(q0[0]) + 1.0, 400.0, 1.0)
    ctrl = kd.control.HybridForcePositionController(
        robot, dt, tasks=[*default_tasks(robot, dt), pull]
    )
    scn = kd.sim.Scenario.line_drawing(force=8.0, duration=3.0, controller_rate=rate)
    res = kd.sim.simulate(scn, controller=ctrl)
    base = np.asarray(res.q)[:, 0]
    assert base.max() - base[0] > 0.5  # the task does pull (at the base's speed limit)
    _check(robot, res, frame, ctrl)


@pytest.mark.slow
@pytest.mark.parametrize("rate", RATES)
def test_a_user_band_the_stroke_must_leave_keeps_the_joint_speeds(rate):
    """examples/joint_centering_limit.py's band on the elbow (joint 3), ±0.2 rad around its
    start: the 12 cm line turns it by 0.43 rad, so the band conflicts with the stroke and is
    violated where the torque box cannot hold it, the speed limits are not. The true contact
    force is exempt: stopping the elbow mid-stroke presses the pen over the cap (1.3 N at
    1 kHz, README's safety section)."""
    jc = _example("joint_centering_limit")
    robot = kd.robot.kinova_gen2()
    dt = 1.0 / rate
    scn = kd.sim.Scenario.line_drawing(force=8.0, duration=3.0, controller_rate=rate)
    frame = kd.control.SurfaceFrame()
    ref = scn.resolved_reference()
    k0 = int(np.flatnonzero(ref.force > 0.0)[0])  # where the simulation starts the arm
    q_start = kd.control.start_posture(robot, frame, xy=ref.p[k0], height=scn.start_height)
    centre = float(q_start[2])
    limits = [*default_limits(robot, dt), jc.JointBandLimit(robot, 2, centre, 0.2, dt)]
    ctrl = kd.control.HybridForcePositionController(robot, dt, limits=limits)
    res = kd.sim.simulate(scn, controller=ctrl)
    elbow = np.asarray(res.q)[:, 2]
    assert abs(elbow[0] - centre) < 1e-6
    assert elbow.min() - centre < -0.19  # the band is reached
    _check(robot, res, frame, ctrl, exempt=("contact_force",))


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::kdtransfer.sim.StrokeNotStartedWarning")
@pytest.mark.xfail(
    strict=True,
    reason="found, not fixed: a user task that drives the pen into the surface presses it far "
    "over the cap (the QP's force box bounds the modelled f_n, not the surface's reaction), and "
    "the reaction then carries joints past their speed limits",
)
def test_a_joint_task_that_drives_the_pen_into_the_surface_keeps_the_joint_speeds():
    """The shoulder (joint 2) pulled 1 rad down at kp 400, 1 kHz: 55 N over the cap, 1.69 × the
    speed limit (4.1 × before the rate-aware speed bound)."""
    robot = kd.robot.kinova_gen2()
    dt = 1e-3
    frame = kd.control.SurfaceFrame()
    q0 = kd.control.start_posture(robot, frame)
    pull = JointPull(1, float(q0[1]) - 1.0, 400.0, 1.0)
    ctrl = kd.control.HybridForcePositionController(
        robot, dt, tasks=[*default_tasks(robot, dt), pull]
    )
    scn = kd.sim.Scenario.line_drawing(force=8.0, duration=3.0, controller_rate=1000.0)
    res = kd.sim.simulate(scn, controller=ctrl)
    _check(robot, res, frame, ctrl)
