"""Task Jacobians and drifts against finite differences; task errors have the right sign.

The tasks are CasADi expressions; ``evaluate_tip_task`` evaluates exactly the expressions the
controller compiles, from Pinocchio's data at (q, v).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from kdtransfer.control.hybrid.kernel.probe import evaluate_task as evaluate_tip_task
from kdtransfer.control.hybrid.tasks import NormalMotionTask, PenAxisTask, PlanePositionTask
from kdtransfer.interface.surface import SurfaceFrame


def _tilted_surface():
    rot = pin.rpy.rpyToMatrix(0.1, -0.05, 0.3)
    return SurfaceFrame(origin=np.array([0.45, 0.02, 0.01]), rotation=rot)


def _task_value(task, robot, q, surface):
    """The quantity whose derivative the task's Jacobian is, evaluated at q."""
    sel = evaluate_tip_task(task, robot, q, np.zeros(6), surface)["selection"]
    return sel[:, :3] @ robot.tip_pose(q).translation


def test_tip_jacobian_from_joint_jacobians_matches_pinocchio(robot, q_draw):
    """The kernel rebuilds the LOCAL_WORLD_ALIGNED tip Jacobian from data.J: check it
    against Pinocchio's getFrameJacobian through a task whose rows are the identity."""
    surface = SurfaceFrame()
    plane = PlanePositionTask(100.0, 20.0)
    rng = np.random.default_rng(4)
    for _ in range(5):
        q = q_draw + rng.normal(scale=0.3, size=6)
        ev = evaluate_tip_task(plane, robot, q, np.zeros(6), surface)
        np.testing.assert_allclose(ev["jacobian"], robot.tip_jacobian(q)[:2], atol=1e-12)


def test_linear_task_jacobians_match_finite_differences(robot, q_draw):
    surface = _tilted_surface()
    rng = np.random.default_rng(0)
    tasks = [PlanePositionTask(100.0, 20.0), NormalMotionTask(25.0, 10.0, 10.0)]
    eps = 1e-6
    for _ in range(5):
        q = q_draw + rng.normal(scale=0.1, size=6)
        v = rng.normal(scale=0.3, size=6)
        for task in tasks:
            ev = evaluate_tip_task(task, robot, q, v, surface)
            fd = np.column_stack(
                [
                    (
                        _task_value(task, robot, q + eps * e, surface)
                        - _task_value(task, robot, q - eps * e, surface)
                    )
                    / (2 * eps)
                    for e in np.eye(6)
                ]
            )
            np.testing.assert_allclose(ev["jacobian"], fd, atol=1e-7)
            # drift: d/dt (J(q(t)) v) along q(t) = q + t v
            jp = evaluate_tip_task(task, robot, q + eps * v, v, surface)["jacobian"] @ v
            jm = evaluate_tip_task(task, robot, q - eps * v, v, surface)["jacobian"] @ v
            np.testing.assert_allclose(ev["drift"], (jp - jm) / (2 * eps), atol=1e-6)


def test_pen_axis_jacobian_matches_finite_differences(robot, q_draw):
    """The axis rows are angular-velocity components along the tip x, y axes: check them
    against the finite-difference rotation rate, and the drift against d/dt of S J v."""
    surface = _tilted_surface()
    task = PenAxisTask(100.0, 20.0)
    rng = np.random.default_rng(1)
    eps = 1e-6
    for _ in range(5):
        q = q_draw + rng.normal(scale=0.1, size=6)
        v = rng.normal(scale=0.3, size=6)
        ev = evaluate_tip_task(task, robot, q, v, surface)
        sel, jac = ev["selection"], ev["jacobian"]
        for k in range(6):
            dq = np.zeros(6)
            dq[k] = eps
            rp, rm = robot.tip_pose(q + dq).rotation, robot.tip_pose(q - dq).rotation
            omega = pin.log3(rp @ rm.T) / (2 * eps)
            np.testing.assert_allclose(jac[:, k], sel[:, 3:] @ omega, atol=1e-7)
        # drift with the selection frozen at q (the task's rows are S(q) J̇ v)
        jp = sel @ robot.tip_jacobian(q + eps * v) @ v
        jm = sel @ robot.tip_jacobian(q - eps * v) @ v
        np.testing.assert_allclose(ev["drift"], (jp - jm) / (2 * eps), atol=1e-6)


def test_task_errors_point_towards_the_target(robot, q_draw):
    surface = SurfaceFrame()
    zero = np.zeros(6)
    plane = PlanePositionTask(100.0, 20.0, max_error=0.02)
    p_s = surface.rotation.T @ (robot.tip_pose(q_draw).translation - surface.origin)
    plane.set_reference(p_s[:2] + np.array([0.01, -0.005]), np.zeros(2), np.zeros(2))
    ev = evaluate_tip_task(plane, robot, q_draw, zero, surface)
    np.testing.assert_allclose(ev["error"], [0.01, -0.005], atol=1e-12)
    np.testing.assert_allclose(ev["desired"], [1.0, -0.5], atol=1e-9)
    # saturation: a 10 cm jump asks for at most kp × max_error
    plane.set_reference(p_s[:2] + np.array([0.1, 0.0]), np.zeros(2), np.zeros(2))
    ev = evaluate_tip_task(plane, robot, q_draw, zero, surface)
    np.testing.assert_allclose(ev["desired"], [100.0 * 0.02, 0.0], atol=1e-9)
    axis = PenAxisTask(100.0, 20.0)
    assert np.linalg.norm(evaluate_tip_task(axis, robot, q_draw, zero, surface)["error"]) < 1e-6
    # the normal task by the laws' decision: in free space it pulls towards z_ref (kp = 25,
    # 1 cm: 0.25 m/s²), in contact it damps and adds a_bias
    normal = NormalMotionTask(25.0, 10.0, 4.0)
    free = {"free": 1.0, "z_ref": p_s[2] + 0.01, "zdot_ref": 0.0}
    ev = evaluate_tip_task(normal, robot, q_draw, zero, surface, free)
    np.testing.assert_allclose(ev["desired"], [0.25], atol=1e-9)
    contact = {"free": 0.0, "z_ref": p_s[2] + 0.01, "a_bias": 0.7}
    np.testing.assert_allclose(
        evaluate_tip_task(normal, robot, q_draw, zero, surface, contact)["desired"],
        [0.7],
        atol=1e-12,
    )
    # out of contact a force above the cap lifts: a_bias adds to the height law there too
    escape = {**free, "a_bias": 1.5}
    np.testing.assert_allclose(
        evaluate_tip_task(normal, robot, q_draw, zero, surface, escape)["desired"],
        [0.25 + 1.5],
        atol=1e-9,
    )
