"""Where a tool is mounted on an arm, kept apart from the link it is fixed to.

The controller's Pinocchio model carries the tool as part of the last link's inertia; the MuJoCo
model keeps it as its own welded body (so a scenario can change the tool's mass and the wrist
force/torque sensor sits between link and tool). :class:`ToolBody` holds what the MJCF
generator needs for that: the joint the tool is fixed to, the mount frame in that joint's frame,
the tool's spatial inertia in the mount frame and its length along the mount's +z axis (the tip
sits at ``(0, 0, length)`` of the mount frame, with the mount's orientation).
"""

from __future__ import annotations

from dataclasses import dataclass

import pinocchio as pin


@dataclass(frozen=True)
class ToolBody:
    """A rigid tool welded to joint ``joint``'s body.

    Attributes:
        joint: Pinocchio joint index of the body the tool is fixed to.
        mount: the tool's base frame in that joint's frame (its +z axis points along the tool).
        inertia: spatial inertia of the tool alone, in the mount frame (mass 0: a bare frame).
        length: m, mount origin to tool tip along the mount's +z axis.
        radius: m, the tool's radius (drawn as a cylinder).
    """

    joint: int
    mount: pin.SE3
    inertia: pin.Inertia
    length: float
    radius: float
