"""What a controller is to the loop that runs it: the :class:`Controller` protocol.

A controller turns one :class:`~kdtransfer.interface.messages.RobotState` and one
:class:`~kdtransfer.interface.messages.Setpoint` into one
:class:`~kdtransfer.interface.messages.ControlOutput` per tick. Its ``command`` says what the
output's ``tau`` array means to the robot: joint torques in N·m (``"torque"``) or joint
velocities in rad/s (``"velocity"``). Loops (the simulator, the live driver, a user's own)
depend on this protocol only, never on a controller class.
"""

from __future__ import annotations

from typing import Literal, Protocol, runtime_checkable

from kdtransfer.interface.messages import ControlOutput, RobotState, Setpoint

CommandKind = Literal["torque", "velocity"]
COMMAND_KINDS: tuple[CommandKind, ...] = ("torque", "velocity")


@runtime_checkable
class Controller(Protocol):
    """One control tick per ``step``; ``reset`` returns to the state after construction."""

    command: CommandKind
    dt: float  # control period, s

    def step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        """The output of one tick. Never raises: every failure is a status of the output."""
        ...

    def reset(self) -> None:
        """Back to the state right after construction."""
        ...


def command_kind(controller: object) -> CommandKind:
    """The controller's ``command`` (``"torque"`` when it declares none, as older user
    controllers do); raises ``ParameterError`` for an unknown kind."""
    from kdtransfer.exceptions import ParameterError

    kind = getattr(controller, "command", "torque")
    if kind not in COMMAND_KINDS:
        raise ParameterError(f"controller.command must be one of {COMMAND_KINDS}, got {kind!r}")
    return kind
