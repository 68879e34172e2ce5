"""What a tick reports beside its status: the :class:`~kdtransfer.interface.messages.ControlFlag`
laws.

Every threshold is a named constant here (units in the name or the comment). Per tick, from the
setpoint as given, the tip in the believed surface frame (x, y in the plane, z the height
above it) and the phase:

* ``FORCE_CAPPED``: requested force > f_cap (the cap is used instead).
* ``REFERENCE_INFEASIBLE``: |v_ref| > ``CARTESIAN_SPEED_LIMIT_M_S``, |a_ref| >
  ``CARTESIAN_ACCEL_LIMIT_M_S2``, or the in-plane distance from the tip to p_ref >
  ``REFERENCE_DISTANCE_M``: the reference is tracked at the limits (the plane task's saturated
  error and reference), not jumped to.
* ``TRACKING_DEGRADED``: in DRAW, |f_ref − f| > max(``FORCE_ERROR_N``, ``FORCE_ERROR_REL`` f_ref)
  or the in-plane error > ``PATH_ERROR_M``, or a joint or torque bound active, for longer than
  ``DEGRADED_AFTER_S`` without a break.
* ``CONTACT_CHATTER``: in RAMP_UP or DRAW, ``CHATTER_GAPS`` separate gaps (the force falling
  below max(``NO_CONTACT_FORCE_N``, ``CHATTER_FRACTION`` f_ref)) start within
  ``CHATTER_WINDOW_S``; raised for ``CHATTER_HOLD_S`` after the last such gap. Gaps shorter than
  the phase machine's loss time are not contact losses, but their repetition is chatter.
* ``APPROACH_TIMEOUT``: longer than the controller's ``approach_timeout`` in APPROACH.
* ``FORCE_SENSOR_IMPLAUSIBLE``: for longer than ``IMPLAUSIBLE_AFTER_S`` without a break, the
  (tared) force < −``NEGATIVE_FORCE_N`` (wrong sign), or the tip more than
  :func:`contact_tolerance` below the believed surface while the force says there is no
  contact (f < ``NO_CONTACT_FORCE_N``); or, in DRAW with the reference moving faster than
  ``FROZEN_MIN_SPEED_M_S``, the reading repeating exactly for ``FROZEN_AFTER_S`` (a frozen
  sensor: a sliding contact never gives the same reading twice in a row for that long).
  The first two latch (:attr:`TickMonitor.sensor_fault`) until ``reset()``: the controller
  then holds, since pressing on a reading of the wrong sign or none at all is unsafe. A frozen
  reading and a free-space reading above the tare range raise the flag while they last, and
  the stroke goes on (a frozen reading keeps the last force, which the cap still bounds).

The tolerance below the believed plane covers an untold offset of ``SURFACE_OFFSET_TOL_M`` and an
untold tilt of ``SURFACE_TILT_TOL_DEG`` about any in-plane axis through the surface origin:
tol(x, y) = offset + tan(tilt) · ‖(x, y)‖ + ``SINK_TOL_M`` (the contact's own compliance).

The force-sensor tare (:class:`~kdtransfer.control.shared.force_tare.ForceTare`): in APPROACH,
while the tip is more than ``TARE_HEIGHT_M`` above the believed plane (no contact possible
within the tolerances above), the reading is averaged with time constant ``TARE_TIME_S``
(readings within ±``MAX_TARE_N`` of the average only; a reading outside raises the flag for
that tick); the average, limited to ±``MAX_TARE_N``, is the bias subtracted from every later
reading until ``reset()`` — once it exceeds ``TARE_DEADBAND_N``: below that a free-space
reading is the pen's own inertia and sensor noise (under the contact floor), and subtracting
it would only add that transient as a constant offset to the force loop.
"""

from __future__ import annotations

import math
from collections import deque

from kdtransfer.control.shared.force_tare import ForceTare
from kdtransfer.interface.messages import ContactPhase, ControlFlag
from kdtransfer.tracking.limits import GEN2_MAX_LINEAR_SPEED

