"""Controller input handling the reliability fuzzing found wrong.

Fixed, kept as regressions: NaN/inf/non-numeric time stamps, huge finite values, unvalidated
PhaseSettings, construction objects of the wrong type or shape, and the safe hold's use of an
absurd velocity reading (hybrid.py, safety.py, phases.py).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import ControllerStatus, PhaseSettings, RobotState, Setpoint

P0 = np.array([-0.05, 0.0])


def _ok_tick(ctrl, q, t):
    return ctrl.step(RobotState(q, np.zeros(6), 0.0, None, t), Setpoint(p=P0))


def test_nan_state_time_is_rejected_and_does_not_disable_the_backwards_check(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot)
    assert _ok_tick(ctrl, q_draw, 1.0).status is ControllerStatus.OK
    nan_tick = _ok_tick(ctrl, q_draw, math.nan)
    back = _ok_tick(ctrl, q_draw, 0.5)  # earlier than the last valid stamp, 1.0 s
    assert nan_tick.status is ControllerStatus.INVALID_STATE
    assert back.status is ControllerStatus.INVALID_STATE


def test_infinite_state_time_is_rejected(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot)
    assert _ok_tick(ctrl, q_draw, 0.0).status is ControllerStatus.OK
    assert _ok_tick(ctrl, q_draw, math.inf).status is ControllerStatus.INVALID_STATE
    assert _ok_tick(ctrl, q_draw, 0.001).status is ControllerStatus.OK


def test_non_numeric_setpoint_time_is_an_invalid_setpoint(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot)
    out = ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.0), Setpoint(p=P0, t="0.1"))
    assert out.status is ControllerStatus.INVALID_SETPOINT, out.info


def test_huge_finite_input_is_rejected_without_a_warning(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot)
    v = np.zeros(6)
    v[0] = 1e300
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = ctrl.step(RobotState(q_draw, v, 0.0, None, 0.0), Setpoint(p=P0))
    assert out.status is ControllerStatus.INVALID_STATE, out.info


@pytest.mark.parametrize(
    "settings",
    [
        {"force_rate": -20.0},
        {"force_rate": math.nan},
        {"debounce": 0},
        {"contact_threshold": math.nan},
        {"loss_time": -1.0},
        {"hover": math.inf},
    ],
)
def test_bad_phase_settings_raise(robot, settings):
    with pytest.raises(kd.KdTransferError):
        kd.control.HybridForcePositionController(robot, phases=PhaseSettings(**settings))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"posture": np.zeros(3)},
        {"posture": np.full(6, np.nan)},
        {"surface": "table"},
        {"gains": {"omega_xy": 30.0}},
        {"backend": "proxsuite"},
        {"friction_coefficient": "0.3"},
    ],
)
def test_bad_construction_objects_raise_kdtransfer_errors(robot, kwargs):
    with pytest.raises(kd.KdTransferError):
        kd.control.HybridForcePositionController(robot, **kwargs)


# ---------------------------------------------------------------------- found in the 2nd fuzzing
def test_absurd_velocity_gives_no_warning(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot)
    v = np.zeros(6)
    v[0] = 1e300
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = ctrl.step(RobotState(q_draw, v, 0.0, None, 0.0), Setpoint(p=P0))
    assert out.status is ControllerStatus.INVALID_STATE
    assert not caught, [str(w.message) for w in caught]


def test_one_absurd_velocity_sample_cannot_command_full_torque(robot, q_draw):
    from kdtransfer.control.shared.input_checks import V_SLACK

    ctrl = kd.control.HybridForcePositionController(robot)
    v = np.zeros(6)
    v[0] = 1e6
    out = ctrl.step(RobotState(q_draw, v, 0.0, None, 0.0), Setpoint(p=P0))
    damping = ctrl.gains.joint_damping_hold * V_SLACK * robot.limits.velocity
    assert np.all(np.abs(out.tau - robot.gravity(q_draw)) <= damping + 1e-9), out.tau
