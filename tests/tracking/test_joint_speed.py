"""Joint-speed feasibility: the fastest tip speed the Gen2's joint speed limits allow."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.tracking import CartesianLimits, retime
from kdtransfer.tracking.joint_speed import (
    joint_speed_cap,
    joint_speed_ratio,
    max_feasible_speed,
    posture_along,
)

SURFACE = SurfaceFrame()


@pytest.fixture(scope="module")
def robot():
    return kd.sim.default_robot()


def test_ratio_matches_the_postures_finite_difference(robot):
    # with the pen's orientation held the task is square: dq/ds along the path is unique
    pts = np.array([[0.01, 0.02], [0.01 + 1e-5, 0.02]])
    qs = posture_along(robot, SURFACE, pts)
    dq_ds = (qs[1] - qs[0]) / 1e-5
    want = np.abs(dq_ds) / robot.limits.velocity
    ratio = joint_speed_ratio(robot, SURFACE, qs[0], [1.0, 0.0])
    np.testing.assert_allclose(ratio, want, rtol=1e-3, atol=1e-6)
    # and the pen is on the surface point, perpendicular to it
    pose = robot.tip_pose(qs[0])
    np.testing.assert_allclose(
        pose.translation, SURFACE.to_world(np.array([0.01, 0.02, 0.0])), atol=1e-9
    )
    np.testing.assert_allclose(pose.rotation[:, 2], -SURFACE.normal, atol=1e-9)


def test_feasible_peak_at_the_mat_centre(robot):
    q = posture_along(robot, SURFACE, np.zeros((1, 2)))[0]
    ratio = joint_speed_ratio(robot, SURFACE, q, [1.0, 0.0])
    assert int(np.argmax(ratio)) == 2  # joint 3 binds
    assert 1.08 <= 0.2 * ratio.max() <= 1.27  # 0.2 m/s asks 1.08–1.27 × its limit
    s = max_feasible_speed(robot, SURFACE, np.zeros((1, 2)), np.array([[1.0, 0.0]]))[0]
    assert s == pytest.approx(1.0 / ratio.max()) and 0.16 <= s <= 0.19
    # a free rotation about the pen never makes the joints slower
    s5 = max_feasible_speed(robot, SURFACE, np.zeros((1, 2)), np.array([[1.0, 0.0]]), yaw_free=True)
    assert s5[0] >= s - 1e-12


def test_retime_with_the_joint_speed_cap_keeps_every_joint_within_its_limit(robot):
    t = np.array([0.0, 0.6])
    p = np.array([[-0.06, 0.0], [0.06, 0.0]])
    lim = CartesianLimits(max_speed=0.2, max_acceleration=2.0, max_jerk=40.0)
    ref, rep = retime(
        t, p, limits=lim, timing="fastest", speed_cap=joint_speed_cap(robot, margin=0.9)
    )
    assert rep.status == "slowed by speed_cap" and rep.peak_speed < 0.9 * 0.19
    # joint velocities of the planned motion, by finite differences of the postures
    k = np.arange(0, len(ref.t), 10)
    qs = posture_along(robot, SURFACE, ref.p[k])
    qd = np.diff(qs, axis=0) / np.diff(ref.t[k])[:, None]
    assert np.max(np.abs(qd) / robot.limits.velocity) <= 0.9 * 1.01
    _, free = retime(t, p, limits=lim, timing="fastest")
    assert free.peak_speed > 0.19  # without the cap the same stroke would break the limits


def test_the_pipeline_keeps_its_joint_speed_margin():
    from kdtransfer.exceptions import ParameterError
    from kdtransfer.pipeline import KinodynamicTransfer

    model = KinodynamicTransfer(joint_speed_margin=0.8)
    assert KinodynamicTransfer.from_params(model.get_params()).joint_speed_margin == 0.8
    assert KinodynamicTransfer.from_params({}).joint_speed_margin == 0.9  # older model files
    with pytest.raises(ParameterError, match="joint_speed_margin"):
        KinodynamicTransfer(joint_speed_margin=1.5)._check_params()