CARTESIAN_SPEED_LIMIT_M_S = GEN2_MAX_LINEAR_SPEED  # Gen2 spec sheet (tracking.limits' table)
CARTESIAN_ACCEL_LIMIT_M_S2 = 5.0  # the largest reference acceleration tracked as given
REFERENCE_DISTANCE_M = 0.01  # in-plane tip-to-reference distance tracked as given
FORCE_ERROR_N = 1.0
FORCE_ERROR_REL = 0.25
PATH_ERROR_M = 0.005
DEGRADED_AFTER_S = 0.1
NEGATIVE_FORCE_N = 0.5
NO_CONTACT_FORCE_N = 0.2
FROZEN_AFTER_S = 0.1
FROZEN_MIN_SPEED_M_S = 0.005
IMPLAUSIBLE_AFTER_S = 0.02
CHATTER_FRACTION = 0.1
CHATTER_GAPS = 3
CHATTER_WINDOW_S = 0.5
CHATTER_HOLD_S = 0.5
SURFACE_OFFSET_TOL_M = 0.01
SURFACE_TILT_TOL_DEG = 15.0
SINK_TOL_M = 0.005
TARE_HEIGHT_M = 0.012  # above the believed plane + the 1 cm untold-offset tolerance
TARE_TIME_S = 0.05
MAX_TARE_N = 1.5
TARE_DEADBAND_N = 0.05
_APPROACH, _RAMP_UP, _DRAW = ContactPhase.APPROACH, ContactPhase.RAMP_UP, ContactPhase.DRAW
# the flags as plain ints: IntFlag arithmetic costs µs per operation in the tick
_CAPPED = int(ControlFlag.FORCE_CAPPED)
_INFEASIBLE = int(ControlFlag.REFERENCE_INFEASIBLE)
_DEGRADED = int(ControlFlag.TRACKING_DEGRADED)
_TIMEOUT = int(ControlFlag.APPROACH_TIMEOUT)
_SENSOR = int(ControlFlag.FORCE_SENSOR_IMPLAUSIBLE)
_CHATTER = int(ControlFlag.CONTACT_CHATTER)
_FLAG_OF: dict[int, ControlFlag] = {0: ControlFlag.NONE}
_SPEED, _ACCEL = CARTESIAN_SPEED_LIMIT_M_S, CARTESIAN_ACCEL_LIMIT_M_S2


def as_flag(bits: int) -> ControlFlag:
    """The :class:`ControlFlag` of an int bit set (cached: building one costs µs)."""
    flag = _FLAG_OF.get(bits)
    if flag is None:
        flag = _FLAG_OF[bits] = ControlFlag(bits)
    return flag


_TAN_TILT = math.tan(math.radians(SURFACE_TILT_TOL_DEG))


def contact_tolerance(x: float, y: float) -> float:
    """How far (m) below the believed plane the tip may be, at (x, y) in it, before a force
    reading of no contact is implausible (module docstring)."""
    return SURFACE_OFFSET_TOL_M + _TAN_TILT * math.hypot(x, y) + SINK_TOL_M


