"""Opt-in (``pytest -m soak tests/sim/test_engines_soak.py``): the scenario rows in Drake with
the MuJoCo thresholds, the faults and force sources in Drake, and chatter flagged in both
engines on a stiff surface. ≈ 5 min on the 2-core machine."""

from __future__ import annotations

import math

import pytest

import kdtransfer as kd
from kdtransfer.sim import Scenario, simulate
from kdtransfer.sim.drake import DrakeContact

pytestmark = pytest.mark.soak
CONTACTS = {
    "point": DrakeContact(),
    "hydroelastic": DrakeContact(model="hydroelastic", resolution_hint=0.001),
}


def _check(m: dict[str, float], path: float) -> None:
    assert m["force_rel_rmse"] <= 0.05
    assert m["path_rmse"] <= path
    assert m["contact_losses"] == 0
    assert m["contact_chatter"] == 0 and m["chatter"] == 0.0
    assert m["torque_violations"] == 0
    assert m["position_violations"] == 0 and m["velocity_violations"] == 0


@pytest.mark.parametrize("model", sorted(CONTACTS))
@pytest.mark.parametrize(
    ("fields", "path"),
    [
        ({"force": 8.0}, 1e-3),
        ({"force": 2.0}, 1e-3),
        ({"force": 8.0, "controller_rate": 100.0}, 1e-3),
        ({"force": 2.0, "controller_rate": 100.0}, 1e-3),
        ({"force": 8.0, "friction": 0.2}, 1.5e-3),
        ({"force": 8.0, "friction": 0.6}, 1.5e-3),
    ],
)
def test_drake_scenario_rows_meet_the_thresholds(model, fields, path):
    res = simulate(Scenario.line_drawing(**fields), seed=0, engine="drake", contact=CONTACTS[model])
    _check(res.metrics, path)


@pytest.mark.parametrize("source", ["joint_torque", "mat"])
def test_drake_force_sources(source):
    res = simulate(Scenario.line_drawing(force=6.0, force_source=source), engine="drake")
    m = res.metrics
    assert m["force_rel_rmse"] <= 0.05 and m["contact_losses"] == 0
    assert m["mat_force_rmse"] <= 0.2


def test_drake_admittance_controller_through_the_velocity_servo(robot):
    ctrl = kd.control.AdmittanceController(robot, dt=0.01)
    scn = Scenario.line_drawing(force=8.0, controller_rate=100.0)
    m = simulate(scn, controller=ctrl, engine="drake").metrics
    assert m["force_rel_rmse"] <= 0.05 and m["path_rmse"] <= 1e-3 and m["contact_losses"] == 0


def test_drake_surface_removal_is_reported():
    scn = Scenario.line_drawing(force=8.0, surface_removed_at=1.0)
    m = simulate(scn, engine="drake").metrics
    assert m["removal_report_delay"] <= 0.03
    assert 0.0 < m["overtravel"] <= 0.01
    assert m["torque_violations"] == 0


@pytest.mark.parametrize(
    ("engine", "fields", "contact"),
    [
        ("mujoco", {"surface_solimp": (0.9, 0.95, 0.001)}, None),
        ("drake", {}, DrakeContact.for_sink(2e-4)),
    ],
)
def test_chatter_on_a_stiff_surface_is_flagged_in_both_engines(engine, fields, contact):
    """0.2 mm at 6 N: today's onset bounces; each gap is shorter than the loss time."""
    scn = Scenario.line_drawing(force=2.0, length=0.04, duration=1.0, **fields)
    m = simulate(scn, engine=engine, contact=contact, raise_on_warning=False).metrics
    assert m["chatter"] == 1.0 and m["contact_chatter"] >= 3
    clean = simulate(Scenario.line_drawing(force=2.0, length=0.04, duration=1.0), engine=engine)
    assert clean.metrics["chatter"] == 0.0 and math.isfinite(clean.metrics["force_rel_rmse"])
