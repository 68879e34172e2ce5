"""Issue 15 in MuJoCo for the admittance controller (100 Hz, through the velocity servo): the
repros, off-nominal starts, a fast reference, force requests above the cap, a biased and a
sign-flipped force sensor, a stiff surface — limits held on every tick after the first 20 ms,
the true contact force under the cap + 0.5 N and the flags honest; the clean run raises none.
"""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import AdmittanceController, ControlFlag, ControllerStatus
from kdtransfer.control.admittance.limits import TIP_SPEED_LIMIT
from kdtransfer.sim import Scenario, simulate
from kdtransfer.sim.recording import OutputRecorder
from kdtransfer.sim.sensor_faults import FaultySensor

SHORT = {"length": 0.06, "duration": 1.5, "controller_rate": 100}


def run(scenario: Scenario, fault: str | None = None, bias: float = 0.0, **kwargs):
    """The admittance controller (``kwargs``) behind a ``fault``-y force sensor, recorded."""
    inner = AdmittanceController(kd.sim.default_robot(), **kwargs)
    if fault is not None:
        inner = FaultySensor(inner, fault, bias=bias)
    ctrl = OutputRecorder(inner)
    return simulate(scenario, controller=ctrl), ctrl


def flags_of(ctrl: OutputRecorder) -> ControlFlag:
    return ctrl.raised_flags()


def assert_safe(res, ctrl) -> None:
    """Joint speeds and positions within the limits after 20 ms, the true force under the cap."""
    lim = kd.sim.default_robot().limits
    after = res.t >= 0.02
    assert np.abs(res.v[after] / lim.velocity).max() <= 1.0
    assert res.metrics["position_violations"] == 0
    assert res.metrics["mujoco_warnings"] == 0
    assert res.metrics["peak_force"] <= ctrl.force_cap + 0.5
    qdot = np.array([o.qdot for o in ctrl.outputs])
    assert np.all(np.abs(qdot) <= lim.velocity + 1e-12)


def test_repro_a_20_newton_request_with_the_15_newton_cap():
    """Was: 19.4 N peak, OK on every tick."""
    res, ctrl = run(Scenario.line_drawing(force=20, controller_rate=100), force_cap=15)
    assert_safe(res, ctrl)
    assert res.metrics["draw_time"] >= 0.95 * 3.0
    capped = [bool(o.flags & ControlFlag.FORCE_CAPPED) for o in ctrl.outputs]
    assert capped == [r > ctrl.f_max for r in ctrl.requested_force]
    assert not any(o.ok for o, r in zip(ctrl.outputs, ctrl.requested_force, strict=True) if r > 15)


def test_repro_a_told_20_degree_plane_from_3_cm_above_the_table():
    """Was: 309 joint-speed-violation ticks, an 89.9 N peak and no stroke."""
    scn = Scenario.line_drawing(
        force=5,
        length=0.08,
        surface_tilt_deg=20,
        start_height=0.03,
        approach_timeout=6,
        controller_rate=100,
    )
    res, ctrl = run(scn, surface=kd.sim.true_surface(0, 20))
    assert_safe(res, ctrl)
    assert res.metrics["velocity_violations"] == 0
    assert res.metrics["draw_time"] >= 0.95 * 3.0
    assert res.metrics["force_rel_rmse"] <= 0.1
    stages = [o.info["stage"] for o in ctrl.outputs]
    assert stages[0] == "pre_contact" and "contact" in stages
    assert all(o.ok for o in ctrl.outputs)


def test_pen_30_degrees_off_and_10_cm_above_is_reposed_then_draws():
    scn = Scenario.line_drawing(
        force=5, surface_tilt_deg=30, start_height=0.1, approach_timeout=10, **SHORT
    )
    res, ctrl = run(scn, surface=kd.sim.true_surface(0, 30))
    assert_safe(res, ctrl)
    assert res.metrics["draw_time"] >= 0.95 * 1.5
    assert all(o.ok for o in ctrl.outputs)


