"""Scenes for any arm and any SurfaceFrame; wrong robot/scene combinations are KdTransferErrors."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import SurfaceFrame
from kdtransfer.exceptions import KdTransferError, ParameterError, WorkspaceError
from kdtransfer.sim import Scenario, build_scene, simulate, true_surface

WHITEBOARD = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))


def _surface_pose(scene):
    d = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, d)
    g = scene.surface_geom
    rot = d.geom_xmat[g].reshape(3, 3)
    return d.geom_xpos[g] + scene.model.geom_size[g, 2] * rot[:, 2], rot


@pytest.mark.parametrize(
    "surface",
    [
        WHITEBOARD,
        SurfaceFrame.from_normal((0.4, -0.1, 0.05), (0.0, -np.sin(0.35), np.cos(0.35))),
        SurfaceFrame.from_points((0.3, 0.1, 0.1), (0.5, 0.15, 0.12), (0.35, 0.3, 0.2)),
    ],
    ids=["whiteboard", "tilt_about_x", "three_points"],
)
def test_surface_box_and_mat_follow_the_surface_frame(surface):
    scene = build_scene(robot=kd.robot.kinova_gen2(), surface=surface)
    top, rot = _surface_pose(scene)
    np.testing.assert_allclose(top, surface.origin, atol=1e-12)
    np.testing.assert_allclose(rot, surface.rotation, atol=1e-12)
    np.testing.assert_allclose(scene.surface.rotation, surface.rotation, atol=0)
    d = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, d)
    np.testing.assert_allclose(d.xmat[scene.surface_body].reshape(3, 3), rot, atol=1e-12)


def test_perturbations_are_relative_to_the_given_surface():
    offset, tilt = 0.004, 6.0
    scene = build_scene(surface_offset=offset, surface_tilt_deg=tilt, surface=WHITEBOARD)
    true = true_surface(offset, tilt, WHITEBOARD)
    top, rot = _surface_pose(scene)
    np.testing.assert_allclose(top, true.origin, atol=1e-12)
    np.testing.assert_allclose(rot, true.rotation, atol=1e-12)
    # tilted about the board's own y axis (world up): the normal stays horizontal
    assert true.normal[2] == pytest.approx(0.0, abs=1e-15)
    assert np.degrees(np.arccos(true.normal @ WHITEBOARD.normal)) == pytest.approx(tilt)
    assert (true.origin - WHITEBOARD.origin) @ true.normal == pytest.approx(offset)


def test_the_default_frame_keeps_the_gen2_scene():
    robot = kd.robot.kinova_gen2()
    a, b = build_scene(robot=robot).model, build_scene().model
    for field in ("body_pos", "body_quat", "geom_pos", "geom_size", "body_mass", "dof_armature"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_other_arms_scene_has_their_joints_and_the_default_surface(name):
    robot = getattr(kd.robot, name)()
    scene = build_scene(robot=robot)
    m = scene.model
    assert m.nv == m.nu == robot.nv
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert names == robot.joint_names
    np.testing.assert_allclose(_surface_pose(scene)[0], robot.default_surface().origin)
    heavy = build_scene(robot=robot, arm_mass_scale=1.5).model
    links = m.body_jntnum > 0
    np.testing.assert_allclose(heavy.body_mass[links], 1.5 * m.body_mass[links], rtol=1e-12)
    np.testing.assert_array_equal(heavy.body_mass[~links], m.body_mass[~links])


def test_a_surface_facing_down_is_refused():
    down = SurfaceFrame.from_normal((0.45, 0.0, 0.4), (0.1, 0.0, -1.0))
    with pytest.raises(ParameterError, match=r"faces down \(n·z_world = -0\.99"):
        build_scene(surface=down)
    with pytest.raises(ParameterError, match="faces down"):
        simulate(Scenario.line_drawing(force=5.0, surface=down))
    # a vertical board tilted further by the perturbation, so that it faces down: refused too
    slanted = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0), x_axis=(0, 0, 1))
    with pytest.raises(ParameterError, match="tilted surface normal"):
        build_scene(surface=slanted, surface_tilt_deg=-10.0)


def test_wrong_robot_and_scenario_combinations_are_kdtransfer_errors():
    ur5, panda = kd.robot.ur5(), kd.robot.panda()
    scn = Scenario.line_drawing(force=5.0, robot=ur5)
    with pytest.raises(ParameterError, match=r"robot=\.\.\.\) is 'panda' \(7 joints\).*'ur5'"):
        simulate(scn, robot=panda)
    ctrl = kd.control.HybridForcePositionController(kd.robot.kinova_gen2())
    with pytest.raises(ParameterError, match=r"controller was built for 'kinova_gen2'.*'panda'"):
        simulate(Scenario.line_drawing(force=5.0, robot=panda), controller=ctrl)
    ur5_ctrl = kd.control.HybridForcePositionController(ur5)
    with pytest.raises(ParameterError, match=r"built for 'ur5'.*'kinova_gen2'.*pass robot="):
        simulate(Scenario.line_drawing(force=5.0), controller=ur5_ctrl)
    far = SurfaceFrame(origin=np.array([1.5, 0.0, 0.0]))
    with pytest.raises(WorkspaceError, match=r"ur5: .*reachable workspace"):
        simulate(Scenario.line_drawing(force=5.0, robot=ur5, surface=far))
    with pytest.raises(KdTransferError, match=r"Scenario\.robot must be a kdtransfer RobotModel"):
        Scenario.line_drawing(robot="ur5")  # type: ignore[arg-type]
    with pytest.raises(KdTransferError, match=r"Scenario\.surface must be a SurfaceFrame"):
        Scenario.from_reference(kd.sim.line_reference(), surface=(0.4, 0, 0))  # type: ignore[arg-type]


def test_tool_mass_needs_a_tool_with_mass():
    ur5 = kd.robot.ur5()
    scene = build_scene(robot=ur5, tool_mass=0.2)
    assert scene.model.body_mass[scene.pen_body] == pytest.approx(0.2)
    bare = kd.robot.RobotModel(ur5.model, ur5.tip_frame, ur5.limits, ur5.damping, ur5.friction)
    with pytest.raises(ParameterError, match="tool_mass needs a tool with a mass"):
        build_scene(robot=bare, tool_mass=0.2)
