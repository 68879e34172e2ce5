"""Joint-speed planning of the scenario constructors' strokes.

A minimum-jerk line of length L in time T moves at v(t) = (L/T) σ'(t/T) (peak 1.875 L/T). Where
that exceeds the joint-speed-feasible speed of :func:`kdtransfer.tracking.joint_speed.
max_feasible_speed` (times ``margin``) at the pen's point, the line is slowed uniformly: T is
scaled by max_t v(t) / (margin · s_max(x(t))) (a uniform slow-down by c divides every speed by
c), and a :class:`JointSpeedWarning` says so. The check uses the given robot (default: the
Gen2) and the surface the controller is told about (the nominal one; default: that robot's
``default_surface()``), the pen perpendicular to it.
"""

from __future__ import annotations

import warnings

import numpy as np

from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel
from kdtransfer.tracking.joint_speed import DEFAULT_MARGIN, max_feasible_speed
from kdtransfer.tracking.limits import DRAWING_MAX_SPEED

CHECK_ABOVE_M_S = DRAWING_MAX_SPEED  # peak speeds up to this are not checked (cheap path)
CHECK_POINTS = 25  # points along the line at which the joint speeds are checked


class JointSpeedWarning(UserWarning):
    """A stroke was slowed so the joints stay within their speed limits."""


def feasible_line_duration(
    length: float,
    duration: float,
    centre: tuple[float, float],
    margin: float = DEFAULT_MARGIN,
    surface: SurfaceFrame | None = None,
    robot: RobotModel | None = None,
) -> tuple[float, float]:
    """(duration to use, s; the feasible peak speed along the line, m/s, NaN if unchecked).

    Lines whose min-jerk peak 1.875 L/T is at most ``CHECK_ABOVE_M_S`` keep their duration
    unchecked; the others are checked at ``CHECK_POINTS`` points and slowed if needed (with a
    :class:`JointSpeedWarning` naming the asked and the feasible peak speed).
    """
    peak = 1.875 * length / duration
    if peak <= CHECK_ABOVE_M_S:
        return duration, float("nan")
    from kdtransfer.sim.runner import default_robot
    from kdtransfer.sim.scenario import min_jerk

    u = np.linspace(0.0, 1.0, CHECK_POINTS)
    pos, vel, _ = min_jerk(u)
    x = centre[0] - length / 2 + length * pos
    pts = np.c_[x, np.full(CHECK_POINTS, centre[1])]
    robot = default_robot() if robot is None else robot
    surface = robot.default_surface() if surface is None else surface
    cap = margin * max_feasible_speed(robot, surface, pts, np.tile([1.0, 0.0], (CHECK_POINTS, 1)))
    speed = length / duration * vel
    ratio = float(np.max(speed / cap))
    feasible_peak = peak / ratio if ratio > 0 else float("inf")
    if ratio <= 1.0:
        return duration, feasible_peak
    slowed = duration * ratio
    warnings.warn(
        f"line of {length * 100:g} cm in {duration:g} s (peak {peak:.3f} m/s) breaks the joint "
        f"speed limits (margin {margin:g}); slowed to {slowed:.3f} s, peak {feasible_peak:.3f} "
        "m/s",
        JointSpeedWarning,
        stacklevel=3,
    )
    return slowed, feasible_peak
