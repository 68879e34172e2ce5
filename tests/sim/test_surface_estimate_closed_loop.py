"""The hybrid controller's online surface estimate (control/shared/surface_law.py) in closed loop:
an untold 15° tilt is drawn at the issue-16 targets with it and not without it; the estimate is in
``info`` and ``reset()`` clears it."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import HybridForcePositionController, SurfaceEstimateSettings
from kdtransfer.control.hybrid.tick_output import INFO_KEYS
from kdtransfer.control.shared.contact_laws import STATE
from kdtransfer.sim import Scenario, simulate

TILT = 15.0


def run(settings: SurfaceEstimateSettings):
    robot = kd.robot.kinova_gen2()
    ctrl = HybridForcePositionController(
        robot, dt=1e-3, surface=robot.default_surface(), surface_estimate=settings
    )
    slopes: list[tuple[float, float]] = []
    step = ctrl.step

    def recording_step(state, sp):
        out = step(state, sp)
        assert set(out.info) == set(INFO_KEYS)
        slopes.append(out.info["surface_slope"])
        return out

    ctrl.step = recording_step  # type: ignore[method-assign]
    res = simulate(Scenario.line_drawing(force=8.0, surface_tilt_deg=TILT), controller=ctrl)
    return ctrl, res.metrics, np.array(slopes)


@pytest.fixture(scope="module")
def with_estimate():
    return run(SurfaceEstimateSettings())


def test_an_untold_tilt_is_drawn_on_the_estimated_surface(with_estimate):
    _, m, slopes = with_estimate
    assert m["draw_completion"] >= 0.99 and m["contact_losses"] == 0, m
    assert m["force_rel_rmse"] <= 0.05, m
    assert m["velocity_violations"] == 0 and m["torque_violations"] == 0, m
    # the surface descends along +x (tilt about y): g_x → −tan 15°, g_y stays ≈ 0
    # (within 0.015, 0.9°: late in the stroke the estimate drifts by about 0.01 from its
    # mid-stroke value, within 0.002 of the tilt)
    assert slopes[-1][0] == pytest.approx(-math.tan(math.radians(TILT)), abs=0.015)
    assert abs(slopes[-1][1]) < 0.01


def test_without_the_estimate_the_same_tilt_misses_the_force_target():
    _, m, slopes = run(SurfaceEstimateSettings(enabled=False))
    assert np.all(slopes == 0.0)
    assert m["force_rel_rmse"] > 0.08, m  # 12 % before the estimate (README)


def test_reset_clears_the_estimate(with_estimate):
    ctrl, _, _ = with_estimate
    gx = ctrl.kernel.state[list(STATE).index("gx")]
    assert gx != 0.0  # held after the stroke
    ctrl.reset()
    assert np.all(ctrl.kernel.state == 0.0)
