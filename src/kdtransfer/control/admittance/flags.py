"""The admittance controller's tracking flags and the force ceiling.

Per tick (:class:`~kdtransfer.interface.messages.ControlFlag`):

* ``FORCE_CAPPED`` — the requested force is above f_max = (1 − ``CAP_HEADROOM``)·cap, the
  ceiling of the force reference (the headroom keeps the true force, with its tracking
  overshoot at the stroke start, under the cap in the world).
* ``REFERENCE_INFEASIBLE`` — the setpoint is more than ``TARGET_DISTANCE_LIMIT`` from the tip in
  the plane while in contact (or more than ``PRE_CONTACT_REACH`` at any time),
  ‖v_ref‖ > ``TIP_SPEED_LIMIT`` or ‖a_ref‖ > ``TIP_ACCEL_LIMIT``
  (:mod:`~kdtransfer.control.admittance.limits`); it is then tracked at those limits.
* ``TRACKING_DEGRADED`` — in DRAW, for longer than ``DEGRADED_AFTER_S``: the in-plane path
  error above ``PATH_ERROR_M`` or the force error |f_ref − f| above max(``FORCE_ERROR_N``,
  ``FORCE_ERROR_REL``·f_ref) (the thresholds ``*_N``, ``*_M``, ``*_S`` are the hybrid
  controller's, :mod:`~kdtransfer.control.shared.tick_monitor`; the relative force error is
  looser there); or a Cartesian or joint limit active for longer than ``LIMIT_ACTIVE_TIME`` in
  any stage (a separate timer: the velocity-level limits are active for a while on any large
  re-pose); or the pre-contact pose was given up and the pen approaches from where it is.
* ``APPROACH_TIMEOUT`` — no contact ``approach_timeout`` s after the approach started (stage
  ``"timeout"``, :mod:`~kdtransfer.control.admittance.stages`).
* ``FORCE_SENSOR_IMPLAUSIBLE`` — :mod:`~kdtransfer.control.admittance.force_sensor`.
"""

from __future__ import annotations

import math

from kdtransfer.control.admittance.limits import TIP_ACCEL_LIMIT, TIP_SPEED_LIMIT
from kdtransfer.control.shared.tick_monitor import (
    DEGRADED_AFTER_S,
    FORCE_ERROR_N,
    PATH_ERROR_M,
)
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase, ControlFlag

CAP_HEADROOM = 0.2  # of the force cap: room for the stick-slip overshoot at the stroke start
TARGET_DISTANCE_LIMIT = 0.02  # m
FORCE_ERROR_REL = 0.2  # of f_ref
LIMIT_ACTIVE_TIME = 0.2  # s


def request_flags(
    f_request: float, f_max: float, v_ref: FloatArray, a_ref: FloatArray
) -> ControlFlag:
    """``FORCE_CAPPED`` and the speed and acceleration part of ``REFERENCE_INFEASIBLE`` for
    the setpoint as given: requested force (N), f_max (N), v_ref (m/s), a_ref (m/s²)."""
    flags = ControlFlag.NONE
    if f_request > f_max:
        flags |= ControlFlag.FORCE_CAPPED
    if math.hypot(float(v_ref[0]), float(v_ref[1])) > TIP_SPEED_LIMIT or (
        math.hypot(float(a_ref[0]), float(a_ref[1])) > TIP_ACCEL_LIMIT
    ):
        flags |= ControlFlag.REFERENCE_INFEASIBLE
    return flags


class Timer:
    """Time a condition has held without interruption, s."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.t = 0.0

    def update(self, active: bool) -> float:
        self.t = self.t + self.dt if active else 0.0
        return self.t


class TrackingMonitor:
    """``TRACKING_DEGRADED`` and ``APPROACH_TIMEOUT`` of the module docstring, at period ``dt``
    (s); ``reset()`` with the controller."""

    def __init__(self, dt: float) -> None:
        self._force = Timer(dt)
        self._path = Timer(dt)
        self._limit = Timer(dt)

    def reset(self) -> None:
        for timer in (self._force, self._path, self._limit):
            timer.t = 0.0

    def flags(
        self,
        stage: str,
        phase: ContactPhase,
        f_ref: float,
        f_meas: float,
        distance: float,
        limit_active: bool,
        pre_incomplete: bool,
    ) -> ControlFlag:
        """This tick's flags: the stage and phase after the tick, the force reference and the
        tared force (N), the in-plane distance to the setpoint (m), whether a limit was
        active, and whether the pre-contact pose was given up."""
        flags = ControlFlag.NONE
        drawing = phase is ContactPhase.DRAW
        bad_f = drawing and abs(f_ref - f_meas) > max(FORCE_ERROR_N, FORCE_ERROR_REL * f_ref)
        bad_p = drawing and distance > PATH_ERROR_M
        t_f = self._force.update(bad_f)
        t_p = self._path.update(bad_p)
        t_l = self._limit.update(limit_active)
        late = pre_incomplete and stage == "approach"  # pre-contact pose not reached
        if t_f > DEGRADED_AFTER_S or t_p > DEGRADED_AFTER_S or t_l > LIMIT_ACTIVE_TIME or late:
            flags |= ControlFlag.TRACKING_DEGRADED
        if stage == "timeout":
            flags |= ControlFlag.APPROACH_TIMEOUT
        return flags
