"""Keep every output of a controller run by :func:`kdtransfer.sim.simulate`.

``TrialResult`` logs the controller's numbers per physics tick (τ, status, flags, phase, the
setpoint force); what it does not keep is the rest of each :class:`ControlOutput` (``qdot``,
``info``, ``ok``) and the force each tick requested. :class:`OutputRecorder` wraps any
controller (``step(RobotState, Setpoint) -> ControlOutput``), passes every call through and
appends, on each controller tick, the output to ``outputs`` and the setpoint's force (N) to
``requested_force``; ``reset()`` empties both (``simulate`` resets its controller first). As a
:class:`~kdtransfer.sim.wrapper.ControllerWrapper` it forwards ``phase``, ``dt`` and every
other attribute to the wrapped controller, and composes with
:class:`~kdtransfer.sim.sensor_faults.FaultySensor` in either order.
"""

from __future__ import annotations

from typing import Any

from kdtransfer.interface.messages import (
    ControlFlag,
    ControllerStatus,
    ControlOutput,
    RobotState,
    Setpoint,
)
from kdtransfer.sim.wrapper import ControllerWrapper


class OutputRecorder(ControllerWrapper):
    """A controller whose outputs and requested forces are kept (module docstring)."""

    def __init__(self, controller: Any) -> None:
        super().__init__(controller)
        self.outputs: list[ControlOutput] = []
        self.requested_force: list[float] = []

    def reset_own(self) -> None:
        self.outputs.clear()
        self.requested_force.clear()

    def step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        """The wrapped controller's step; its output is kept."""
        out = self.controller.step(state, setpoint)
        self.outputs.append(out)
        self.requested_force.append(float(setpoint.force))
        return out

    def raised_flags(self) -> ControlFlag:
        """Every flag raised on any tick (bitwise or)."""
        acc = ControlFlag.NONE
        for out in self.outputs:
            acc |= out.flags
        return acc

    def statuses(self) -> set[ControllerStatus]:
        """The statuses seen."""
        return {out.status for out in self.outputs}
