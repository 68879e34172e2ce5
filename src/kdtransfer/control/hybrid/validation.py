"""The checks that decide whether a tick is valid, after the kernel has evaluated it.

The kernel's value checks (finite and within bounds, :mod:`kdtransfer.control.shared.input_checks`)
arrive as two 0/1 entries of its output; :meth:`TickValidator.check` turns a failed one into a
reason (by running the readable Python check), then checks the state's time stamp (finite, not
going back), a latched fault, the setpoint's time stamp
(:mod:`~kdtransfer.control.shared.setpoint_clock`),
a latched force-sensor fault and a joint above ``OVERSPEED_FACTOR`` × its speed limit in free
space. The first failure is a :class:`Rejection`: the status, the reason, and the q and v the
hold may still use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kdtransfer.control.hybrid.outputs import TorqueOutput
from kdtransfer.control.hybrid.tick_output import OUT
from kdtransfer.control.shared.input_checks import InputChecker, InvalidInput
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.setpoint_clock import SetpointClock
from kdtransfer.control.shared.tick_monitor import TickMonitor
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ControllerStatus, RobotState, Setpoint

_STATE_OK, _SETPOINT_OK, _OVERSPEED = OUT.state_ok, OUT.setpoint_ok, OUT.overspeed
_finite = math.isfinite


@dataclass(frozen=True, slots=True)
class Rejection:
    """A tick that ends in the safe hold: its status, why, and the q/v the hold may use."""

    status: ControllerStatus
    q: FloatArray | None
    v: FloatArray | None
    reason: str


class TickValidator:
    """The checks of one controller (its checker, setpoint clock, monitor and settings)."""

    def __init__(
        self,
        checker: InputChecker,
        clock: SetpointClock,
        monitor: TickMonitor,
        settings: PhaseSettings,
        output: TorqueOutput,
    ) -> None:
        self.checker, self.clock, self.monitor = checker, clock, monitor
        self.settings, self.output = settings, output
        self.last_state_t: float | None = None
        self.state_accepted = False

    def reset(self) -> None:
        self.last_state_t = None

    def check(
        self,
        vals: list[float],
        state: RobotState,
        setpoint: Setpoint,
        q: FloatArray,
        v: FloatArray,
        sp_error: str | None,
        f_meas: float,
    ) -> Rejection | None:
        """Why this tick must end in the hold, or None for a valid tick. Once the state
        itself is accepted, ``state_accepted`` is True and ``q`` is kept as the hold's last
        valid q, whatever the later checks decide."""
        self.state_accepted = False
        if vals[_STATE_OK] != 1.0:
            why = self.checker.state(state)
            if not isinstance(why, InvalidInput):
                why = InvalidInput("state rejected by the value check", q, v)
            return Rejection(ControllerStatus.INVALID_STATE, why.q, why.v, why.reason)
        st = state.t
        if st is not None:
            if (
                type(st) is not float and (not isinstance(st, (int, float)) or isinstance(st, bool))
            ) or not _finite(st):
                return Rejection(ControllerStatus.INVALID_STATE, q, v, "state time not finite")
            last_t = self.last_state_t
            if last_t is not None and st < last_t:
                return Rejection(ControllerStatus.INVALID_STATE, q, v, "state time went back")
            self.last_state_t = st
        self.state_accepted = True  # q, v and the time stamp are good (the posture may use q)
        output = self.output
        last = output.last_q
        if last is None:
            output.last_q = q.copy()
        else:
            last[...] = q
        clock = self.clock
        if clock.latched:
            return Rejection(ControllerStatus.FAULT_LATCHED, q, v, "latched fault: call reset()")
        if sp_error is not None or vals[_SETPOINT_OK] != 1.0:
            if sp_error is None:
                parsed = self.checker.setpoint(setpoint)
                sp_error = (
                    parsed.reason
                    if isinstance(parsed, InvalidInput)
                    else "setpoint rejected by the value check"
                )
            return Rejection(ControllerStatus.INVALID_SETPOINT, q, v, sp_error)
        stale = clock.check(setpoint.t)
        if stale is not None:
            return Rejection(stale[0], q, v, stale[1])
        if self.monitor.sensor_fault:
            return Rejection(ControllerStatus.SAFE_HOLD, q, v, "force sensor implausible")
        if vals[_OVERSPEED] == 1.0 and f_meas < self.settings.contact_threshold:
            # a joint above 1.05 × its speed limit in free space: brake first. In contact the
            # motion may be the surface's push (a step of the table), which braking would
            # fight with the whole torque box: there the QP's soft joint limits act instead.
            return Rejection(ControllerStatus.SAFE_HOLD, q, v, "joint speed above its limit")
        return None