class TickMonitor:
    """Raises the flags of the module docstring; one per controller, ``reset()`` with it.

    Args:
        dt: control period, s.
        force_cap: the controller's force cap, N.
        approach_timeout: s in APPROACH before ``APPROACH_TIMEOUT`` (``math.inf``: never).
    """

    def __init__(self, dt: float, force_cap: float, approach_timeout: float) -> None:
        self.dt = dt
        self.force_cap = force_cap
        self.approach_timeout = approach_timeout
        self._tare = ForceTare(dt, TARE_TIME_S, MAX_TARE_N, TARE_DEADBAND_N, MAX_TARE_N, True)
        self.reset()

    def reset(self) -> None:
        self.bias = 0.0  # N, the tared force-sensor offset
        self._tare.reset()
        self._approach_s = 0.0
        self._degraded_s = 0.0
        self._frozen_s = 0.0
        self._implausible_s = 0.0
        self.tare_outlier = False
        self._last_f = math.nan
        self.sensor_fault = False  # latched: the force reading cannot be trusted
        self._t = 0.0  # s since reset, advanced by flags()
        self._in_gap = False
        self._gap_starts: deque[float] = deque(maxlen=CHATTER_GAPS)
        self._chatter_until = -math.inf

    def tare(self, f_raw: float, phase: ContactPhase, height: float) -> float:
        """Update the bias in free space (module docstring); returns the tared reading, N."""
        self.tare_outlier = False
        if phase is ContactPhase.APPROACH and height > TARE_HEIGHT_M:
            self.tare_outlier = not self._tare.sample(f_raw)
            self.bias = self._tare.bias
        return f_raw - self.bias

    def flags(
        self,
        phase: ContactPhase,
        f_request: float,
        f_meas: float,
        f_ref: float,
        distance: float,
        speed: float,
        accel: float,
        x: float,
        y: float,
        z: float,
        limit_active: bool,
    ) -> int:
        """This tick's flags. Arguments: the phase after this tick, the requested force and
        the tared measured force (N), the rate-limited force reference (N), the in-plane
        distance from the tip to the reference (m), the reference's speed (m/s) and
        acceleration (m/s²) as given, the tip (x, y, z) in the believed surface frame (m),
        and whether a joint or torque bound is active at the solution. Returns the flags as
        an int bit set (:func:`as_flag` makes the :class:`ControlFlag`)."""
        dt = self.dt
        self._t = t = self._t + dt
        flags = _CAPPED if f_request > self.force_cap else 0
        if speed > _SPEED or accel > _ACCEL or distance > REFERENCE_DISTANCE_M:
            flags |= _INFEASIBLE
        if phase is _APPROACH:
            self._approach_s += dt
            if self._approach_s > self.approach_timeout:
                flags |= _TIMEOUT
        elif self._approach_s:
            self._approach_s = 0.0
        if phase is _DRAW:
            tol = FORCE_ERROR_REL * f_ref
            bad_force = abs(f_ref - f_meas) > (tol if tol > FORCE_ERROR_N else FORCE_ERROR_N)
            if bad_force or distance > PATH_ERROR_M or limit_active:
                self._degraded_s += dt
                if self._degraded_s > DEGRADED_AFTER_S:
                    flags |= _DEGRADED
            elif self._degraded_s:
                self._degraded_s = 0.0
            if speed > FROZEN_MIN_SPEED_M_S and f_meas == self._last_f:
                self._frozen_s += dt
                if self._frozen_s > FROZEN_AFTER_S:
                    flags |= _SENSOR
            elif self._frozen_s:
                self._frozen_s = 0.0
            in_contact = True
        else:
            self._degraded_s = self._frozen_s = 0.0
            in_contact = phase is _RAMP_UP
        if in_contact:  # RAMP_UP or DRAW
            floor = CHATTER_FRACTION * f_ref
            gap = f_meas < (floor if floor > NO_CONTACT_FORCE_N else NO_CONTACT_FORCE_N)
            if gap and not self._in_gap:
                starts = self._gap_starts
                starts.append(t)
                if len(starts) == CHATTER_GAPS and t - starts[0] <= CHATTER_WINDOW_S:
                    self._chatter_until = t + CHATTER_HOLD_S
            self._in_gap = gap
        else:
            self._in_gap = False
        if t <= self._chatter_until:
            flags |= _CHATTER
        self._last_f = f_meas
        if f_meas < -NEGATIVE_FORCE_N or (
            f_meas < NO_CONTACT_FORCE_N and z < -contact_tolerance(x, y)
        ):
            self._implausible_s += dt
            if self._implausible_s > IMPLAUSIBLE_AFTER_S:
                self.sensor_fault = True
        elif self._implausible_s:
            self._implausible_s = 0.0
        if self.sensor_fault or self.tare_outlier:
            flags |= _SENSOR
        return flags
