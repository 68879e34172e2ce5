"""The nominal 12 cm line at 5 N on other arms and other surface poses, in MuJoCo.

Pass criteria (issue "any arm, any surface pose"), each run once with seed 0: force relative
RMSE ≤ 5 %, path RMSE ≤ 1 mm, no torque, position or velocity limit violated, no MuJoCo warning,
no contact loss; and the pen stays within ``PEN_TILT_MAX_DEG`` of the surface normal while
drawing, the mat (lying on that surface) reads the force.
"""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import SurfaceFrame
from kdtransfer.sim import Scenario, simulate
from kdtransfer.sim.result import PHASE_CODE

FORCE_N = 5.0
FORCE_REL_MAX = 0.05
PATH_RMSE_MAX_M = 1e-3
PEN_TILT_MAX_DEG = 2.0
MAT_RMSE_MAX_N = 0.3  # the mat's F_r (2 % cell gain noise, 10 ms latency) against F_ref


def _tilted(deg: float) -> SurfaceFrame:
    a = np.deg2rad(deg)
    return SurfaceFrame.from_normal((0.45, 0.0, 0.0), (np.sin(a), 0.0, np.cos(a)))


CASES = {
    "gen2": lambda: {},
    "ur5": lambda: dict(robot=kd.robot.ur5()),
    "panda": lambda: dict(robot=kd.robot.panda()),
    "gen2_whiteboard": lambda: dict(
        surface=SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))
    ),
    "gen2_tilt_20": lambda: dict(surface=_tilted(20.0)),
}
_results: dict[str, kd.sim.TrialResult] = {}


def run(name: str) -> kd.sim.TrialResult:
    if name not in _results:
        kwargs = CASES[name]()
        robot = kwargs.pop("robot", None)
        scn = Scenario.line_drawing(force=FORCE_N, name=name, **kwargs)
        # the robot given to simulate (ur5) or to the scenario (panda): both routes
        if name == "ur5":
            _results[name] = simulate(scn, seed=0, robot=robot)
        else:
            _results[name] = simulate(scn.replace(robot=robot), seed=0)
    return _results[name]


@pytest.mark.parametrize("name", sorted(CASES))
def test_line_at_5_n_meets_the_criteria(name):
    res = run(name)
    m = res.metrics
    assert m["stroke_started"] == 1.0
    assert m["force_rel_rmse"] <= FORCE_REL_MAX, m["force_rel_rmse"]
    assert m["path_rmse"] <= PATH_RMSE_MAX_M, m["path_rmse"]
    for key in ("torque_violations", "position_violations", "velocity_violations"):
        assert m[key] == 0, key
    assert m["mujoco_warnings"] == 0
    assert m["contact_losses"] == 0
    assert m["mat_force_rmse"] <= MAT_RMSE_MAX_N, m["mat_force_rmse"]
    # the pen axis (tip z) stays along −n̂ of the surface the controller was told about
    draw = res.phase == PHASE_CODE[kd.control.ContactPhase.DRAW]
    pen_axis = res.tip_rot.reshape(-1, 3, 3)[draw][:, :, 2]
    cos = -(pen_axis @ res.surface.normal)
    assert np.degrees(np.arccos(np.clip(cos, -1, 1))).max() <= PEN_TILT_MAX_DEG
    # the metrics are in that surface's frame: the stroke spans 12 cm along its x axis
    xy = res.tip_surface[draw, :2]
    assert xy[:, 0].max() - xy[:, 0].min() == pytest.approx(0.12, abs=2e-3)
    assert np.abs(xy[:, 1]).max() <= 2e-3


def test_each_run_simulates_its_own_arm_and_surface():
    ur5, board = run("ur5"), run("gen2_whiteboard")
    assert ur5.q.shape[1] == 6 and run("panda").q.shape[1] == 7
    np.testing.assert_allclose(ur5.surface.origin, kd.robot.ur5().default_surface().origin)
    np.testing.assert_allclose(board.surface.normal, [-1.0, 0.0, 0.0], atol=1e-15)
    # the whiteboard pushes the pen back along −x (world): the force is horizontal
    draw = board.phase == PHASE_CODE[kd.control.ContactPhase.DRAW]
    f = board.contact_world[draw]
    assert np.median(-f[:, 0]) == pytest.approx(FORCE_N, rel=0.05)
    assert np.abs(f[:, 2]).max() < 0.5 * FORCE_N
