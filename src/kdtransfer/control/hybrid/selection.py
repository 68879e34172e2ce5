"""Per-axis force/motion selection of the hybrid controller, and the tool axis that presses.

Raibert and Craig's selection ("Hybrid position/force control of manipulators", ASME J. Dyn.
Sys. Meas. Control, 1981), in the surface frame (x̂, ŷ, n̂): every axis is either
motion-controlled or force-controlled, and so is every rotation about them.

* The normal n̂ is always force-controlled: it carries the QP's contact-force variable, the
  contact-phase machine and the force cap (:class:`~.tasks.contact_force.ContactForceTask`).
* The in-plane axes x̂, ŷ are motion-controlled by default (the setpoint's path,
  :class:`~.tasks.plane_position.PlanePositionTask`); one of them may instead be
  force-controlled (``force=("n", "x")``): explicit force control on the measured tangential
  force (:class:`~.tasks.wrench.WrenchTask`; needs ``RobotState.tangential`` or ``wrench``, i.e.
  the wrist F/T), in contact only. The path is then tracked along the other axis; out of
  contact, and beyond ``release_band`` off the path, along both (a push the contact cannot hold
  is taken back).
* Rotations: about x̂ and ŷ the tool's ``tool_axis`` is held along −n̂ by default
  (:class:`~.tasks.pen_axis.PenAxisTask`); ``torque=("rx", "ry")`` leaves them to the measured
  torques instead (the tool complies, e.g. a flat pad settling on the surface; needs
  ``RobotState.wrench``), and ``"rn"`` adds a torque about the normal (a screwdriver).
* ``tool_axis``: which tip-frame axis presses into the surface ("z": a pen; "x" for a tool whose
  frame points x out of its tip). Default: the robot's own ``tool_axis``.

:func:`~.defaults.default_tasks` builds the task list of a selection.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from kdtransfer.control.hybrid.tasks.wrench import WRENCH_AXES
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.surface import TOOL_AXES


@dataclass(frozen=True)
class AxisSelection:
    """Which surface-frame axes are force-controlled (the rest are motion-controlled).

    Attributes:
        force: force-controlled translations, "n" and at most one of "x", "y".
        torque: torque-controlled rotations: () (default), ("rx", "ry") and/or "rn".
        tool_axis: the tip axis pressed along −n̂ ("z", "x", "y"), or None for the robot's.
        wrench_ref: w* (6,) of the force/torque axes other than n̂ (N, N·m; the environment's
            wrench on the tool, surface frame; :class:`~.tasks.wrench.WrenchTask`); the
            normal force comes from the setpoint.
        k_force, k_torque, kd: the wrench task's gains (dimensionless, dimensionless, 1/s).
    """

    force: Sequence[str] = ("n",)
    torque: Sequence[str] = ()
    tool_axis: str | None = None
    wrench_ref: Sequence[float] = field(default=(0.0,) * 6)
    k_force: float = 1.0
    k_torque: float = 1.0
    kd: float = 50.0

    def __post_init__(self) -> None:
        force, torque = tuple(self.force), tuple(self.torque)
        if "n" not in force or not set(force) <= {"n", "x", "y"} or len(set(force)) != len(force):
            raise ParameterError(
                "AxisSelection.force must contain 'n' (the contact force) and at most one of "
                f"'x', 'y' (one in-plane axis keeps the path), got {force!r}"
            )
        if {"x", "y"} <= set(force):
            raise ParameterError(
                "AxisSelection.force: x and y cannot both be force-controlled (the hybrid "
                f"controller tracks its setpoint's path along at least one), got {force!r}"
            )
        if not set(torque) <= {"rx", "ry", "rn"} or len(set(torque)) != len(torque):
            raise ParameterError(
                f"AxisSelection.torque must be distinct names of 'rx', 'ry', 'rn', got {torque!r}"
            )
        if ("rx" in torque) != ("ry" in torque):
            raise ParameterError(
                "AxisSelection.torque: 'rx' and 'ry' go together (the tool axis is either held "
                f"along the normal or left to the torques), got {torque!r}"
            )
        if self.tool_axis is not None and self.tool_axis not in TOOL_AXES:
            raise ParameterError(
                f"AxisSelection.tool_axis must be None or one of {TOOL_AXES}, "
                f"got {self.tool_axis!r}"
            )
        object.__setattr__(self, "force", force)
        object.__setattr__(self, "torque", torque)
        object.__setattr__(self, "wrench_ref", tuple(float(w) for w in self.wrench_ref))

    @property
    def motion_axes(self) -> str:
        """The in-plane axes the path is tracked along: "xy", "x" or "y"."""
        return "".join(a for a in "xy" if a not in self.force)

    @property
    def wrench_axes(self) -> tuple[str, ...]:
        """The axes of the wrench task (force/torque axes other than the normal), in order."""
        chosen = {*self.force, *self.torque} - {"n"}
        return tuple(a for a in WRENCH_AXES if a in chosen)

    @property
    def tilt_compliant(self) -> bool:
        """The rotations about x̂, ŷ are torque-controlled (the tool-axis task is off)."""
        return "rx" in self.torque
