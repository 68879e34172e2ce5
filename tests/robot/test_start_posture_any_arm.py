"""start_posture on each arm's own model, for horizontal, tilted and vertical surfaces."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import SurfaceFrame, start_posture
from kdtransfer.control.shared.start_posture import MIN_SINGULAR_VALUE
from kdtransfer.exceptions import ParameterError, WorkspaceError

ROBOTS = {"kinova_gen2": kd.robot.kinova_gen2, "ur5": kd.robot.ur5, "panda": kd.robot.panda}


def _tilted(robot: kd.robot.RobotModel, deg: float, axis: str) -> SurfaceFrame:
    a = np.deg2rad(deg)
    n = (np.sin(a), 0.0, np.cos(a)) if axis == "y" else (0.0, -np.sin(a), np.cos(a))
    return SurfaceFrame.from_normal(robot.default_surface().origin, n)


def _check(robot, surface, q, xy=(-0.06, 0.0), height=0.015):
    assert robot.within_limits(q)
    pose = robot.tip_pose(q)
    np.testing.assert_allclose(
        pose.translation, surface.to_world(np.array([*xy, height])), atol=2e-6
    )
    np.testing.assert_allclose(pose.rotation[:, 2], -surface.normal, atol=2e-6)
    assert np.linalg.svd(robot.tip_jacobian(q), compute_uv=False).min() >= MIN_SINGULAR_VALUE


@pytest.mark.parametrize("name", sorted(ROBOTS))
@pytest.mark.parametrize("kind", ["default", "tilt_y_20", "tilt_x_20"])
def test_pen_perpendicular_within_limits_on_the_robots_own_model(name, kind):
    robot = ROBOTS[name]()
    if kind == "default":
        surface = robot.default_surface()
    else:
        surface = _tilted(robot, 20.0, kind[5])
    q = start_posture(robot, surface, xy=(-0.06, 0.0), height=0.015)
    assert q.shape == (robot.nv,)
    _check(robot, surface, q)


def test_gen2_on_a_whiteboard():
    robot = kd.robot.kinova_gen2()
    board = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))
    q = start_posture(robot, board, xy=(-0.06, 0.0), height=0.015)
    _check(robot, board, q)


def test_default_surface_is_used_when_none_is_given():
    robot = kd.robot.ur5()
    q = start_posture(robot, xy=(0.0, 0.0), height=0.02)
    _check(robot, robot.default_surface(), q, xy=(0.0, 0.0), height=0.02)


def test_unreachable_surface_raises_a_workspace_error():
    robot = kd.robot.panda()
    far = SurfaceFrame(origin=np.array([1.6, 0.0, 0.0]))
    with pytest.raises(WorkspaceError, match=r"panda: .* beyond the arm's reach"):
        start_posture(robot, far)
    # within reach, but the pen cannot stand on the table under the base: every seed fails
    under = SurfaceFrame(origin=np.array([0.0, 0.0, 0.0]))
    with pytest.raises(WorkspaceError, match=r"panda: no start posture .* Tried 8 seeds: tip"):
        start_posture(robot, under, max_iter=100)


def test_bad_arguments():
    robot = kd.robot.ur5()
    with pytest.raises(ParameterError, match=r"seed_q must be 6 finite joint angles"):
        start_posture(robot, seed_q=np.zeros(7))
    with pytest.raises(ParameterError, match="robot must be a kdtransfer RobotModel"):
        start_posture("ur5")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="surface must be a SurfaceFrame"):
        start_posture(robot, surface=(0.4, 0.0, 0.0))  # type: ignore[arg-type]


def test_an_arm_from_urdf_draws_on_its_estimated_default_surface():
    """No surface_origin given: default_surface() estimates one within reach."""
    from kdtransfer.robot.description import robot_file, robots_share_dir

    arm = kd.robot.arm_from_urdf(
        str(robot_file("xarm_description", "urdf/xarm7.urdf")),
        "link_eef",
        0.12,
        name="xarm7",
        package_dirs=(str(robots_share_dir()),),
    )
    assert arm.surface_origin is None and arm.ik_seed is None
    surface = arm.default_surface()
    assert 0.3 < surface.origin[0] < 0.7
    q = start_posture(arm, surface, xy=(-0.06, 0.0), height=0.015)
    _check(arm, surface, q)
