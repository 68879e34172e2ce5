"""The checks of the hybrid controller's constructor arguments (each raises ParameterError
naming the argument, the expected range or type, and the value got)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kdtransfer.control.hybrid.gains import HybridGains
from kdtransfer.control.hybrid.solvers import QPBackend
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.control.shared.touchdown import TouchdownSettings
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
    friction_coefficient: Any,
    friction_compensation: Any,
    posture: Any,
    backend: Any,
    max_qp_failures: Any,
    closed_form: Any,
    approach_timeout: Any,
    touchdown: Any = None,
    surface_estimate: Any = None,
) -> FloatArray | None:
    """Raise ParameterError on the first invalid argument; return the posture as an array."""
    if not isinstance(robot, RobotModel):
        raise ParameterError("robot must be a kdtransfer RobotModel (kd.robot.kinova_gen2())")
    if not (isinstance(dt, (int, float)) and 1e-4 <= dt <= 0.05):
        raise ParameterError(f"dt must be in [1e-4, 0.05] s, got {dt}")
    if not (isinstance(friction_coefficient, (int, float)) and 0.0 <= friction_coefficient <= 2.0):
        raise ParameterError(f"friction_coefficient must be in [0, 2], got {friction_coefficient}")
    if friction_compensation not in ("model", "measured", "none"):
        raise ParameterError(
            "friction_compensation must be 'model', 'measured' or 'none', "
            f"got {friction_compensation!r}"
        )
    if not (isinstance(max_qp_failures, int) and 0 <= max_qp_failures <= 100):
        raise ParameterError(f"max_qp_failures must be an int in [0, 100], got {max_qp_failures}")
    if not isinstance(closed_form, bool):
        raise ParameterError(f"closed_form must be True or False, got {closed_form!r}")
    if not (isinstance(approach_timeout, (int, float)) and approach_timeout > 0.0):
        raise ParameterError(
            f"approach_timeout must be a number of seconds > 0, got {approach_timeout!r}"
        )
    for name, value, kind in (
        ("surface", surface, SurfaceFrame),
        ("gains", gains, HybridGains),
        ("phases", phases, PhaseSettings),
        ("backend", backend, QPBackend),
        ("touchdown", touchdown, TouchdownSettings),
        ("surface_estimate", surface_estimate, SurfaceEstimateSettings),
    ):
        if value is not None and not isinstance(value, kind):
            raise ParameterError(f"{name} must be a {kind.__name__} or None, got {value!r}")
    if posture is None:
        return None
    try:
        arr = np.asarray(posture, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.shape != (robot.nv,) or not np.isfinite(arr).all():
        raise ParameterError(f"posture must be a finite array of shape ({robot.nv},) or None")
    return arr
