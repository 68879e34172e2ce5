"""OutputRecorder keeps every output and requested force; FaultySensor's bias mode adds a
constant to the normal reading only; the two compose and forward the wrapped attributes."""

from __future__ import annotations

import numpy as np
import pytest

from kdtransfer.control import (
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    ControlOutput,
    RobotState,
    Setpoint,
)
from kdtransfer.exceptions import ParameterError
from kdtransfer.sim.recording import OutputRecorder
from kdtransfer.sim.sensor_faults import FaultySensor


class Echo:
    """Returns the force it read as τ[0]; raises FORCE_CAPPED above 3 N."""

    dt = 1e-3
    phase = ContactPhase.APPROACH

    def __init__(self) -> None:
        self.resets = 0
        self.tangential: list[np.ndarray] = []

    def reset(self) -> None:
        self.resets += 1

    def step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        self.tangential.append(np.array(state.tangential))
        flags = ControlFlag.FORCE_CAPPED if state.force > 3.0 else ControlFlag.NONE
        status = ControllerStatus.OK if not flags else ControllerStatus.SAFE_HOLD
        return ControlOutput(tau=np.array([state.force]), status=status, flags=flags)


def feed(ctrl, forces, requests):
    state = RobotState(np.zeros(2), np.zeros(2))
    sp = Setpoint(p=np.zeros(2))
    for f, r in zip(forces, requests, strict=True):
        state.force, state.tangential = f, np.array([f, 1.0])
        sp.force = r  # the runner reuses one Setpoint: the recorder copies the number
        ctrl.step(state, sp)


def test_the_recorder_keeps_outputs_and_requests_and_resets():
    inner = Echo()
    rec = OutputRecorder(FaultySensor(inner, "bias", bias=1.5))
    feed(rec, [0.0, 1.0, 2.0], [4.0, 5.0, 6.0])
    assert [float(o.tau[0]) for o in rec.outputs] == [1.5, 2.5, 3.5]  # biased normal force
    assert [t[0] for t in inner.tangential] == [0.0, 1.0, 2.0]  # tangential untouched
    assert rec.requested_force == [4.0, 5.0, 6.0]
    assert rec.raised_flags() == ControlFlag.FORCE_CAPPED
    assert rec.statuses() == {ControllerStatus.OK, ControllerStatus.SAFE_HOLD}
    assert rec.dt == 1e-3 and rec.phase is ContactPhase.APPROACH  # forwarded through both
    rec.reset()
    assert rec.outputs == [] and rec.requested_force == [] and inner.resets == 1
    assert rec.raised_flags() == ControlFlag.NONE


def test_a_bias_needs_the_bias_mode():
    with pytest.raises(ParameterError, match="bias"):
        FaultySensor(Echo(), "sign_flip", bias=1.0)
    with pytest.raises(ParameterError, match="bias"):
        FaultySensor(Echo(), "bias", bias=float("nan"))
