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
from kdtransfer.control.shared.input_checks import InputChecker, _invalid
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.setpoint_clock import SetpointClock
from kdtransfer.control.shared.tick_monitor import TickMonitor
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ControllerStatus, RobotState, Setpoint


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
        if vals[OUT.state_ok] != 1.0:
            reason = self.checker.state(state)
            if not isinstance(reason, str):
                reason = _invalid("state rejected by the value check", q, v)
            return Rejection(
                ControllerStatus.INVALID_STATE,
                getattr(reason, "q", None),
                getattr(reason, "v", None),
                reason,
            )
        st = state.t
        if st is not None:
            if not isinstance(st, (int, float)) or isinstance(st, bool) or not math.isfinite(st):
                return Rejection(ControllerStatus.INVALID_STATE, q, v, "state time not finite")
            if self.last_state_t is not None and st < self.last_state_t:
                return Rejection(ControllerStatus.INVALID_STATE, q, v, "state time went back")
            self.last_state_t = st
        self.state_accepted = True  # q, v and the time stamp are good (the posture may use q)
        last = self.output.last_q
        if last is None:
            self.output.last_q = q.copy()
        else:
            last[:] = q
        if self.clock.latched:
            return Rejection(ControllerStatus.FAULT_LATCHED, q, v, "latched fault: call reset()")
        if sp_error is not None or vals[OUT.setpoint_ok] != 1.0:
            why = sp_error if sp_error is not None else self.checker.setpoint(setpoint)
            if not isinstance(why, str):
                why = "setpoint rejected by the value check"
            return Rejection(ControllerStatus.INVALID_SETPOINT, q, v, why)
        stale = self.clock.check(setpoint.t)
        if stale is not None:
            return Rejection(stale[0], q, v, stale[1])
        if self.monitor.sensor_fault:
            return Rejection(ControllerStatus.SAFE_HOLD, q, v, "force sensor implausible")
        if vals[OUT.overspeed] == 1.0 and f_meas < self.settings.contact_threshold:
            # a joint above 1.05 × its speed limit in free space: brake first. In contact the
            # motion may be the surface's push (a step of the table), which braking would
            # fight with the whole torque box: there the QP's soft joint limits act instead.
            return Rejection(ControllerStatus.SAFE_HOLD, q, v, "joint speed above its limit")
        return None
