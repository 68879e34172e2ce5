"""A biased force sensor (±1 N): tared in free space, the stroke is drawn as without bias."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import RobotState

FORCE = 5.0


class BiasedSensor:
    """The controller sees the force reading plus a constant bias (N)."""

    def __init__(self, controller, bias: float) -> None:
        self.controller, self.bias = controller, bias
        self.dt = controller.dt

    @property
    def phase(self):
        return self.controller.phase

    def reset(self) -> None:
        self.controller.reset()

    def step(self, state, setpoint):
        biased = RobotState(
            state.q, state.v, float(state.force) + self.bias, state.tangential, state.t
        )
        return self.controller.step(biased, setpoint)


def _run(bias: float):
    robot = kd.robot.kinova_gen2()
    ctrl = kd.control.HybridForcePositionController(robot)
    scn = kd.sim.Scenario.line_drawing(force=FORCE, length=0.06, duration=1.0)
    res = kd.sim.simulate(scn, controller=BiasedSensor(ctrl, bias), seed=0)
    return res, ctrl


@pytest.mark.parametrize("bias", [1.0, -1.0])
def test_a_1_newton_bias_is_tared_before_contact(bias):
    res, ctrl = _run(bias)
    clean, _ = _run(0.0)
    assert ctrl.monitor.bias == pytest.approx(bias, abs=0.05)  # + the pen's inertia in free space
    m, m0 = res.metrics, clean.metrics
    assert m["contact_losses"] == 0
    assert m["force_rel_rmse"] <= max(1.1 * m0["force_rel_rmse"], m0["force_rel_rmse"] + 0.005)
    f = res.contact_force
    assert np.max(f) <= FORCE * 1.1
    assert bool(np.all(np.isfinite(res.tau)))


def test_without_the_tare_a_1_newton_bias_is_taken_for_contact(monkeypatch):
    """The reason for the tare: with it disabled the offset fakes a contact in free space."""
    from kdtransfer.control.shared import tick_monitor as honesty

    monkeypatch.setattr(honesty, "MAX_TARE_N", 0.0)
    res, _ = _run(1.0)
    m = res.metrics
    drawn = m.get("draw_completion", m["draw_time"] / 1.0)
    good = np.isfinite(m["force_rel_rmse"]) and m["force_rel_rmse"] <= 0.1 and drawn >= 0.99
    assert not good
