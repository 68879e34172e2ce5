"""The hybrid controller's per-tick ``info`` and its rejections: every tick gets a fresh dict
with every key of ``INFO_KEYS`` in order (built from templates, which a caller's edits must
not reach), the closed-form and backend ticks report their solver, and a rejected state or
setpoint travels as an :class:`InvalidInput` (reason text, the q and v still usable)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kdtransfer.control import (
    ControllerStatus,
    HybridForcePositionController,
    RobotState,
    Setpoint,
)
from kdtransfer.control.hybrid.tick_output import CLOSED_FORM, INFO_KEYS
from kdtransfer.control.shared.input_checks import InputChecker, InvalidInput


def _state(q, t, **kw):
    return RobotState(
        **{"q": np.array(q, float), "v": np.zeros(len(q)), "force": 0.0, "t": t, **kw}
    )


def _sp(t, **kw):
    fields = {"p": np.zeros(2), "v": np.zeros(2), "a": np.zeros(2), "force": 5.0, "t": t}
    return Setpoint(**{**fields, **kw})


@pytest.fixture()
def ctrl(robot):
    return HybridForcePositionController(robot, 1e-3)


def test_each_tick_gets_its_own_info_and_a_callers_edit_reaches_no_later_tick(ctrl, q_draw):
    first = ctrl.step(_state(q_draw, 0.001), _sp(0.001))
    assert first.status is ControllerStatus.OK
    assert first.info["qp_status"] == CLOSED_FORM
    first.info["reason"] = "edited"
    first.info["qp_status"] = "edited"
    first.info["iterations"] = 99
    first.info["active_limits"]["joint"] = 99.0
    first.info["tip"][0] = 99.0
    second = ctrl.step(_state(q_draw, 0.002), _sp(0.002))
    assert second.info is not first.info
    assert second.info["active_limits"] is not first.info["active_limits"]
    assert second.info["tip"] is not first.info["tip"]
    assert second.info["reason"] == "" and second.info["qp_status"] == CLOSED_FORM
    assert second.info["iterations"] == 0 and second.info["active_limits"]["joint"] == 0.0
    assert second.info["tip"][0] != 99.0


def test_closed_form_backend_and_hold_ticks_have_every_key_in_order(robot, q_draw):
    closed = HybridForcePositionController(robot, 1e-3)
    backend = HybridForcePositionController(robot, 1e-3, closed_form=False)
    c = closed.step(_state(q_draw, 0.001), _sp(0.001)).info
    b = backend.step(_state(q_draw, 0.001), _sp(0.001)).info
    far = np.asarray(q_draw) + 10.0
    h = closed.step(_state(far, 0.002), _sp(0.002)).info
    for info in (c, b, h):
        assert tuple(info) == INFO_KEYS
        assert tuple(info["active_limits"]) == ("joint", "torque", "torque_rate", "force_cap")
    assert (c["iterations"], c["solve_us"], c["qp_status"]) == (0, 0.0, CLOSED_FORM)
    assert type(c["iterations"]) is int and type(c["solve_us"]) is float
    assert c["relaxed"] is False and c["joint_slack"] == 0.0
    assert b["qp_status"] != CLOSED_FORM and b["iterations"] >= 1 and b["solve_us"] > 0.0
    # the same tick solved two ways: the same torque, force and tip
    assert b["qp_force"] == pytest.approx(c["qp_force"], abs=1e-6)
    assert b["tip"] == c["tip"] and b["f_ref"] == c["f_ref"] and b["phase"] is c["phase"]
    assert c["braking"] is False and c["reason"] == "" and math.isnan(c["f_hold"])
    assert h["reason"] == "q is outside the joint limits" and type(h["reason"]) is str
    assert h["qp_status"] == "" and h["iterations"] == 0


def test_rejections_are_typed_with_the_reason_and_the_usable_q_v(robot, q_draw):
    checker = InputChecker(robot.limits)
    far = np.asarray(q_draw, float) + 10.0
    out = checker.state(_state(far, 0.0))
    assert isinstance(out, InvalidInput) and not isinstance(out, str)
    assert out.reason == str(out) == "q is outside the joint limits"
    assert out.q is not None and out.v is not None
    np.testing.assert_array_equal(out.q, far)
    nan_q = np.array(q_draw, float)
    nan_q[0] = np.nan
    out = checker.state(_state(nan_q, 0.0))
    assert isinstance(out, InvalidInput) and out.q is None and out.v is None
    assert out.reason.startswith("RobotState.q must be a finite float array")
    out = checker.state(_state(q_draw, 0.0, force=float("nan")))
    assert isinstance(out, InvalidInput) and out.q is not None  # only the force was bad
    assert isinstance(checker.state(_state(q_draw, 0.0)), tuple)
    bad_sp = checker.setpoint(_sp(0.0, force=-1.0))
    assert isinstance(bad_sp, InvalidInput) and bad_sp.q is None
    assert bad_sp.reason == "Setpoint.force must be a finite number in [0, 1000] N, got float -1.0"
    assert isinstance(checker.setpoint(_sp(0.0)), tuple)


def test_a_rejected_state_holds_with_its_reason_as_plain_text(ctrl, q_draw):
    ctrl.step(_state(q_draw, 0.001), _sp(0.001))
    out = ctrl.step("not a state", _sp(0.002))
    assert out.status is ControllerStatus.INVALID_STATE
    assert out.info["reason"] == "state must be a kdtransfer RobotState, got str"
    assert type(out.info["reason"]) is str
    out = ctrl.step(_state(q_draw, 0.003), _sp(0.003, v=np.array([2.0, 0.0])))
    assert out.status is ControllerStatus.INVALID_SETPOINT
    assert out.info["reason"] == "setpoint speed must be finite and at most 1 m/s"
