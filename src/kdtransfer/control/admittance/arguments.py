"""The checks of the admittance controller's constructor arguments: each raises
:class:`~kdtransfer.exceptions.ParameterError` naming the argument, the type or range expected
and the value got."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kdtransfer.control.admittance.law import AdmittanceGains
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel


def check_arguments(
    robot: Any,
    dt: Any,
    surface: Any,
    gains: Any,
    phases: Any,
    approach_timeout: Any,
    surface_estimate: Any = None,
    pen_follows_surface: Any = False,
) -> None:
    """Raise on the first bad argument of
    :class:`~kdtransfer.control.admittance.controller.AdmittanceController`: ``robot`` a
    :class:`RobotModel` with tool axis z, ``dt`` in [1e-3, 0.05] s, ``surface`` a
    :class:`SurfaceFrame` or None, ``gains`` an :class:`AdmittanceGains` or None, ``phases`` a
    :class:`PhaseSettings` or None, ``approach_timeout`` in [0.1, 60] s, ``surface_estimate`` a
    :class:`SurfaceEstimateSettings` or None, ``pen_follows_surface`` a bool."""
    if not isinstance(robot, RobotModel):
        raise ParameterError("robot must be a kdtransfer RobotModel (kd.robot.kinova_gen2())")
    if robot.tool_axis != "z":
        raise ParameterError(
            f"robot.tool_axis must be 'z' for the admittance controller (it keeps the tip's z "
            f"axis along −n̂), got {robot.tool_axis!r}: use the hybrid controller"
        )
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and 1e-3 <= dt <= 0.05):
        raise ParameterError(f"dt must be in [1e-3, 0.05] s, got {dt}")
    if surface is not None and not isinstance(surface, SurfaceFrame):
        raise ParameterError("surface must be a SurfaceFrame or None")
    if gains is not None and not isinstance(gains, AdmittanceGains):
        raise ParameterError("gains must be an AdmittanceGains or None")
    if phases is not None and not isinstance(phases, PhaseSettings):
        raise ParameterError("phases must be a PhaseSettings or None")
    ok_timeout = isinstance(approach_timeout, (int, float)) and math.isfinite(approach_timeout)
    if not (ok_timeout and 0.1 <= approach_timeout <= 60.0):
        raise ParameterError(f"approach_timeout must be in [0.1, 60] s, got {approach_timeout!r}")
    if surface_estimate is not None and not isinstance(surface_estimate, SurfaceEstimateSettings):
        raise ParameterError(
            f"surface_estimate must be a SurfaceEstimateSettings or None, "
            f"got {type(surface_estimate).__name__}"
        )
    if not isinstance(pen_follows_surface, bool):
        raise ParameterError(
            f"pen_follows_surface must be True or False, got {pen_follows_surface!r}"
        )


def check_posture(posture: Any, nv: int) -> FloatArray:
    """``posture`` (rad) as a float array; raise unless it is finite and of shape (nv,)."""
    post = np.asarray(posture, dtype=float)
    if post.shape != (nv,) or not np.all(np.isfinite(post)):
        got = "non-finite values" if post.shape == (nv,) else f"shape {post.shape}"
        raise ParameterError(f"posture must be a finite vector of shape ({nv},), got {got}")
    return post
