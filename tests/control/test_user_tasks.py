"""Tasks and limits written outside the package: the contract, the kernel cache, run-time gains."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import (
    ControllerStatus,
    HybridForcePositionController,
    JointTask,
    Limit,
    RobotState,
    Setpoint,
    TipTask,
    default_limits,
    default_tasks,
    evaluate_task,
)
from kdtransfer.control.hybrid.kernel.graph import tick_functions
from kdtransfer.exceptions import ParameterError


class JointPD(JointTask):
    """q̈_j* = kp (q_ref − q_j) − kd q̇_j on joint ``joint``."""

    rows = 1

    def __init__(self, joint: int, q_ref: float, weight: float = 0.1) -> None:
        super().__init__(weight, {"kp": 1, "kd": 1, "q_ref": 1})
        self.joint = joint
        self.set("kp", 100.0)
        self.set("kd", 20.0)
        self.set("q_ref", q_ref)

    def error_expression(self, s, p):
        return p["q_ref"] - s.q[self.joint]

    def expressions(self, s, p):
        A = ca.SX.zeros(1, s.nv)
        A[0, self.joint] = 1.0
        return A, p["kp"] * (p["q_ref"] - s.q[self.joint]) - p["kd"] * s.v[self.joint]


class TipHeight(TipTask):
    """The tip's world height towards ``z_ref`` (m): S = [0 0 1 0 0 0]."""

    rows = 1

    def __init__(self, z_ref: float, weight: float = 0.1) -> None:
        super().__init__(weight, {"kp": 1, "z_ref": 1})
        self.set("kp", 50.0)
        self.set("z_ref", z_ref)

    def error_expression(self, s, p):
        return p["z_ref"] - s.p[2]

    def expressions(self, s, p):
        S = ca.horzcat(ca.SX.zeros(1, 2), ca.SX(1.0), ca.SX.zeros(1, 3))
        return S, p["kp"] * (p["z_ref"] - s.p[2])


class NoBound(Limit):
    """A q̈ limit far outside anything reachable (it must change nothing)."""

    block = "qdd"

    def __init__(self, nv: int) -> None:
        super().__init__({"big": 1})
        self.nv = nv
        self.set("big", 1e6)

    def bounds(self, s, p):
        return -p["big"] * ca.SX.ones(self.nv), p["big"] * ca.SX.ones(self.nv)


@pytest.fixture(scope="module")
def robot():
    return kd.robot.kinova_gen2()


@pytest.fixture(scope="module")
def q_draw(robot):
    return kd.control.start_posture(robot)


def _fd_error_jacobian(task, robot, q, surface, h=1e-6):
    cols = []
    for e in np.eye(robot.nv):
        ep = evaluate_task(task, robot, q + h * e, np.zeros(robot.nv), surface)["error"]
        em = evaluate_task(task, robot, q - h * e, np.zeros(robot.nv), surface)["error"]
        cols.append((ep - em) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("make", [lambda q: JointPD(3, q[3] + 0.1), lambda q: TipHeight(0.2)])
def test_user_task_jacobian_matches_finite_differences_of_its_error(robot, q_draw, make):
    """e = y_ref − y(q) ⇒ ∂e/∂q = −A, with A the joint-space rows the kernel compiles."""
    surface = kd.control.SurfaceFrame()
    rng = np.random.default_rng(3)
    task = make(q_draw)
    for _ in range(3):
        q = q_draw + rng.normal(scale=0.1, size=robot.nv)
        jac = evaluate_task(task, robot, q, np.zeros(robot.nv), surface)["jacobian"]
        np.testing.assert_allclose(-jac, _fd_error_jacobian(task, robot, q, surface), atol=1e-7)


def _tick(ctrl, q, v, t=0.0, force=0.0):
    state = RobotState(q=q.copy(), v=v.copy(), force=force, t=t)
    return ctrl.step(state, Setpoint(p=np.zeros(2), v=np.zeros(2), a=np.zeros(2), force=5.0, t=t))


def test_a_user_joint_task_pulls_its_joint_as_documented(robot, q_draw):
    """The QP's q̈_j moves towards the task's q̈_j* = kp (q_ref − q_j): with the reference above
    q_j the joint accelerates more positively than without the task, more with a larger
    weight, and a zero weight (set at run time, no recompilation) gives the default torques."""
    dt = 1e-3
    v = np.zeros(robot.nv)
    j = 3
    plain = HybridForcePositionController(robot, dt)
    out0 = _tick(plain, q_draw, v)
    qdd0 = plain.solution[j]
    task = JointPD(j, q_draw[j] + 0.2, weight=0.01)
    ctrl = HybridForcePositionController(robot, dt, tasks=[*default_tasks(robot, dt), task])
    _tick(ctrl, q_draw, v)
    qdd_small = ctrl.solution[j]
    ctrl.reset()
    task.set("weight", 1.0)
    kernel = ctrl.kernel._bound  # the bound compiled functions: the same after a weight change
    _tick(ctrl, q_draw, v)
    qdd_big = ctrl.solution[j]
    assert qdd0 < qdd_small < qdd_big
    ctrl.reset()
    task.set("weight", 0.0)
    out = _tick(ctrl, q_draw, v)
    assert ctrl.kernel._bound is kernel
    assert out.status is ControllerStatus.OK
    np.testing.assert_allclose(out.tau, out0.tau, atol=1e-8)


def test_the_kernel_cache_is_keyed_by_the_task_structure(robot, q_draw):
    """The same task classes and structure share one compiled kernel; a task on another
    joint (a structural attribute) gets its own."""
    dt = 1e-3
    c1 = HybridForcePositionController(
        robot, dt, tasks=[*default_tasks(robot, dt), JointPD(3, 0.0)]
    )
    c2 = HybridForcePositionController(
        robot, dt, tasks=[*default_tasks(robot, dt), JointPD(3, 1.0)]
    )
    c3 = HybridForcePositionController(
        robot, dt, tasks=[*default_tasks(robot, dt), JointPD(4, 0.0)]
    )
    f1 = tick_functions(c1.task_set, robot.nv)[1][0]
    assert tick_functions(c2.task_set, robot.nv)[1][0] is f1
    assert tick_functions(c3.task_set, robot.nv)[1][0] is not f1


def test_an_extra_limit_that_binds_nothing_changes_no_torque(robot, q_draw):
    dt = 1e-3
    rng = np.random.default_rng(5)
    plain = HybridForcePositionController(robot, dt)
    extra = HybridForcePositionController(
        robot, dt, limits=[*default_limits(robot, dt), NoBound(robot.nv)]
    )
    for k in range(20):
        q = q_draw + rng.normal(scale=0.02, size=robot.nv)
        v = rng.normal(scale=0.1, size=robot.nv)
        a, b = _tick(plain, q, v, t=k * dt), _tick(extra, q, v, t=k * dt)
        assert a.status is b.status
        np.testing.assert_array_equal(a.tau, b.tau)


def test_a_task_set_without_the_laws_inputs_is_refused(robot):
    dt = 1e-3
    tasks = [t for t in default_tasks(robot, dt) if type(t).__name__ != "PenAxisTask"]
    with pytest.raises(ParameterError, match="PenAxisTask"):
        HybridForcePositionController(robot, dt, tasks=tasks)
    limits = default_limits(robot, dt)[1:]
    with pytest.raises(ParameterError, match="JointLimit"):
        HybridForcePositionController(robot, dt, limits=limits)
    with pytest.raises(ParameterError, match="Task instances"):
        HybridForcePositionController(robot, dt, tasks=[*default_tasks(robot, dt), object()])
