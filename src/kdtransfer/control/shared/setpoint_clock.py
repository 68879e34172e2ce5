"""Setpoint time stamps: they must not go back, and they must keep changing.

Both controllers call :meth:`SetpointClock.check` with each valid setpoint's ``t`` once per tick.
A tick whose setpoint has the same time stamp as the previous one's is *stale*. The clock adds
the control period to the stale time on each such tick, and a new time stamp resets it to 0:

    stale time ≥ stale_timeout  →  STALE_SETPOINT (the controller holds),
    stale time ≥ latch_timeout  →  FAULT_LATCHED, which stays until :meth:`reset`.

A time stamp is valid when it is None (an untimed setpoint: never stale) or a finite int or
float (not a bool) that is not earlier than the previous one; anything else gives
INVALID_SETPOINT.
"""

from __future__ import annotations

import math

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ControllerStatus


class SetpointClock:
    """Staleness and monotonicity of setpoint time stamps (s), with the latched fault.

    Args:
        dt: control period, s (added to the stale time per tick with a repeated stamp).
        stale_timeout: stale time, s, from which the controller holds.
        latch_timeout: stale time, s, from which the fault latches; 0 < stale ≤ latch ≤ 10.
    """

    def __init__(self, dt: float, stale_timeout: float, latch_timeout: float) -> None:
        if not (
            isinstance(stale_timeout, (int, float))
            and isinstance(latch_timeout, (int, float))
            and 0.0 < stale_timeout <= latch_timeout <= 10.0
        ):
            raise ParameterError(
                "stale_timeout and latch_timeout must satisfy 0 < stale <= latch <= 10 s"
            )
        self.dt = float(dt)
        self.stale_timeout = float(stale_timeout)
        self.latch_timeout = float(latch_timeout)
        self.reset()

    def reset(self) -> None:
        """No previous stamp, no stale time, fault cleared."""
        self.latched = False
        self.stale_time = 0.0
        self._last: float | None = None

    def check(self, t: object) -> tuple[ControllerStatus, str] | None:
        """None when the tick may go on, else the status and the reason to hold with."""
        if t is None:
            return None
        if (
            type(t) is not float and (not isinstance(t, (int, float)) or isinstance(t, bool))
        ) or not math.isfinite(t):
            return ControllerStatus.INVALID_SETPOINT, "setpoint time not finite"
        last = self._last
        if last is not None and t < last:
            return ControllerStatus.INVALID_SETPOINT, "setpoint time went backwards"
        self.stale_time = self.stale_time + self.dt if t == last else 0.0
        self._last = t
        if self.stale_time >= self.latch_timeout:
            self.latched = True
            return ControllerStatus.FAULT_LATCHED, "references stale: fault latched"
        if self.stale_time >= self.stale_timeout:
            return ControllerStatus.STALE_SETPOINT, "stale setpoint"
        return None
