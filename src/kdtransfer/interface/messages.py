"""Data passed across the controller boundary: robot state in, setpoint in, command out.

Units: joint positions in rad, velocities in rad/s, torques in N·m, positions in the surface
frame in m, forces in N. The *surface frame* has its x and y axes in the drawing plane and its
z axis along the outward surface normal (pointing from the table towards the pen); the normal
force ``force`` is the pressing force, positive when the pen pushes into the surface.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kdtransfer.interface.arrays import FloatArray


class ControllerStatus(enum.Enum):
    """Health of one controller tick. Anything but ``OK`` means the output is a safe fallback."""

    OK = "ok"
    INVALID_STATE = "invalid_state"  # non-finite or wrongly shaped q, v or force
    INVALID_SETPOINT = "invalid_setpoint"  # non-finite, wrongly shaped or absurd setpoint
    STALE_SETPOINT = "stale_setpoint"  # setpoint time did not advance; holding
    QP_RELAXED = "qp_relaxed"  # the QP failed; a relaxed problem or the last torque was used
    CONTACT_LOST = "contact_lost"  # force vanished while drawing; retreating safely
    SAFE_HOLD = "safe_hold"  # gravity compensation + joint damping, force ramped to zero
    FAULT_LATCHED = "fault_latched"  # a persistent fault; needs an explicit ``reset()``

    @property
    def ok(self) -> bool:
        return self is ControllerStatus.OK


class ControlFlag(enum.IntFlag):
    """Conditions a tick reports beside its status (``ControlOutput.flags``; 0 = none).

    A tick is healthy (``ControlOutput.ok``) only when its status is ``OK`` and no flag is set.
    Thresholds are the controller's documented constants
    (:mod:`kdtransfer.control.shared.tick_monitor`).
    """

    NONE = 0
    FORCE_CAPPED = enum.auto()  # the requested force is above the force cap; the cap is used
    REFERENCE_INFEASIBLE = (
        enum.auto()
    )  # setpoint too far, too fast or too sharp: tracked at the limit
    TRACKING_DEGRADED = enum.auto()  # path/force error above threshold or a limit active too long
    APPROACH_TIMEOUT = enum.auto()  # no contact within the approach timeout
    FORCE_SENSOR_IMPLAUSIBLE = enum.auto()  # force reading contradicts the kinematics or sign
    JOINT_LIMIT_SOFT = enum.auto()  # the joint limits could only be met as soft bounds this tick
    CONTACT_CHATTER = enum.auto()  # repeated short contact losses


class ContactPhase(enum.Enum):
    """Phase of the drawing task as the controller sees it."""

    APPROACH = "approach"  # free space, moving towards the surface at a limited speed
    RAMP_UP = "ramp_up"  # contact detected; the force reference rises at a limited rate
    DRAW = "draw"  # force and in-plane path tracked
    RAMP_DOWN = "ramp_down"  # force reference falls to zero
    LIFT = "lift"  # moving away from the surface


@dataclass(slots=True)
class RobotState:
    """Measured state of the arm at one tick.

    Attributes:
        q: joint positions, shape (nv,), rad.
        v: joint velocities, shape (nv,), rad/s.
        force: measured normal contact force at the pen tip, N (>= 0 when pressing).
        tangential: measured tangential force at the tip in surface x, y, N (optional).
        t: time stamp of the measurement, s.
        wrench: measured contact wrench on the pen tip (optional), shape (6,): the force
            (N) then the torque about the tip (N·m) that the surface exerts on the pen, in the
            world frame (a wrist F/T reading transported to the tip). For controllers and
            estimators that use the force direction; ``force`` stays the scalar normal force.
    """

    q: FloatArray
    v: FloatArray
    force: float = 0.0
    tangential: FloatArray | None = None
    t: float = 0.0
    wrench: FloatArray | None = None


@dataclass(slots=True)
class Setpoint:
    """Reference for one tick, in the surface frame.

    Attributes:
        p: in-plane pen-tip position (x, y), m.
        v: in-plane velocity, m/s.
        a: in-plane acceleration, m/s².
        force: desired normal pressing force, N (0 = no contact wanted).
        t: time at which the setpoint was issued, s, or None for untimed setpoints. When given,
            a controller flags references whose time stops advancing as stale and treats time
            going backwards as invalid.
    """

    p: FloatArray
    v: FloatArray = field(default_factory=lambda: np.zeros(2))
    a: FloatArray = field(default_factory=lambda: np.zeros(2))
    force: float = 0.0
    t: float | None = None


@dataclass(slots=True)
class ControlOutput:
    """What a controller returns every tick; ``step()`` always returns one, never raises.

    Attributes:
        tau: joint torque command, shape (nv,), N·m (zeros for velocity-level controllers).
        status: health of this tick.
        info: diagnostics (``solve_us``, ``iterations``, ``phase``, ``force_error`` ...).
        qdot: joint velocity command, shape (nv,), rad/s, for velocity-level controllers.
        flags: :class:`ControlFlag` conditions of this tick (0 when none).
    """

    tau: FloatArray
    status: ControllerStatus
    info: dict[str, Any] = field(default_factory=dict)
    qdot: FloatArray | None = None
    flags: ControlFlag = ControlFlag.NONE

    @property
    def ok(self) -> bool:
        """True when the status is ``OK`` and no :class:`ControlFlag` is raised."""
        return self.status is ControllerStatus.OK and not self.flags
