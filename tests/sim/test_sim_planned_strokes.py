"""Planned strokes drawn in closed loop: fast lines slowed for the joints, retimed letters."""

from __future__ import annotations

import numpy as np
import pytest

from kdtransfer.sim import Scenario, simulate
from kdtransfer.sim.feasibility import JointSpeedWarning
from kdtransfer.tracking import retime


def test_a_line_asked_at_the_cartesian_limit_is_slowed_and_drawn():
    # 12 cm at 0.2 m/s peak (1.125 s min-jerk): joint 3 would need ≈ 1.15× its limit
    with pytest.warns(JointSpeedWarning, match="slowed to"):
        scn = Scenario.line_drawing(length=0.12, duration=1.125)
    peak = np.linalg.norm(scn.reference.v, axis=1).max()
    assert 0.14 < peak < 0.18
    m = simulate(scn, seed=0).metrics
    assert m["velocity_violations"] == 0, m
    assert m["draw_completion"] >= 0.99 and m["path_rmse"] <= 1e-3, m


def test_a_slow_line_is_left_alone():
    scn = Scenario.line_drawing(length=0.12, duration=3.0)
    assert scn.reference.duration == pytest.approx(3.0)


LETTERS = {
    "M": np.array([[-0.02, -0.015], [-0.02, 0.015], [0.0, 0.0], [0.02, 0.015], [0.02, -0.015]]),
    "Z": np.array([[-0.015, 0.015], [0.015, 0.015], [-0.015, -0.015], [0.015, -0.015]]),
}


@pytest.mark.parametrize("name", list(LETTERS))
def test_retimed_letters_are_drawn_within_a_millimetre(name):
    p = LETTERS[name]
    ref, rep = retime(np.arange(len(p), dtype=float), p, force=5.0, timing="fastest")
    assert rep.within_limits
    m = simulate(Scenario.from_reference(ref, name=name), seed=0).metrics
    assert m["draw_completion"] >= 0.99, m
    assert m["path_rmse"] <= 1e-3 and m["contact_losses"] == 0, m
    assert m["velocity_violations"] == 0 and m["torque_violations"] == 0, m
