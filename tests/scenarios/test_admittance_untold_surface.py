"""The admittance controller in MuJoCo at 100 Hz on a 10° tilt it is not told about (issue 16):
with its online slope estimate the whole stroke is drawn at the force (before the estimate:
28.8 % force RMSE, ``python -m benchmarks.admittance_untold_surfaces``)."""

from __future__ import annotations

import math

import pytest

import kdtransfer as kd
from kdtransfer.control import AdmittanceController, ControlOutput
from kdtransfer.sim import Scenario, simulate

TILT_DEG = 10.0  # about the mat's y axis


class LastInfo(AdmittanceController):
    """The controller, keeping its last output."""

    def step(self, state, setpoint) -> ControlOutput:
        self.last = super().step(state, setpoint)
        return self.last


@pytest.fixture(scope="module")
def tilted():
    robot = kd.robot.kinova_gen2()
    ctrl = LastInfo(robot, dt=0.01, surface=robot.default_surface())
    scn = Scenario.line_drawing(force=8.0, controller_rate=100, surface_tilt_deg=TILT_DEG)
    return simulate(scn, controller=ctrl, seed=0), ctrl


def test_untold_tilt_is_drawn_whole_at_the_force(tilted):
    res, _ = tilted
    m = res.metrics
    assert m["draw_completion"] >= 0.99, m
    assert m["contact_losses"] == 0, m
    assert m["force_rel_rmse"] <= 0.05, m  # the issue asks ≤ 10 % at 100 Hz
    assert m["path_rmse"] <= 2e-3, m
    assert m["velocity_violations"] == 0 and m["position_violations"] == 0, m
    assert m["torque_violations"] == 0, m


def test_the_estimate_is_the_tilt_and_is_in_info(tilted):
    _, ctrl = tilted
    gx, gy = ctrl.last.info["surface_slope"]
    # the mat tilted by +θ about its y axis falls along +x in the told frame: g_x = −tan θ
    assert gx == pytest.approx(-math.tan(math.radians(TILT_DEG)), rel=0.15)
    assert abs(gy) < 0.02
    assert math.isfinite(ctrl.last.info["surface_height"])
