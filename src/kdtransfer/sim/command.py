"""How a controller's output reaches the simulated actuators (the runner's command dispatch).

A command mode has two hooks:

* ``set(out, ctrl)`` at every controller tick: take the :class:`ControlOutput`, write the
  actuator inputs (``MjData.ctrl``) and return the joint torque to log as *commanded*;
* ``actuate(d)`` after ``set`` and at every physics step, only for modes with an inner loop
  (``inner_loop`` True), e.g. a joint-velocity servo running at the actuators' 1 kHz under a
  100 Hz velocity command; ``d`` is the :class:`~kdtransfer.sim.engine.SimEngine` (or an
  ``MjData``: both have ``qpos``, ``qvel``, ``ctrl``); it reads the state from ``d`` and writes
  ``d.ctrl``. A mode whose ``actuate`` reads more of ``d`` than ``qpos``/``qvel``/``time``
  (kinematics, contacts, ...) says so with ``reads_kinematics = True`` (assumed when the
  attribute is missing): the runner then runs the engine's ``step1`` before it, so that those
  quantities belong to the current step.

A mode is built as ``COMMAND_MODES[name](robot, dt)`` (the controller's robot model, the physics
step in s); register a new one by adding its class to :data:`COMMAND_MODES`.

Only ``"torque"`` exists so far: ``ControlOutput.tau`` goes straight to the motors and is held
between controller ticks (zero-order hold, like the Gen2's torque API). MuJoCo clamps ``ctrl``
to the motors' ``ctrlrange``; the log keeps the controller's own, unclamped τ so that limit
violations stay visible.
"""

from __future__ import annotations

from kdtransfer.exceptions import ParameterError, SimulationError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ControlOutput
from kdtransfer.robot.model import RobotModel


class TorqueCommand:
    """``ControlOutput.tau`` (N·m) to the joint motors, held until the next controller tick."""

    name = "torque"
    inner_loop = False
    reads_kinematics = False

    def __init__(self, robot: RobotModel, dt: float) -> None:
        self.nv = robot.nv

    def set(self, out: ControlOutput, ctrl: FloatArray) -> FloatArray:
        tau = out.tau
        if getattr(tau, "shape", None) != (self.nv,):
            raise SimulationError(
                f"controller returned tau of shape {getattr(tau, 'shape', type(tau))}, "
                f"expected ({self.nv},)"
            )
        ctrl[:] = tau
        return tau

    def actuate(self, d: object) -> None:  # pragma: no cover - no inner loop in torque mode
        return None


def _modes() -> dict[str, type]:
    from kdtransfer.sim.velocity_servo import VelocityServo

    return {"torque": TorqueCommand, "velocity": VelocityServo}


COMMAND_MODES = _modes()


def make_command(mode: str, robot: RobotModel, dt: float):
    """The command mode named ``mode`` (one of :data:`COMMAND_MODES`)."""
    if mode not in COMMAND_MODES:
        raise ParameterError(f"command must be one of {tuple(COMMAND_MODES)}, got {mode!r}")
    return COMMAND_MODES[mode](robot, dt)
