"""Issue 16's remaining start criteria in closed loop: an untold surface below the told plane
(−15° about y) and a 30 N stroke are given the time their approach and onset need
(``Scenario.approach_budget``) and are drawn; a force the torque limits cannot hold at the
surface's friction is reported (``TRACKING_DEGRADED``) while the stroke runs; nothing is NaN."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import HybridForcePositionController
from kdtransfer.control.hybrid.defaults import APPROACH_SPEED_M_S
from kdtransfer.interface.messages import ControlFlag
from kdtransfer.sim import Scenario, simulate
from kdtransfer.sim.metrics import planned_stroke
from kdtransfer.sim.result import STATUS_CODE

CORE = ("draw_completion", "force_rmse", "force_rel_rmse", "path_rmse", "path_max", "overshoot")


def test_the_approach_budget_adds_the_descent_and_the_onset_ramp() -> None:
    # the 12 cm line starts at x = −6 cm: a tilt α about y puts the true plane 6 cm · tan α
    # below the told one there (measured along the told normal), met at 10 mm/s
    for tilt in (-15.0, -10.0):
        scn = Scenario.line_drawing(force=8.0, surface_tilt_deg=tilt)
        depth = 0.06 * math.tan(math.radians(-tilt))
        assert scn.approach_budget() == pytest.approx(
            3.0 + depth / APPROACH_SPEED_M_S + 8.0 / 20.0, rel=1e-9
        )
    # a surface above the told plane at the start (+15°, +1 cm) adds no descent
    for kw in ({"surface_tilt_deg": 15.0}, {"surface_offset": 0.01}, {}):
        assert Scenario.line_drawing(force=8.0, **kw).approach_budget() == pytest.approx(3.4)
    assert Scenario.line_drawing(force=8.0, surface_offset=-0.01).approach_budget() == (
        pytest.approx(3.0 + 1.0 + 0.4)
    )
    assert Scenario.line_drawing(force=30.0).approach_budget() == pytest.approx(3.0 + 1.5)


def test_the_pen_never_starts_inside_an_untold_surface() -> None:
    # +15° about y lifts the mat 6 cm · tan 15° = 16.1 mm above the told start point: the pen
    # starts 3 mm above it instead of 1.1 mm inside; lower surfaces keep start_height
    up = Scenario.line_drawing(force=8.0, surface_tilt_deg=15.0)
    assert up.start_height_above_told() == pytest.approx(0.06 * math.tan(math.radians(15)) + 0.003)
    for kw in ({"surface_tilt_deg": 10.0}, {"surface_tilt_deg": -15.0}, {"surface_offset": 0.01}):
        assert Scenario.line_drawing(force=8.0, **kw).start_height_above_told() == 0.015
    # on the told surface a start below the clearance stays where it was asked
    assert Scenario.line_drawing(start_height=0.002).start_height_above_told() == 0.002
    res = simulate(up, seed=0)
    assert res.tip_true_surface[0, 2] == pytest.approx(0.003, abs=2e-4)  # above the real mat
    m = res.metrics
    assert m["draw_completion"] >= 0.99 and m["force_rel_rmse"] <= 0.05, m


def test_an_untold_surface_below_the_told_plane_is_reached_and_drawn() -> None:
    res = simulate(Scenario.line_drawing(force=8.0, surface_tilt_deg=-15.0), seed=0)
    m = res.metrics
    assert m["stroke_started"] == 1.0 and res.stroke_start > 3.0, res.stroke_start
    assert m["draw_completion"] >= 0.99 and m["contact_losses"] == 0, m
    assert m["force_rel_rmse"] <= 0.05, m
    assert m["velocity_violations"] == 0 and m["torque_violations"] == 0, m


def _strong(friction: float):
    robot = kd.robot.kinova_gen2()
    ctrl = HybridForcePositionController(
        robot, dt=1e-3, surface=robot.default_surface(), force_cap=40.0
    )
    scn = Scenario.line_drawing(force=30.0, friction=friction)
    return simulate(scn, controller=ctrl, seed=0, raise_on_warning=False)


def test_a_30_newton_stroke_reaches_draw_and_is_drawn() -> None:
    res = _strong(0.3)
    m = res.metrics
    assert m["stroke_started"] == 1.0 and res.stroke_start > 3.0, res.stroke_start
    assert m["draw_completion"] >= 0.99 and m["contact_losses"] == 0, m
    assert m["force_rel_rmse"] <= 0.05 and m["path_rmse"] <= 1e-3, m
    assert m["torque_violations"] == 0 and m["velocity_violations"] == 0, m
    assert all(math.isfinite(m[k]) for k in CORE), {k: m[k] for k in CORE}


def test_a_force_the_torques_cannot_hold_is_reported_during_the_stroke() -> None:
    # at μ = 0.5 the 15 N of friction of a 30 N stroke is more than the arm's torques drive
    res = _strong(0.5)
    m = res.metrics
    assert all(math.isfinite(m[k]) for k in CORE), {k: m[k] for k in CORE}
    f_ref, _, idx = planned_stroke(res)
    assert np.all(idx >= 0)
    bad = np.abs(res.contact_force[idx] - f_ref) > 0.1 * f_ref
    assert bad.sum() > 100, "the scenario no longer exceeds the arm: pick a harder one"
    reported = ((res.flags[idx] & int(ControlFlag.TRACKING_DEGRADED)) > 0) | (
        res.status[idx] != STATUS_CODE[kd.control.ControllerStatus.OK]
    )
    hits = np.flatnonzero(reported)
    assert hits.size and hits[0] < np.flatnonzero(bad)[0], "reported before the error shows"
    # every tick off by more than 10 % lies within 50 ms of a report
    gap = np.array([np.abs(hits - k).min() for k in np.flatnonzero(bad)])
    assert gap.max() <= 50, gap.max()
