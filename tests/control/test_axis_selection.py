"""Per-axis force/motion selection: the wrench task's law, the in-plane task's axes, the tool
axis of the tool-axis task and of the start posture, and the selection's composition."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import (
    AxisSelection,
    PenAxisTask,
    PlanePositionTask,
    SurfaceFrame,
    WrenchTask,
    default_tasks,
    evaluate_task,
    start_posture,
)
from kdtransfer.exceptions import ParameterError

ROBOT = kd.robot.kinova_gen2()
SURFACE = SURFACE_DEFAULT = ROBOT.default_surface()


@pytest.fixture(scope="module")
def posture():
    return start_posture(ROBOT, SURFACE, xy=(0.0, 0.0), height=0.0)


def _inv_mass(q, row):
    """1/λ along a spatial direction ``row`` (6,), from Pinocchio's M and tip Jacobian."""
    J = ROBOT.tip_jacobian(q)
    M = ROBOT.mass_matrix(q)
    j = row @ J
    return float(j @ np.linalg.solve(M, j))


def _wrench_decisions(w, measured=(1, 1, 1, 1, 1, 1), contact=1.0):
    return {
        "wrench": np.asarray(w, float),
        "wrench_measured": np.asarray(measured, float),
        "contact": contact,
    }


@pytest.mark.parametrize("axis, k", [("y", 1), ("x", 0), ("ry", 4)])
def test_wrench_law_feed_forward_gain_and_damping(posture, axis, k):
    v = np.linspace(-0.2, 0.3, ROBOT.nv)
    task = WrenchTask(
        (axis,), k_force=2.0, k_torque=3.0, kd=40.0, max_accel=1e3, max_angular_accel=1e3
    )
    w_ref = np.zeros(6)
    w_ref[k] = -1.5
    task.set_reference(w_ref)
    w = np.zeros(6)
    w[k] = -0.4  # the environment pushes back with less than wanted
    out = evaluate_task(task, ROBOT, posture, v, SURFACE, _wrench_decisions(w))
    row = np.zeros(6)
    row[(k // 3) * 3 + k % 3] = 1.0  # the surface is the world frame here
    gain = 3.0 if k >= 3 else 2.0
    twist = ROBOT.tip_jacobian(posture) @ v
    expected = (1.5 + gain * (-0.4 + 1.5)) * _inv_mass(posture, row) - 40.0 * twist[k]
    np.testing.assert_allclose(out["desired"], [expected], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(out["selection"], row[None, :], atol=0)
    np.testing.assert_allclose(out["error"], [-1.5 + 0.4], rtol=1e-12)


def test_wrench_law_saturates_both_ways_and_only_damps_an_unmeasured_axis(posture):
    v = np.zeros(ROBOT.nv)
    task = WrenchTask(("y",), k_force=1.0, kd=10.0, max_accel=0.5)
    for sign in (1.0, -1.0):
        task.set_reference([0, sign * 50.0, 0, 0, 0, 0])
        out = evaluate_task(task, ROBOT, posture, v, SURFACE, _wrench_decisions(np.zeros(6)))
        assert out["desired"][0] == pytest.approx(-sign * 0.5)  # push towards the wanted force
    v = np.full(ROBOT.nv, 0.1)
    twist_y = (ROBOT.tip_jacobian(posture) @ v)[1]
    off = _wrench_decisions(np.zeros(6), measured=(1, 0, 1, 0, 0, 0))
    out = evaluate_task(task, ROBOT, posture, v, SURFACE, off)
    assert out["desired"][0] == pytest.approx(-10.0 * twist_y)


def test_wrench_task_in_contact_only_is_silent_out_of_contact(posture):
    v = np.full(ROBOT.nv, 0.1)
    task = WrenchTask(("x",), in_contact_only=True, wrench_ref=(-1, 0, 0, 0, 0, 0))
    out = evaluate_task(
        task, ROBOT, posture, v, SURFACE, _wrench_decisions(np.zeros(6), contact=0.0)
    )
    assert np.all(out["selection"] == 0.0) and np.all(out["desired"] == 0.0)
    on = evaluate_task(task, ROBOT, posture, v, SURFACE, _wrench_decisions(np.zeros(6)))
    assert on["desired"][0] != 0.0


def test_wrench_task_rejects_bad_axes_and_references():
    for axes in ((), ("z",), ("x", "x")):
        with pytest.raises(ParameterError, match=r"WrenchTask\.axes"):
            WrenchTask(axes)
    with pytest.raises(ParameterError, match="wrench_ref"):
        WrenchTask(("x",), wrench_ref=(0, 0, np.nan, 0, 0, 0))


def test_plane_task_drops_a_force_axis_only_in_contact(posture):
    v = np.full(ROBOT.nv, 0.05)
    both, only_x = PlanePositionTask(100.0, 20.0), PlanePositionTask(100.0, 20.0, axes="x")
    for t in (both, only_x):
        t.set_reference(np.array([0.004, -0.003]), np.array([0.02, 0.01]), np.zeros(2))
    for contact in (0.0, 1.0):
        d = {"contact": contact}
        a = evaluate_task(both, ROBOT, posture, v, SURFACE, d)
        b = evaluate_task(only_x, ROBOT, posture, v, SURFACE, d)
        np.testing.assert_allclose(b["selection"][0], a["selection"][0])
        np.testing.assert_allclose(b["desired"][0], a["desired"][0])
        keep_y = 1.0 - contact
        np.testing.assert_allclose(b["selection"][1], keep_y * a["selection"][1], atol=1e-15)
        if contact == 0.0:
            np.testing.assert_allclose(b["desired"], a["desired"], rtol=1e-12)
        else:
            assert b["desired"][1] == 0.0
    with pytest.raises(ParameterError, match="axes"):
        PlanePositionTask(1.0, 1.0, axes="z")


@pytest.mark.parametrize("axis", ["x", "y"])
def test_tool_axis_task_and_start_posture_press_with_the_chosen_axis(axis):
    robot = kd.robot.kinova_gen2(kd.robot.PenTool(tool_axis=axis))
    assert robot.tool_axis == axis
    q = start_posture(robot, robot.default_surface(), xy=(0.0, 0.0), height=0.01)
    R = robot.tip_pose(q).rotation
    k = "xyz".index(axis)
    np.testing.assert_allclose(R[:, k], [0.0, 0.0, -1.0], atol=1e-6)  # into the table
    task = PenAxisTask(100.0, 20.0, tool_axis=axis)
    out = evaluate_task(task, robot, q, np.zeros(robot.nv), robot.default_surface())
    np.testing.assert_allclose(out["error"], 0.0, atol=1e-6)
    others = [i for i in range(3) if i != k]
    np.testing.assert_allclose(out["selection"][:, 3:], R[:, others].T, atol=1e-12)
    # the same physical pen as the z-axis frame: the pen direction is unchanged
    pen = kd.robot.kinova_gen2()
    np.testing.assert_allclose(R[:, k], pen.tip_pose(q).rotation[:, 2], atol=1e-12)
    # a tilted pen: the error is the rotation vector a_t × (−n̂)
    q2 = q.copy()
    q2[-2] += 0.1
    err = evaluate_task(task, robot, q2, np.zeros(robot.nv), robot.default_surface())["error"]
    a_t = robot.tip_pose(q2).rotation[:, k]
    np.testing.assert_allclose(err, np.cross(a_t, [0.0, 0.0, -1.0]), atol=1e-12)


def test_tool_rotation_columns_put_the_chosen_axis_into_the_surface():
    frame = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))
    for axis in ("z", "x", "y"):
        R = frame.tool_rotation(0.3, axis)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(R[:, "xyz".index(axis)], -frame.normal, atol=1e-12)
    with pytest.raises(ParameterError, match="tool_axis"):
        frame.tool_rotation(0.0, "w")


def test_selection_validates_and_composes_the_task_list():
    for bad in (
        dict(force=("x",)),
        dict(force=("n", "x", "y")),
        dict(torque=("rx",)),
        dict(torque=("rz",)),
        dict(tool_axis="w"),
        dict(force=("n", "n")),
    ):
        with pytest.raises(ParameterError, match="AxisSelection"):
            AxisSelection(**bad)
    dt = 1e-3
    tasks = default_tasks(ROBOT, dt, selection=AxisSelection(force=("n", "x"), torque=("rn",)))
    plane = next(t for t in tasks if isinstance(t, PlanePositionTask))
    wrench = [t for t in tasks if isinstance(t, WrenchTask)]
    assert plane.axes == "y" and len(wrench) == 1
    assert wrench[0].axes == ("x", "rn") and wrench[0].in_contact_only
    axis_task = next(t for t in tasks if isinstance(t, PenAxisTask))
    assert axis_task.weight > 0.0
    compliant = default_tasks(ROBOT, dt, selection=AxisSelection(torque=("rx", "ry")))
    assert next(t for t in compliant if isinstance(t, PenAxisTask)).weight == 0.0
    assert [type(t) for t in default_tasks(ROBOT, dt)] == [
        type(t) for t in default_tasks(ROBOT, dt, selection=AxisSelection())
    ]
    assert not any(isinstance(t, WrenchTask) for t in default_tasks(ROBOT, dt))


def test_saturation_counts_only_the_tracked_axis_in_contact(posture):
    v = np.zeros(ROBOT.nv)
    only_x = PlanePositionTask(100.0, 20.0, axes="x", max_error=0.012)
    p_x = ROBOT.tip_pose(posture).translation[0] - SURFACE.origin[0]
    p_y = ROBOT.tip_pose(posture).translation[1] - SURFACE.origin[1]
    # |e| = 1.8 cm > e_max over both axes, but the released y (within the band) does not count
    only_x.set_reference(np.array([0.01, p_y - 0.015]), np.zeros(2), np.zeros(2))
    out = evaluate_task(only_x, ROBOT, posture, v, SURFACE, {"contact": 1.0})
    # the y offset does not shrink the x demand: a* = Kp (x_ref − x), unsaturated
    assert out["desired"][0] == pytest.approx(100.0 * (0.01 - p_x), rel=1e-9)


@pytest.mark.parametrize("offset, expected", [(0.005, 0.0), (0.03, 0.5), (0.045, 1.0)])
def test_a_force_axis_is_taken_back_beyond_its_release_band(posture, offset, expected):
    v = np.zeros(ROBOT.nv)
    only_x = PlanePositionTask(100.0, 20.0, axes="x", release_band=0.02)
    p_y = ROBOT.tip_pose(posture).translation[1] - SURFACE.origin[1]
    only_x.set_reference(np.array([0.0, p_y + offset]), np.zeros(2), np.zeros(2))
    both = PlanePositionTask(100.0, 20.0)
    both.set_reference(np.array([0.0, p_y + offset]), np.zeros(2), np.zeros(2))
    got = evaluate_task(only_x, ROBOT, posture, v, SURFACE, {"contact": 1.0})
    ref = evaluate_task(both, ROBOT, posture, v, SURFACE, {"contact": 1.0})
    np.testing.assert_allclose(got["selection"][1], expected * ref["selection"][1], atol=1e-12)
    # (κ scales the saturated demand of the y row: compare the rows' ratio, not the values)
    out_of_contact = evaluate_task(only_x, ROBOT, posture, v, SURFACE, {"contact": 0.0})
    np.testing.assert_allclose(out_of_contact["selection"], ref["selection"], atol=1e-12)


def test_parts_that_press_with_the_tip_z_refuse_another_tool_axis():
    robot = kd.robot.kinova_gen2(kd.robot.PenTool(tool_axis="x"))
    with pytest.raises(ParameterError, match="tool_axis must be 'z' for the admittance"):
        kd.control.AdmittanceController(robot)
    from kdtransfer.exceptions import UnsupportedScenarioError
    from kdtransfer.sim.drake.engine import check_robot

    with pytest.raises(UnsupportedScenarioError, match="tool_axis = 'x'"):
        check_robot(robot)
    assert check_robot(kd.robot.kinova_gen2()).tool_axis == "z"
    with pytest.raises(ParameterError, match=r"PenTool\.tool_axis"):
        kd.robot.PenTool(tool_axis="w")


def test_the_measured_wrench_decision_rotates_a_sensor_wrench_and_falls_back_to_the_forces():
    from types import SimpleNamespace

    import casadi as ca

    from kdtransfer.control.hybrid.kernel.wrench_inputs import measured_wrench

    frame = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))
    s = SimpleNamespace(R_s=ca.SX(ca.DM(frame.rotation)))
    w_world = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    f_vec = ca.SX(ca.DM([0.5, -0.25, 7.0]))
    for has_w, has_tan in ((1.0, 0.0), (0.0, 1.0), (0.0, 0.0)):
        inputs = {
            "wrench": ca.SX(ca.DM(w_world)),
            "has_wrench": ca.SX(has_w),
            "has_tangential": ca.SX(has_tan),
        }
        out = measured_wrench(s, inputs, f_vec)
        wrench = np.asarray(ca.evalf(out["wrench"])).ravel()
        measured = np.asarray(ca.evalf(out["wrench_measured"])).ravel()
        if has_w:
            R = frame.rotation
            expected = np.concatenate([R.T @ w_world[:3], R.T @ w_world[3:]])
            np.testing.assert_allclose(wrench, expected, atol=1e-12)
            np.testing.assert_array_equal(measured, [1, 1, 1, 1, 1, 1])
        else:
            np.testing.assert_allclose(wrench, [0.5, -0.25, 7.0, 0, 0, 0], atol=1e-12)
            np.testing.assert_array_equal(measured, [has_tan, has_tan, 1, 0, 0, 0])


