"""The simulation engine interface: what the closed loop, the sensors and the mat need of a physics
engine, so that the same :class:`~kdtransfer.sim.Scenario` runs in MuJoCo or in Drake.

``kd.sim.simulate(scenario, engine="mujoco" | "drake")`` picks the engine ("backend" stays the
word for the controller's QP solvers). An engine owns one simulated world: the arm (nv joints,
motor torques), the pen with its tip, the drawing surface and the mat's support. Its state and
its outputs are **live arrays** that the engine updates in place, so the loop binds them once and
reads them every physics step without a call:

* ``qpos``, ``qvel`` (nv,): joint angles rad and velocities rad/s *before* the next step;
* ``ctrl`` (nv,): the motor torques N·m applied during the next :meth:`SimEngine.step`
  (written by the command mode; an engine clamps them to its motors' range, as a real drive);
* ``pen_force`` (3,): the net force of the surface on the pen tip, world axes, N, from the
  contact solve of the last step (zero without contact);
* ``wrist_force`` (3,): the force the hand (link 6) exerts on the pen, world axes, N, from the
  last step: what a wrist F/T sensor between link 6 and the pen measures, rotated to the world;
* ``constraint_torque`` (nv,): the joint torques of every contact and constraint force of the
  last step, N·m (the "external" torque a momentum observer estimates);
* ``tip_pos`` (3,) m and ``tip_rot`` (9,) (world from tip frame, row-major) of the pen tip;
* ``warning_number`` (len(``warning_names``),): the engine's warning counters (all zero for an
  engine without warnings).

Step protocol. ``step1()`` computes the kinematics and contacts at the current state (the
joint-torque source's Jacobian reads them), ``step2()`` integrates one step ``dt`` under
``ctrl``; ``step()`` is both. An engine for which ``step1`` + ``step2`` differs from ``step``
says so with ``split_required``.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame

ENGINES = ("mujoco", "drake")


@runtime_checkable
class SimEngine(Protocol):
    """One simulated drawing world (see the module docstring for the live arrays).

    Attributes:
        name: ``"mujoco"`` or ``"drake"``.
        dt: physics step, s.
        nv: joints of the arm.
        surface: the true initial surface frame (the controller is not told about it).
        gravity: (3,) m/s², world.
        pen_mass: the simulated pen mass, kg.
        split_required: ``step1`` + ``step2`` is not the same as ``step``.
    """

    name: str
    dt: float
    nv: int
    surface: SurfaceFrame
    gravity: FloatArray
    pen_mass: float
    split_required: bool
    qpos: FloatArray
    qvel: FloatArray
    ctrl: FloatArray
    pen_force: FloatArray
    wrist_force: FloatArray
    constraint_torque: FloatArray
    tip_pos: FloatArray
    tip_rot: FloatArray
    warning_number: NDArray[Any]
    warning_names: tuple[str, ...]
    time: float  # the engine's clock, s (settable: the loop realigns it after a reset)

    def reset(self, q0: FloatArray) -> None:
        """Put the arm at rest at ``q0`` (rad), zero torques, time 0; outputs recomputed."""
        ...

    def step1(self) -> None:
        """Kinematics and contacts at the current state (before the controller reads them)."""
        ...

    def step2(self) -> None:
        """Integrate one step under ``ctrl`` (after :meth:`step1`); outputs updated."""
        ...

    def step(self) -> None:
        """``step1`` then ``step2``."""
        ...

    def tip_jacobian(self, out: FloatArray) -> None:
        """The pen tip's translational Jacobian (3, nv), world axes, at the current kinematics."""
        ...

    def make_mat(self, spec: Any, n_ticks: int, rng: np.random.Generator) -> Any:
        """A :class:`~kdtransfer.sim.SimulatedMat` of ``spec`` on this engine's surface, with
        buffers for ``n_ticks`` physics steps and gain noise from ``rng``."""
        ...

    def capture_mat(self, mat: object, t: float) -> float:
        """Capture one frame of ``mat`` (a :class:`~kdtransfer.sim.SimulatedMat`) from the
        current surface contacts; returns its F_r, N."""
        ...

    def surface_contacts(self) -> list[tuple[float, float, float, float]]:
        """(normal force N, x, y, z m world) of every contact on the surface, positive forces."""
        ...

    def remove_surface(self) -> None:
        """The 'surface removed' fault: nothing collides with the surface any more."""
        ...

    def move_surface(self, offset: float) -> None:
        """The 'surface step' fault: translate the surface ``offset`` m along its normal."""
        ...


def check_engine(name: object) -> str:
    """``name`` if it is one of :data:`ENGINES`, else a ParameterError naming the choices."""
    if name not in ENGINES:
        raise ParameterError(f"engine must be one of {ENGINES}, got {name!r}")
    return str(name)
