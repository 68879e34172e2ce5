"""A start on a joint's stop (inside the joint-limit margin) comes back slowly: before the
slow-return rule the position bound asked for the whole way back in one tick, and the Gen2's
start 2.5 cm in front of a whiteboard (elbow 1.6 mrad from its stop) drove the wrist to 17×
its speed limit within 45 ms at 1 kHz."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control.hybrid.limits.joint_limits import POSITION_MARGIN_RAD

BOARD = kd.control.SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))


@pytest.mark.slow
@pytest.mark.parametrize("rate", [1000.0, 100.0])
def test_a_start_inside_the_joint_margin_never_overspeeds(rate):
    robot = kd.robot.kinova_gen2()
    scn = kd.sim.Scenario.line_drawing(
        force=8.0, surface=BOARD, controller_rate=rate, start_height=0.025, approach_timeout=0.6
    )
    ctrl = kd.control.HybridForcePositionController(robot, 1.0 / rate, surface=BOARD)
    res = kd.sim.simulate(scn, controller=ctrl)
    q0 = res.q[0]
    inside = (q0 > robot.limits.position_upper - POSITION_MARGIN_RAD) | (
        q0 < robot.limits.position_lower + POSITION_MARGIN_RAD
    )
    assert inside.any()  # the case is the one it claims: a joint starts within the margin
    speed = np.abs(res.v) / robot.limits.velocity
    assert speed.max() <= 1.0
    assert np.all(res.q <= robot.limits.position_upper + 1e-9)
    assert np.all(res.q >= robot.limits.position_lower - 1e-9)
    assert res.contact_force.max() <= ctrl.force_cap + 0.5