def test_a_state_wrench_reaches_the_kernel_and_is_cleared_when_it_is_gone(posture):
    from kdtransfer.control import RobotState, Setpoint

    dt = 1e-3

    def controller():
        task = WrenchTask(("rn",), k_torque=1.0, kd=5.0)  # acts in free space too
        return kd.control.HybridForcePositionController(
            ROBOT, dt, tasks=[*default_tasks(ROBOT, dt), task]
        )

    sp = Setpoint(p=np.zeros(2), v=np.zeros(2), a=np.zeros(2), force=0.0, t=0.0)
    plain = RobotState(q=posture.copy(), v=np.zeros(ROBOT.nv), force=0.0, t=0.0)
    sensed = RobotState(
        q=posture.copy(),
        v=np.zeros(ROBOT.nv),
        force=0.0,
        t=0.0,
        wrench=np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.5]),
    )
    a, b = controller(), controller()
    tau_plain = a.step(plain, sp).tau.copy()
    tau_sensed = b.step(sensed, sp).tau.copy()
    assert np.max(np.abs(tau_sensed - tau_plain)) > 1e-4  # the torque about n̂ acted
    b.reset()
    np.testing.assert_array_equal(b.step(plain, sp).tau, tau_plain)  # and is gone again


@pytest.mark.parametrize("axis", ["x", "y"])
def test_a_relabelled_tool_frame_is_the_same_pen_pose(axis):
    frame = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))
    T_z = kd.robot.PenTool().tip_placement().rotation
    T_a = kd.robot.PenTool(tool_axis=axis).tip_placement().rotation
    for yaw in (0.0, 0.7):
        np.testing.assert_allclose(
            frame.tool_rotation(yaw, axis), frame.tool_rotation(yaw, "z") @ T_z.T @ T_a, atol=1e-12
        )
    robot = kd.robot.kinova_gen2(kd.robot.PenTool(tool_axis=axis))
    q_a = start_posture(robot, robot.default_surface(), xy=(0.02, 0.01), height=0.01)
    q_z = start_posture(ROBOT, ROBOT.default_surface(), xy=(0.02, 0.01), height=0.01)
    np.testing.assert_allclose(q_a, q_z, atol=1e-5)


def test_torque_axis_damping_acts_on_the_surface_frame_rate(posture):
    frame = SurfaceFrame(
        origin=SURFACE.origin,
        rotation=np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    )
    v = np.linspace(0.3, -0.2, ROBOT.nv)
    task = WrenchTask(("rx",), kd=7.0)
    off = _wrench_decisions(np.zeros(6), measured=(0, 0, 1, 0, 0, 0))
    out = evaluate_task(task, ROBOT, posture, v, frame, off)
    omega = (ROBOT.tip_jacobian(posture) @ v)[3:]
    assert out["desired"][0] == pytest.approx(-7.0 * (frame.rotation.T @ omega)[0], rel=1e-9)
    np.testing.assert_allclose(out["selection"][0, 3:], frame.rotation[:, 0], atol=1e-12)


def test_a_wrench_task_evaluates_without_decisions_as_an_unmeasured_damper(posture):
    v = np.full(ROBOT.nv, 0.1)
    out = evaluate_task(WrenchTask(("y",), kd=3.0), ROBOT, posture, v, SURFACE)
    twist_y = (ROBOT.tip_jacobian(posture) @ v)[1]
    assert out["desired"][0] == pytest.approx(-3.0 * twist_y)
