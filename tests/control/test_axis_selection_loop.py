"""Per-axis selection in closed loop (MuJoCo): the limits hold on every tick, a sideways force
the contact cannot hold stays bounded, and the default selection is today's controller."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import AxisSelection, HybridForcePositionController, default_tasks
from kdtransfer.sim.invariants import check_episode
from kdtransfer.sim.off_nominal import trace_from_result
from kdtransfer.sim.result import PHASE_CODE

DT = 1e-3


def _run(selection: AxisSelection, force: float, length: float, robot=None):
    robot = robot or kd.robot.kinova_gen2()
    ctrl = HybridForcePositionController(
        robot, DT, tasks=default_tasks(robot, DT, selection=selection)
    )
    scn = kd.sim.Scenario.line_drawing(force, length=length, duration=2.0, robot=robot)
    res = kd.sim.simulate(scn, controller=ctrl)
    report = check_episode(
        trace_from_result(res, ctrl.surface, force_cap=15.0, approach_timeout=3.0),
        robot.limits,
        "selection",
    )
    return res, report


@pytest.mark.slow
@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_a_sideways_push_beyond_friction_stays_bounded_and_within_the_limits(side):
    # 10 N asked sideways at 6 N normal, μ = 0.3: at most 1.8 N is possible, the pen slides
    sel = AxisSelection(force=("n", "y"), wrench_ref=(0, -10.0 * side, 0, 0, 0, 0))
    res, report = _run(sel, 6.0, 0.04)
    assert report.ok, report.summary()
    draw = np.asarray(res.phase) == PHASE_CODE[kd.control.ContactPhase.DRAW]
    y = np.array([res.surface.to_surface(p)[1] for p in np.asarray(res.tip_pos)[draw]])
    assert side * y.max(initial=0.0) * side >= 0.0
    assert np.max(np.abs(y)) <= 2 * 0.02 + 0.005  # taken back between b and 2b (b = 2 cm)
    assert side * np.mean(y[-200:]) > 0.01  # it did push that way
    assert res.metrics["draw_completion"] >= 0.99


@pytest.mark.slow
def test_the_default_selection_is_the_default_controller():
    robot = kd.robot.kinova_gen2()
    plain = kd.sim.simulate(
        kd.sim.Scenario.line_drawing(5.0, duration=1.5),
        controller=HybridForcePositionController(robot, DT),
    )
    chosen = kd.sim.simulate(
        kd.sim.Scenario.line_drawing(5.0, duration=1.5),
        controller=HybridForcePositionController(
            robot, DT, tasks=default_tasks(robot, DT, selection=AxisSelection())
        ),
    )
    assert np.array_equal(np.asarray(plain.tau), np.asarray(chosen.tau))
