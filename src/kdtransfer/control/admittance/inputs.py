"""What the admittance controller takes from its inputs: the constructor's arguments checked,
and what of a rejected state the safe output can still use."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kdtransfer.control.admittance.law import AdmittanceGains
from kdtransfer.control.shared.input_checks import MAX_MEASURED_FORCE, InputChecker, InvalidInput
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import RobotState
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel


def check_arguments(
    robot: Any, dt: Any, surface: Any, gains: Any, phases: Any, approach_timeout: Any
) -> None:
    """Raise :class:`~kdtransfer.exceptions.ParameterError` naming the first bad argument of
    :class:`~kdtransfer.control.admittance.controller.AdmittanceController`: ``robot`` a
    :class:`RobotModel`, ``dt`` in [1e-3, 0.05] s, ``surface`` a :class:`SurfaceFrame` or
    None, ``gains`` an :class:`AdmittanceGains` or None, ``phases`` a :class:`PhaseSettings`
    or None, ``approach_timeout`` in [0.1, 60] s."""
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


def finite_or_none(x: Any) -> float | None:
    """``x`` as a finite float, or None."""
    try:
        f = float(x)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def usable_parts(
    checker: InputChecker, state: Any, rejected: InvalidInput
) -> tuple[np.ndarray | None, float | None]:
    """What of a rejected state can still be used: q (finite, in range ± slack, with a valid v;
    from the rejection when it carries one, else from the state with its forces set aside)
    and the force (finite and at most ``MAX_MEASURED_FORCE`` N)."""
    q = rejected.q
    if q is None and isinstance(state, RobotState):  # maybe only the forces were bad
        again = checker.state(RobotState(state.q, state.v, 0.0))
        q = again.q if isinstance(again, InvalidInput) else again[0]
    f = finite_or_none(getattr(state, "force", None))
    return q, (f if f is not None and abs(f) <= MAX_MEASURED_FORCE else None)
