"""The admittance controller's per-tick parts: the input checks (``inputs.TickInputs``), the
argument checks (``arguments``), the contact side (``contact_tick.ContactTick``) and the
wanted tip velocity by stage (``tip_motion.WantedTipVelocity``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kdtransfer.control import AdmittanceController, RobotState, Setpoint
from kdtransfer.control.admittance.arguments import check_posture
from kdtransfer.control.admittance.inputs import Rejection, TickInputs
from kdtransfer.control.admittance.tip_motion import (
    height_speed,
    phase_normal_speed,
    plane_velocity,
    pre_contact_velocity,
)
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ContactPhase, ControllerStatus

DT = 0.01


def state(q, t, force=0.0):
    return RobotState(q.copy(), np.zeros(6), force, None, t)


def test_a_state_earlier_than_the_last_accepted_one_is_rejected_with_its_q_and_force(robot, q_draw):
    inputs = TickInputs(robot.limits, DT, 0.05, 0.25)
    assert isinstance(inputs.state(state(q_draw, 1.0)), tuple)
    got = inputs.state(state(q_draw, 0.5, force=2.5))
    assert isinstance(got, Rejection)
    assert got.status is ControllerStatus.INVALID_STATE and got.reason == "state time went back"
    np.testing.assert_array_equal(got.q, q_draw)
    assert got.force == 2.5
    # the rejected time is not remembered: 0.9 s is still earlier than the accepted 1.0 s
    assert isinstance(inputs.state(state(q_draw, 0.9)), Rejection)
    assert isinstance(inputs.state(state(q_draw, 1.0)), tuple)
    inputs.reset()
    assert isinstance(inputs.state(state(q_draw, 0.0)), tuple)


def test_setpoint_checks_in_order_latch_then_setpoint_then_clock(robot):
    inputs = TickInputs(robot.limits, DT, 0.05, 0.25)
    sp = Setpoint(np.array([-0.05, 0.0]), t=0.0)
    assert isinstance(inputs.setpoint(sp), tuple)
    bad = inputs.setpoint(Setpoint(np.array([np.nan, 0.0]), t=0.0))
    assert isinstance(bad, Rejection) and bad.status is ControllerStatus.INVALID_SETPOINT
    assert bad.q is None and bad.force is None
    statuses = [inputs.setpoint(sp) for _ in range(30)]  # the same stamp: stale, then latched
    assert any(
        isinstance(s, Rejection) and s.status is ControllerStatus.STALE_SETPOINT for s in statuses
    )
    assert inputs.clock.latched
    latched = inputs.setpoint(Setpoint(np.array([np.nan, 0.0]), t=1.0))  # latch checked first
    assert latched.status is ControllerStatus.FAULT_LATCHED and latched.reason.startswith("latched")
    inputs.reset()
    assert isinstance(inputs.setpoint(Setpoint(np.array([-0.05, 0.0]), t=2.0)), tuple)


def test_the_first_valid_state_sets_the_posture_even_when_its_setpoint_is_rejected(robot, q_draw):
    ctrl = AdmittanceController(robot, dt=DT)
    q0 = q_draw + 0.01
    out = ctrl.step(state(q0, 0.0), Setpoint(np.array([np.nan, 0.0]), t=0.0))
    assert out.status is ControllerStatus.INVALID_SETPOINT
    np.testing.assert_array_equal(ctrl.ik.posture.target_q, q0)
    ctrl.step(state(q_draw, DT), Setpoint(np.array([-0.05, 0.0]), t=DT))
    np.testing.assert_array_equal(ctrl.ik.posture.target_q, q0)  # only the first one


def test_check_posture_names_the_shape_or_the_non_finite_values():
    np.testing.assert_array_equal(check_posture([0, 1, 2, 3, 4, 5], 6), np.arange(6.0))
    with pytest.raises(ParameterError, match=r"shape \(6,\), got shape \(5,\)"):
        check_posture(np.zeros(5), 6)
    with pytest.raises(ParameterError, match="non-finite"):
        check_posture(np.full(6, np.nan), 6)


def test_contact_tick_bounds_the_force_reference_rate_and_remembers_the_reference(robot, q_draw):
    ctrl = AdmittanceController(robot, dt=DT)
    tick, laws = ctrl.contact, ctrl.machine
    rate = laws.s.force_rate
    args = (0.0, 0.0, None, (0.0, 0.0, 0.05), np.zeros(3), 0.0, 0.0, 0.0)
    for prev, expected in ((-1e3, rate), (1e3, -rate), (0.5 * DT, -0.5)):
        tick.f_ref_prev = prev
        *_, f_rate = tick.step(*args)
        assert laws.f_ref == 0.0  # no force wanted
        assert f_rate == pytest.approx(expected, rel=1e-12)
        assert tick.f_ref_prev == laws.f_ref


def test_wanted_velocity_by_stage(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    wanted, laws, g = ctrl.wanted, ctrl.machine, ctrl.gains
    ex, ey, h, h_pre = 0.004, -0.003, 0.02, 0.03
    v_ref = np.array([0.05, 0.01])
    vx, vy, v_n, limited = wanted(
        "pre_contact", ContactPhase.APPROACH, ex, ey, h, h_pre, v_ref, 0.0, 0.0
    )
    assert (vx, vy, v_n) == pre_contact_velocity(ex, ey, h_pre - h) and not limited
    plane = plane_velocity(ex, ey, 0.05, 0.01, g.k_xy, wanted.plane_speed)
    got = wanted("timeout", ContactPhase.APPROACH, ex, ey, h, h_pre, v_ref, 0.0, 0.0)
    assert got == (plane[0], plane[1], height_speed(h_pre - h, g), plane[2])
    assert height_speed(h_pre - h, g) > 0.0  # up, towards the pre-contact height
    got = wanted("contact", ContactPhase.DRAW, ex, ey, h, h_pre, v_ref, 3.0, 1.5)
    v_n = phase_normal_speed(
        ContactPhase.DRAW,
        laws.f_ref,
        3.0,
        1.5,
        h,
        laws.lift_height,
        laws.s.contact_threshold,
        ctrl.approach_speed,
        g,
    )
    assert got == (plane[0], plane[1], v_n, plane[2])
    fast = wanted("approach", ContactPhase.APPROACH, 0.0, 0.0, h, h_pre, np.array([9.0, 0]), 0, 0)
    assert math.hypot(fast[0], fast[1]) == pytest.approx(wanted.plane_speed)  # saturated
    assert fast[2] == -ctrl.approach_speed
