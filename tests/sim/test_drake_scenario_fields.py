"""What the Drake engine takes from the scenarios of the other features (any arm, any told surface,
untold tilt about any axis, untold shapes, start postures, video): honoured or refused, never
ignored."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import SurfaceFrame
from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.exceptions import UnsupportedScenarioError
from kdtransfer.sim import Scenario, StrokeNotStartedWarning, simulate
from kdtransfer.sim.drake import DrakeContact, DrakeEngine

TILTED = SurfaceFrame.from_normal((0.42, 0.05, 0.02), (0.0, -np.sin(0.2), np.cos(0.2)))


def test_drake_places_the_surface_of_a_told_frame_with_an_untold_tilt_about_x():
    scn = Scenario.line_drawing(
        surface=TILTED, surface_offset=0.002, surface_tilt_deg=6.0, surface_tilt_axis_deg=0.0
    )
    eng = DrakeEngine(scn, DrakeContact())
    want = scn.true_shape(TILTED).frame
    np.testing.assert_allclose(eng.surface.origin, want.origin, atol=1e-15)
    np.testing.assert_allclose(eng.surface.rotation, want.rotation, atol=1e-15)
    # the welded box's top face is that plane: a point 1 mm below it along the normal is inside
    inspector = eng.sg.model_inspector()
    query = eng.sg.get_query_output_port().Eval(eng.sgc)
    below = want.origin - 0.001 * want.normal
    dists = query.ComputeSignedDistanceToPoint(below, 0.01)
    d_surface = [d.distance for d in dists if inspector.GetName(d.id_G).endswith("surface")]
    assert d_surface == [pytest.approx(-0.001, abs=1e-12)]


def test_drake_starts_from_start_q():
    robot = kd.sim.default_robot()
    q0 = tuple(start_posture(robot, xy=(-0.06, 0.02), height=0.03).tolist())
    scn = Scenario.line_drawing(force=4.0, start_q=q0, approach_timeout=0.05, settle_time=0.0)
    with pytest.warns(StrokeNotStartedWarning):  # 50 ms: the pen is still 3 cm up
        res = simulate(scn, engine="drake")
    np.testing.assert_array_equal(res.q[0], q0)
    np.testing.assert_allclose(res.tip_pos[0], robot.tip_pose(np.array(q0)).translation, atol=1e-12)


def test_drake_refuses_another_arm_curved_surfaces_and_video(tmp_path):
    with pytest.raises(UnsupportedScenarioError, match=r"robot 'ur5'.*expected a KinovaGen2"):
        simulate(Scenario.line_drawing(force=5.0, robot=kd.robot.ur5()), engine="drake")
    with pytest.raises(UnsupportedScenarioError, match=r"robot 'ur5'.*expected a KinovaGen2"):
        DrakeEngine(Scenario.line_drawing(), robot=kd.robot.ur5())
    for shape in ("cylinder", "sphere"):
        scn = Scenario.line_drawing(surface_shape=shape, surface_radius=0.3)
        with pytest.raises(UnsupportedScenarioError, match=rf"surface_shape = '{shape}'"):
            simulate(scn, engine="drake")
    with pytest.raises(UnsupportedScenarioError, match=r"video.*engine='drake'.*expected None"):
        simulate(Scenario.line_drawing(), engine="drake", video=tmp_path / "run.mp4")
    assert not (tmp_path / "run.mp4").exists()


def test_drake_draws_on_a_told_tilted_surface_with_an_untold_tilt_across_the_stroke():
    scn = Scenario.line_drawing(
        force=5.0,
        length=0.04,
        duration=1.0,
        start_height=0.004,
        settle_time=0.2,
        surface=TILTED,
        surface_tilt_deg=3.0,
        surface_tilt_axis_deg=0.0,
    )
    res = simulate(scn, seed=0, engine="drake")
    m = res.metrics
    assert m["draw_completion"] == 1.0
    assert m["force_rel_rmse"] <= 0.05
    assert m["path_rmse"] <= 1e-3
    assert m["contact_losses"] == 0
    # heights are scored against the true (tilted) plane: the pen sits F/k into it, not mm off
    drawn = res.contact_force > 1.0
    assert np.abs(res.height[drawn]).max() < 2e-3
