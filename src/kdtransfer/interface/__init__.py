"""The controller interface: the messages a controller exchanges with the loop that runs it,
the surface frame they are expressed in, and the :class:`Controller` protocol.

This package depends on NumPy only. ``tracking/``, ``sim/`` and user loops import it instead
of the controllers (which bring Pinocchio, CasADi and mink).
"""

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.controller import COMMAND_KINDS, CommandKind, Controller, command_kind
from kdtransfer.interface.messages import (
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    ControlOutput,
    RobotState,
    Setpoint,
)
from kdtransfer.interface.surface import SurfaceFrame

__all__ = [
    "COMMAND_KINDS",
    "CommandKind",
    "ContactPhase",
    "ControlFlag",
    "ControlOutput",
    "Controller",
    "ControllerStatus",
    "FloatArray",
    "RobotState",
    "Setpoint",
    "SurfaceFrame",
    "command_kind",
]
