"""What of a tick's state and setpoint the admittance controller acts on, checked in order.

:meth:`TickInputs.state` then :meth:`TickInputs.setpoint` reject, with the first reason found:

1. a state the shared :class:`~kdtransfer.control.shared.input_checks.InputChecker` rejects,
   or whose time ``t`` (s, when finite) is earlier than the last accepted state's
   (``INVALID_STATE``);
2. any tick after the latched fault, until ``reset()`` (``FAULT_LATCHED``);
3. a setpoint the checker rejects (``INVALID_SETPOINT``);
4. the setpoint's time stamp by :class:`~kdtransfer.control.shared.setpoint_clock.SetpointClock`
   (not finite or going back: ``INVALID_SETPOINT``; repeated for ``stale_timeout``:
   ``STALE_SETPOINT``; for ``latch_timeout``: ``FAULT_LATCHED``).

Between the two calls the controller takes its posture reference from the first accepted q
(so a latched or rejected setpoint still sets it). A rejected tick gets the safe output, fed
with what of the state is still usable (:func:`usable_parts`).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from kdtransfer.control.shared.input_checks import MAX_MEASURED_FORCE, InputChecker, InvalidInput
from kdtransfer.control.shared.setpoint_clock import SetpointClock
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ControllerStatus, RobotState
from kdtransfer.robot.limits import JointLimits

StateParts = tuple[FloatArray, FloatArray, float, FloatArray | None]  # q, v, force, tangential
SetpointParts = tuple[FloatArray, FloatArray, FloatArray, float]  # p, v, a, force


class Rejection(NamedTuple):
    """Why a tick is not acted on: its ``status`` and ``reason``, and for a rejected state the
    usable ``q`` (rad) and ``force`` (N), None when unusable."""

    status: ControllerStatus
    reason: str
    q: FloatArray | None = None
    force: float | None = None


class TickInputs:
    """The checks of the module docstring for a robot with ``limits``, at period ``dt`` (s),
    with the setpoint clock's ``stale_timeout`` and ``latch_timeout`` (s)."""

    def __init__(
        self, limits: JointLimits, dt: float, stale_timeout: float, latch_timeout: float
    ) -> None:
        self.checker = InputChecker(limits)
        self.clock = SetpointClock(dt, stale_timeout, latch_timeout)
        self.reset()

    def reset(self) -> None:
        """No state seen yet; the setpoint clock reset (fault cleared)."""
        self.clock.reset()
        self._last_state_t: float | None = None

    def state(self, state: Any) -> StateParts | Rejection:
        """Check 1: (q, v, force, tangential) of an accepted ``state``, else the rejection."""
        parsed = self.checker.state(state)
        if isinstance(parsed, InvalidInput):
            return Rejection(
                ControllerStatus.INVALID_STATE,
                parsed.reason,
                *usable_parts(self.checker, state, parsed),
            )
        st = finite_or_none(getattr(state, "t", None))
        if st is not None and self._last_state_t is not None and st < self._last_state_t:
            return Rejection(
                ControllerStatus.INVALID_STATE, "state time went back", parsed[0], parsed[2]
            )
        self._last_state_t = st
        return parsed

    def setpoint(self, setpoint: Any) -> SetpointParts | Rejection:
        """Checks 2 to 4: (p, v, a, force) of an accepted ``setpoint``, else the rejection
        (without q and force: the state's are usable)."""
        if self.clock.latched:
            return Rejection(ControllerStatus.FAULT_LATCHED, "latched: call reset()")
        sp = self.checker.setpoint(setpoint)
        if isinstance(sp, InvalidInput):
            return Rejection(ControllerStatus.INVALID_SETPOINT, sp.reason)
        stale = self.clock.check(setpoint.t)
        if stale is not None:
            return Rejection(*stale)
        return sp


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