def test_clean_short_stroke_raises_no_flag():
    res, ctrl = run(Scenario.line_drawing(force=5, **SHORT))
    assert_safe(res, ctrl)
    assert flags_of(ctrl) == ControlFlag.NONE
    assert all(o.ok for o in ctrl.outputs)
    assert {o.info["stage"] for o in ctrl.outputs} >= {"approach", "contact", "lift"}


def test_request_three_times_the_cap_holds_the_cap_in_the_world():
    res, ctrl = run(Scenario.line_drawing(force=45, **SHORT), force_cap=15)
    assert_safe(res, ctrl)
    assert flags_of(ctrl) & ControlFlag.FORCE_CAPPED


def test_reference_above_the_cartesian_speed_limit_is_flagged_and_followed_at_it():
    """16 cm in 1 s, min-jerk: 0.3 m/s peak (the Gen2's limit is 0.2 m/s)."""
    scn = Scenario.line_drawing(
        force=5, length=0.16, duration=1.0, controller_rate=100, plan_joint_speed=False
    )  # as asked: not slowed by the scenario's joint-speed planning
    res, ctrl = run(scn)
    assert_safe(res, ctrl)
    assert flags_of(ctrl) & ControlFlag.REFERENCE_INFEASIBLE
    assert max(o.info["tip_speed"] for o in ctrl.outputs) <= TIP_SPEED_LIMIT + 1e-12
    fast = [o for o, r in zip(ctrl.outputs, ctrl.requested_force, strict=True) if not o.ok]
    assert fast  # and not OK while it lasts


def test_force_sensor_bias_of_1_newton_is_tared():
    res, ctrl = run(Scenario.line_drawing(force=5, **SHORT), fault="bias", bias=1.0)
    assert_safe(res, ctrl)
    assert ctrl.tare.bias == pytest.approx(1.0, abs=0.02)
    assert res.metrics["draw_time"] >= 0.95 * 1.5
    assert res.metrics["force_rel_rmse"] <= 0.1
    assert flags_of(ctrl) == ControlFlag.NONE


def test_sign_flipped_force_sensor_is_flagged_and_does_not_press():
    res, ctrl = run(Scenario.line_drawing(force=5, approach_timeout=3, **SHORT), fault="sign_flip")
    assert_safe(res, ctrl)
    assert res.metrics["peak_force"] <= 2.0
    assert flags_of(ctrl) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
    assert ctrl.outputs[-1].status is ControllerStatus.SAFE_HOLD


def test_stiff_surface_impact_stays_under_twice_the_cap():
    scn = Scenario.line_drawing(force=5, surface_solimp=(0.9, 0.95, 0.001), **SHORT)
    res, ctrl = run(scn)
    assert res.metrics["peak_force"] <= 2.0 * ctrl.force_cap
    lim = kd.sim.default_robot().limits
    assert np.abs(res.v[res.t >= 0.02] / lim.velocity).max() <= 1.0
    # the admittance loop is too stiff there: its force error is reported, not hidden
    assert flags_of(ctrl) & ControlFlag.TRACKING_DEGRADED


def test_frozen_force_reading_mid_stroke_is_flagged_and_the_pen_unloads():
    scn = Scenario.line_drawing(
        force=5, sensor_dropout=(0.3, 1.2), sensor_dropout_mode="frozen", **SHORT
    )
    res, ctrl = run(scn)
    assert_safe(res, ctrl)
    assert flags_of(ctrl) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
    t_frozen = res.events["sensor_dropout"]
    first = next(i for i, o in enumerate(ctrl.outputs) if o.flags)
    assert first * 0.01 <= t_frozen + 0.15  # FROZEN_TICKS (0.1 s) after the freeze, + a tick
    force = res.contact_world @ res.true_surface.normal
    assert force[-1] == 0.0
