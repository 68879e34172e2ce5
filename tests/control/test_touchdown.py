"""The touch-down law (:mod:`kdtransfer.control.shared.touchdown`): its expressions against a
readable Python reference, its wiring into the compiled tick kernel, and its effect in closed loop
on a spring-contact plant (no simulator)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from test_tick_logic import _sequence
from touchdown_oracle import ShapedRampMachine, landing_speed_ref

import kdtransfer as kd
from kdtransfer.control import HybridForcePositionController
from kdtransfer.control.hybrid import defaults as H
from kdtransfer.control.shared.contact_laws import PHASE_SETTINGS, PHASES, STATE, phase_step
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.touchdown import (
    TOUCHDOWN_SETTINGS,
    TouchdownSettings,
    landing_speed,
    ramp_up_rate,
)
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ContactPhase
from kdtransfer.sim.rigid_plant import RigidPlant, SpringContact

DT = 1e-3


# ---------------------------------------------------------------- expressions vs reference
def _landing_fn():
    h, f, v = ca.SX.sym("h"), ca.SX.sym("f"), ca.SX.sym("v")
    s = {k: ca.SX.sym(k) for k in TOUCHDOWN_SETTINGS}
    return ca.Function("land", [h, f, v, *s.values()], [landing_speed(h, f, v, s)])


@pytest.mark.parametrize(
    "td",
    [
        TouchdownSettings(),
        TouchdownSettings(impact_fraction=2.0, h_land=0.005, v_land_min=1e-3),
        TouchdownSettings(k_max=3e3, mass=1.0, h_land=0.0),
    ],
)
def test_landing_speed_equals_the_reference(td):
    fn, vals = _landing_fn(), td.values()
    rng = np.random.default_rng(0)
    for _ in range(300):
        h = float(rng.uniform(-0.01, 0.01))
        f = float(rng.uniform(0.0, 15.0))
        v_touch = float(rng.uniform(0.002, 0.02))
        got = float(fn(h, f, v_touch, *(vals[k] for k in TOUCHDOWN_SETTINGS)))
        assert got == pytest.approx(landing_speed_ref(h, f, v_touch, td), rel=1e-12, abs=1e-15)


def test_landing_speed_laws():
    td = TouchdownSettings()
    vals = [td.values()[k] for k in TOUCHDOWN_SETTINGS]
    fn = _landing_fn()
    v_touch = H.APPROACH_SPEED_M_S
    # at the plane: the speed of an impact ε F on k_max, or the floor
    v8 = float(fn(0.0, 8.0, v_touch, *vals))
    assert v8 * math.sqrt(td.mass * td.k_max) == pytest.approx(td.impact_fraction * 8.0)
    assert float(fn(0.0, 0.5, v_touch, *vals)) == pytest.approx(td.v_land_min)
    assert float(fn(0.0, 1e3, v_touch, *vals)) == pytest.approx(v_touch)  # never faster
    # outside the band (above, or an untold offset below): the touch speed again
    for h in (td.h_land, 2 * td.h_land, -td.h_land, -0.01):
        assert float(fn(h, 8.0, v_touch, *vals)) == pytest.approx(v_touch)
    # halfway: halfway between
    mid = float(fn(-0.5 * td.h_land, 8.0, v_touch, *vals))
    assert mid == pytest.approx(0.5 * (v8 + v_touch))


def _laws_fn():
    st = {k: ca.SX.sym(k) for k in STATE}
    s = {k: ca.SX.sym(k) for k in PHASE_SETTINGS}
    td = {k: ca.SX.sym(k) for k in TOUCHDOWN_SETTINGS}
    f_des, f_meas, h = ca.SX.sym("f_des"), ca.SX.sym("f_meas"), ca.SX.sym("h")
    new = phase_step(st, f_des, f_meas, h, s, lambda f, g, r: ramp_up_rate(f, g, r, td))
    keys = [k for k in STATE if k in new]
    args = [ca.vertcat(*st.values()), ca.vertcat(*s.values()), ca.vertcat(*td.values())]
    fn = ca.Function("laws", [*args, f_des, f_meas, h], [ca.vertcat(*(new[k] for k in keys))])
    return fn, keys


@pytest.mark.parametrize(("seed", "ramp_end"), [(0, 0.06), (1, 0.06), (2, 0.0)])
def test_shaped_ramp_equals_the_reference(seed, ramp_end):
    rng = np.random.default_rng(seed)
    settings = PhaseSettings(debounce=int(rng.integers(1, 8)))
    td = TouchdownSettings(ramp_end_time=ramp_end, ramp_min_rate=float(rng.uniform(0.5, 5)))
    ref = ShapedRampMachine(settings, DT, td)
    fn, keys = _laws_fn()
    s_vec = [getattr(settings, k) if k != "dt" else DT for k in PHASE_SETTINGS]
    td_vec = [td.values()[k] for k in TOUCHDOWN_SETTINGS]
    state = np.zeros(len(STATE))
    f_des, f_meas, h = _sequence(rng, 5000)
    ramp_ticks = 0
    for k in range(len(h)):
        fd = min(float(f_des[k]), 15.0)
        phase = ref.update(fd, float(f_meas[k]), float(h[k]))
        new = dict(
            zip(
                keys, np.asarray(fn(state, s_vec, td_vec, fd, f_meas[k], h[k])).ravel(), strict=True
            )
        )
        assert PHASES[int(new["phase"])] is phase, k
        assert new["f_ref"] == pytest.approx(ref.f_ref, abs=1e-12), k
        for i, name in enumerate(STATE):
            if name in new:
                state[i] = new[name]
        ramp_ticks += phase is ContactPhase.RAMP_UP
    assert ramp_ticks > 20  # the ramp was exercised


def test_ramp_up_rate_values():
    td = TouchdownSettings(ramp_end_time=0.05, ramp_min_rate=2.0)
    f, g, r = ca.SX.sym("f"), ca.SX.sym("g"), ca.SX.sym("r")
    vals = td.values()
    fn = ca.Function("rate", [f, g, r], [ramp_up_rate(f, g, r, vals)])
    assert float(fn(0.0, 2.0, 20.0)) == 20.0  # far from the target: the plain rate
    assert float(fn(1.5, 2.0, 20.0)) == pytest.approx(0.5 / 0.05)  # (F − f) / T_end
    assert float(fn(1.99, 2.0, 20.0)) == 2.0  # the floor
    assert float(fn(3.0, 2.0, 20.0)) == 20.0  # above the target: falls at the plain rate
    off = TouchdownSettings(ramp_end_time=0.0).values()
    fn_off = ca.Function("rate", [f, g, r], [ramp_up_rate(f, g, r, off)])
    assert float(fn_off(1.99, 2.0, 20.0)) == 20.0


def test_the_ramp_ends_exponentially_and_reaches_the_target():
    td = TouchdownSettings()
    m = ShapedRampMachine(PhaseSettings(), DT, td)
    rates = []
    f_prev = None
    for _ in range(2000):
        m.update(2.0, 0.35 if m.phase is ContactPhase.APPROACH else m.f_ref, -1e-4)
        if m.phase is ContactPhase.DRAW:
            break
        if f_prev is not None:
            rates.append((m.f_ref - f_prev) / DT)
        if m.phase is ContactPhase.RAMP_UP:  # (the jump to the measured force is not a rate)
            f_prev = m.f_ref
    assert m.phase is ContactPhase.DRAW and m.f_ref == 2.0
    rates = np.array(rates)
    assert rates.max() == pytest.approx(PhaseSettings().force_rate)  # the plain rate first
    assert rates[-1] == pytest.approx(td.ramp_min_rate, rel=0.05)  # then slowing to the floor
    assert np.all(np.diff(rates) <= 1e-9)  # never faster again


def test_settings_are_checked():
    with pytest.raises(ParameterError, match=r"TouchdownSettings\.h_land"):
        TouchdownSettings(h_land=-1.0)
    with pytest.raises(ParameterError, match=r"TouchdownSettings\.ramp_end_time"):
        TouchdownSettings(ramp_end_time=math.nan)
    with pytest.raises(ParameterError, match="touchdown must be a TouchdownSettings"):
        HybridForcePositionController(kd.robot.kinova_gen2(), touchdown={"h_land": 0.0})


# ---------------------------------------------------------------- wiring in the compiled tick
@pytest.mark.parametrize("height", [0.0005, -0.001, 0.004])
@pytest.mark.parametrize("force", [2.0, 8.0])
def test_the_compiled_approach_descends_at_the_landing_speed(robot, height, force):
    td = TouchdownSettings(h_land=0.003)
    ctrl = HybridForcePositionController(robot, dt=DT, touchdown=td)
    q = kd.control.start_posture(robot, xy=(-0.05, 0.0), height=height)
    tip = ctrl.surface.to_surface(robot.tip_pose(q).translation)
    out = ctrl.step(
        kd.control.RobotState(q, np.zeros(robot.nv), force=0.0, t=0.0),
        kd.control.Setpoint(p=tip[:2].copy(), force=force, t=0.0),
    )
    assert out.info["phase"] is ContactPhase.APPROACH
    z_target = ctrl._state[STATE.index("z_target")]
    speed = (tip[2] - z_target) / DT
    expected = landing_speed_ref(tip[2], force, H.APPROACH_SPEED_M_S, td)
    assert speed == pytest.approx(expected, rel=1e-6)


# ---------------------------------------------------------------- closed loop on a spring
def _touch_down(robot, sink: float, force: float, td: TouchdownSettings) -> tuple[float, float]:
    """(overshoot of the peak contact force over ``force`` until 0.3 s into DRAW, time from
    the start to DRAW, s): the pen 3 mm over a spring plane sinking ``sink`` m at 6 N."""
    q0 = kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.003)
    ctrl = HybridForcePositionController(robot, dt=DT, touchdown=td)
    plant = RigidPlant(
        robot, q0, ctrl.surface, SpringContact.with_sink(sink, damping=5.0, friction=0.3)
    )
    p = ctrl.surface.to_surface(plant.tip_position())[:2].copy()
    peak, t_draw = 0.0, math.nan
    ramp: list[float] = []
    for k in range(4000):
        t = k * DT
        f_meas, _ = plant.measured(ctrl.surface)
        out = ctrl.step(
            kd.control.RobotState(plant.q, plant.v, force=f_meas, t=t),
            kd.control.Setpoint(p=p, force=force, t=t),
        )
        plant.step(out.tau)
        peak = max(peak, plant.normal_force)
        if out.info["phase"] is ContactPhase.RAMP_UP:
            ramp.append(out.info["f_ref"])
        if math.isnan(t_draw) and out.info["phase"] is ContactPhase.DRAW:
            t_draw = t
        if t > t_draw + 0.3:
            break
    _touch_down.last_ramp = np.array(ramp)  # type: ignore[attr-defined]
    return peak / force - 1.0, t_draw


OFF = TouchdownSettings(h_land=0.0, ramp_end_time=0.0)


@pytest.mark.parametrize("sink", [2e-4, 2e-3])
def test_the_touch_down_holds_within_20_percent_on_stiff_and_soft_surfaces(robot, sink):
    on, t_on = _touch_down(robot, sink, 2.0, TouchdownSettings())
    off, t_off = _touch_down(robot, sink, 2.0, OFF)
    assert on <= 0.2, (on, off)
    assert on < 0.5 * off, (on, off)  # and the law is what holds it
    assert t_on < t_off + 0.6  # at a bounded cost in approach time


def test_the_compiled_ramp_ends_at_the_floor_rate(robot):
    td = TouchdownSettings()
    _touch_down(robot, 1e-3, 2.0, td)
    steps = np.diff(_touch_down.last_ramp) / DT  # type: ignore[attr-defined]
    assert steps.max() == pytest.approx(PhaseSettings().force_rate)
    assert steps[-1] == pytest.approx(td.ramp_min_rate, rel=0.05)
