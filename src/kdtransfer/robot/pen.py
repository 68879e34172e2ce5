"""The pen tool held by the Gen2's KG-2 gripper, and where its tip frame sits.

The pen is a rigid cylinder aligned with the hand axis (the ``-z`` axis of ``j2s6s200_link_6``).
Its tip lies ``flange_to_tip`` beyond the link-6 origin. The tip frame's z axis points out of
the tip along the pen (into the surface when drawing); its x and y axes follow link 6's x and -y.
A tool whose frame convention points another axis along the pen (``tool_axis`` "x": x forward,
as many gripper and sensor frames are defined) gets the tip frame rotated about the hand axis so
that that axis runs along the pen::

    "z": (x_t, y_t, z_t) = (x₆, −y₆, −z₆)      "x": (−z₆, −y₆, −x₆)      "y": (x₆, −z₆, y₆)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.surface import TOOL_AXES

# URDF: j2s6s200_joint_end_effector sits 0.16 m along -z of link 6 (the gripper's grasp point).
GRASP_POINT_FROM_LINK6_M = 0.16


_TIP_AXES = {  # the tip frame's axes (columns) in link-6 coordinates, by the axis along the pen
    "z": np.diag([1.0, -1.0, -1.0]),
    "x": np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]]),
    "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}


@dataclass(frozen=True)
class PenTool:
    """A rigid pen: solid cylinder, uniform density.

    Attributes:
        mass: kg. Default 0.05 kg: a 20 g marker plus a 30 g printed holder (our estimate).
        length: m. Default 0.14 m (a standard marker).
        radius: m. Default 0.006 m.
        tip_beyond_grasp: how far the tip sticks out beyond the grasp point, m (default 0.07).
        tool_axis: the tip-frame axis along the pen, pointing out of the tip (default "z").
    """

    mass: float = 0.05
    length: float = 0.14
    radius: float = 0.006
    tip_beyond_grasp: float = 0.07
    tool_axis: str = "z"

    def __post_init__(self) -> None:
        if self.tool_axis not in TOOL_AXES:
            raise ParameterError(
                f"PenTool.tool_axis must be one of {TOOL_AXES}, got {self.tool_axis!r}"
            )
        for name, lo, hi in (
            ("mass", 0.0, 2.0),
            ("length", 0.01, 0.4),
            ("radius", 0.001, 0.03),
            ("tip_beyond_grasp", 0.0, 0.3),
        ):
            val = getattr(self, name)
            if not (np.isfinite(val) and lo <= val <= hi):
                raise ParameterError(f"PenTool.{name} must be in [{lo}, {hi}], got {val}")
        if self.tip_beyond_grasp > self.length:
            raise ParameterError("PenTool.tip_beyond_grasp cannot exceed the pen length")

    @property
    def tip_distance(self) -> float:
        """Distance from the link-6 origin to the tip along the hand axis, m."""
        return GRASP_POINT_FROM_LINK6_M + self.tip_beyond_grasp

    @property
    def com_distance(self) -> float:
        """Distance from the link-6 origin to the pen's centre of mass, m."""
        return self.tip_distance - 0.5 * self.length

    def tip_placement(self) -> pin.SE3:
        """Tip frame in link-6 coordinates: at (0, 0, -tip_distance), z axis along link-6 -z."""
        rot = _TIP_AXES[self.tool_axis]
        return pin.SE3(rot, np.array([0.0, 0.0, -self.tip_distance]))

    def inertia(self) -> pin.Inertia:
        """Spatial inertia in link-6 coordinates.

        Solid cylinder about its centre: I_axis = m r²/2, I_perp = m (3 r² + L²)/12.
        """
        m, r, ell = self.mass, self.radius, self.length
        i_perp = m * (3 * r**2 + ell**2) / 12.0
        i_axis = 0.5 * m * r**2
        com = np.array([0.0, 0.0, -self.com_distance])
        return pin.Inertia(m, com, np.diag([i_perp, i_perp, i_axis]))
