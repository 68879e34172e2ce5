"""Faults fire at the right time on the stroke clock and do what they say."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_standin import PressStandin

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ContactPhase
from kdtransfer.sim import Scenario, SensorSpec, simulate
from kdtransfer.sim.metrics import StrokeNotStartedWarning

T_DRAW = 0.1  # s, the stand-in reports DRAW from here on: the stroke clock starts
SCRIPT = [(0.0, ContactPhase.APPROACH), (T_DRAW, ContactPhase.DRAW)]


def run(robot, force=6.0, **fields):
    fields.setdefault("sensor", SensorSpec(noise_std=0.0, delay=0.001))
    scn = Scenario.line_drawing(duration=0.6, start_height=0.002, settle_time=0.0, **fields)
    ctrl = PressStandin(robot, force=force, phase_script=SCRIPT)
    return simulate(scn, controller=ctrl), ctrl


def window(res, start, end):
    """Ticks whose stroke time lies in [start, end)."""
    s = res.t - res.stroke_start
    return (s >= start - 1e-9) & (s < end - 1e-9)


def test_stroke_clock_starts_when_the_controller_reports_draw(robot):
    res, _ = run(robot)
    assert res.stroke_start == pytest.approx(T_DRAW)
    assert res.events == {}


def test_force_step_replaces_the_setpoint_force_from_its_time_on(robot):
    res, _ = run(robot, force_step=(0.2, 3.5))
    assert res.events["force_step"] == pytest.approx(T_DRAW + 0.2)
    after = window(res, 0.2, 0.6)
    before = res.t < T_DRAW + 0.2 - 1e-9
    assert np.all(res.setpoint_force[after] == 3.5)
    assert np.all(res.setpoint_force[before] == 8.0)


def test_stale_reference_freezes_the_setpoint_and_its_time(robot):
    res, ctrl = run(robot, stale_reference=(0.2, 0.3))
    inside = window(res, 0.2, 0.3)
    last_before = np.flatnonzero(inside)[0] - 1
    assert res.events["stale_reference"] == pytest.approx(T_DRAW + 0.2)
    assert np.all(res.setpoint_t[inside] == res.setpoint_t[last_before])
    assert np.all(res.setpoint_p[inside] == res.setpoint_p[last_before])
    outside = ~inside
    np.testing.assert_array_equal(res.setpoint_t[outside], res.t[outside])
    # the controller saw the frozen time stamps, too
    seen = np.array([c[2] for c in ctrl.calls])
    np.testing.assert_array_equal(seen, res.setpoint_t)


def test_nan_reference_makes_every_setpoint_field_nan_but_time(robot):
    res, _ = run(robot, nan_reference=(0.1, 0.15))
    inside = window(res, 0.1, 0.15)
    assert inside.sum() == 50
    assert np.isnan(res.setpoint_p[inside]).all() and np.isnan(res.setpoint_force[inside]).all()
    assert np.isfinite(res.setpoint_p[~inside]).all()
    np.testing.assert_array_equal(res.setpoint_t, res.t)


@pytest.mark.parametrize("mode", ["nan", "frozen"])
def test_sensor_dropout_gives_nan_or_the_last_reading(robot, mode):
    res, ctrl = run(robot, sensor_dropout=(0.2, 0.4), sensor_dropout_mode=mode)
    inside = window(res, 0.2, 0.4)
    first = np.flatnonzero(inside)[0]
    assert res.events["sensor_dropout"] == pytest.approx(T_DRAW + 0.2)
    seen = np.array([c[1] for c in ctrl.calls])
    if mode == "nan":
        assert np.isnan(seen[inside]).all()
        assert np.isnan(res.measured_tangential[inside]).all()
    else:
        assert np.all(seen[inside] == seen[first - 1])
        assert np.all(res.measured_tangential[inside] == res.measured_tangential[first - 1])
    assert np.isfinite(seen[~inside]).all()
    assert len(np.unique(seen[~inside][-100:])) > 1  # live again after the window


def test_surface_removed_mid_stroke(robot):
    res, _ = run(robot, surface_removed_at=0.3)
    t_rm = res.events["surface_removed"]
    assert t_rm == pytest.approx(T_DRAW + 0.3)
    f = res.contact_force
    assert f[res.t < t_rm].max() > 5.0
    assert np.all(f[res.t >= t_rm] == 0.0)
    assert res.metrics["contact_losses"] == 1
    assert res.metrics["contact_loss_time"] == pytest.approx(t_rm)
    # the pressing stand-in sinks below the old surface; the metric says how far
    assert res.metrics["overtravel"] > 0.005
    assert res.metrics["overtravel"] == pytest.approx(-res.height.min())
    assert math.isnan(res.metrics["removal_report_delay"])  # the stand-in never reports it
    assert res.mat_sum[-1] == 0.0


def test_surface_step_moves_the_surface_along_its_normal(robot):
    res, _ = run(robot, force=4.0, surface_step=(0.2, 0.002))
    t_step = res.events["surface_step"]
    assert t_step == pytest.approx(T_DRAW + 0.2)
    before = res.contact_force[(res.t > t_step - 0.05) & (res.t < t_step)].mean()
    after = res.contact_force[res.t > t_step + 0.2].mean()
    assert after > before + 0.2  # the joint PD resists being pushed up 2 mm
    # heights are measured from the moved surface: the pen's depth in the (compliant) contact
    # hardly changes while the tip itself rides up with the surface
    i_before = np.flatnonzero(res.t < t_step)[-1]
    assert abs(res.height[-1] - res.height[i_before]) < 5e-4
    assert res.tip_surface[-1, 2] - res.tip_surface[i_before, 2] > 0.0015


def test_faults_wait_for_the_stroke_to_start(robot):
    scn = Scenario.line_drawing(
        duration=0.3,
        start_height=0.002,
        approach_timeout=0.25,
        surface_removed_at=0.0,
        force_step=(0.0, 1.0),
    )
    ctrl = PressStandin(robot, force=6.0, phase_script=[(0.0, ContactPhase.APPROACH)])
    with pytest.warns(StrokeNotStartedWarning, match="contact at .* but no DRAW"):
        res = simulate(scn, controller=ctrl)
    assert math.isnan(res.stroke_start) and res.events == {}
    # the budget: approach_timeout + the onset ramp of the 8 N asked, 8 / 20 N/s
    assert res.t[-1] == pytest.approx(0.25 + 0.4)
    m = res.metrics
    assert m["stroke_started"] == 0.0 and m["stroke_failure"] == 2.0
    assert "approach budget of 0.65 s" in res.stroke_failure
    # nothing drawn: every planned tick's force error is the reference's 8 N
    assert m["draw_completion"] == 0.0 and m["force_rmse"] == pytest.approx(8.0)
    assert m["force_rel_rmse"] == pytest.approx(1.0) and math.isnan(m["draw_force_rmse"])
    assert np.all(res.ref_clock == 0.0)


def test_bad_fault_parameters_are_rejected():
    with pytest.raises(ParameterError, match="sensor_dropout"):
        Scenario(sensor_dropout=(0.3, 0.2))
    with pytest.raises(ParameterError, match="sensor_dropout_mode"):
        Scenario(sensor_dropout_mode="zero")
    with pytest.raises(ParameterError, match="stale_reference"):
        Scenario(stale_reference=(float("nan"), 1.0))
    with pytest.raises(ParameterError, match="force_step"):
        Scenario(force_step=(1.0, -2.0))
    with pytest.raises(ParameterError, match="surface_step"):
        Scenario(surface_step=(1.0, 0.5))
