"""How far the admittance controller trusts its force reading: the tare and the plausibility rules.

**Tare** (the shared law of :class:`~kdtransfer.control.shared.force_tare.ForceTare`, with the
admittance controller's parameters, :func:`admittance_tare`): the bias b is the plain running
mean (no time constant, no dead band) of the readings taken while the stroke is approaching at
constant speed (stage ``"approach"``, before any contact) with the tip more than
:data:`~kdtransfer.control.shared.tick_monitor.TARE_HEIGHT_M` above the told surface — above
every untold surface offset the controller tolerates — each reading within ±``TARE_MAX_BIAS``
of zero (a larger one is not a bias but a contact or a fault). The controller uses
f = f_meas − b from then on; b is kept until ``reset()``. Contact detection therefore works
with any bias up to ``TARE_MAX_BIAS``. The hybrid controller's tare is the same law with a
time constant, a dead band and a window centred on the mean.

**FORCE_SENSOR_IMPLAUSIBLE** (:class:`ForceSensorCheck`), latched until ``reset()`` (the
controller then retreats open loop to the pre-contact height and holds), when for
``IMPLAUSIBLE_TICKS`` ticks in a row

* before contact the tip is more than the depth tolerance d =
  :func:`~kdtransfer.control.shared.tick_monitor.contact_tolerance` (the hybrid controller's
  law: the untold offset and tilt both controllers tolerate, plus the contact's sink) below
  the told surface (at the tip's in-plane position) while the tared force is below the
  contact threshold, or
* any time, the tared force is below −``NEGATIVE_FORCE_N`` (the wrong sign);

or, in contact while the commanded tip speed is above ``FROZEN_MIN_SPEED``, the reading is
bit-for-bit the same for ``FROZEN_TICKS`` ticks in a row (a live sensor's noise never repeats
exactly: a frozen bus or driver); or — the *stall rule*, specific to a velocity-commanded arm
whose commanded descent is known — approaching with no contact force, the tip descends less
than ``STALL_FRACTION`` of the commanded descent over ``STALL_TICKS`` ticks (something the
force sensor does not see stops the pen: a frozen or disconnected sensor reading zero on the
surface). The rules count ticks (at the 100 Hz interface 3 ticks are 30 ms), where the
torque controller's count time.
"""

from __future__ import annotations

import math

from kdtransfer.control.shared.force_tare import ForceTare
from kdtransfer.control.shared.tick_monitor import NEGATIVE_FORCE_N, contact_tolerance

TARE_MAX_BIAS = 2.0  # N
IMPLAUSIBLE_TICKS = 3
FROZEN_TICKS = 10
FROZEN_MIN_SPEED = 1e-3  # m/s
STALL_TICKS = 4  # controller ticks of the stall window
STALL_FRACTION = 0.25  # of the commanded descent


def admittance_tare(dt: float) -> ForceTare:
    """The tare of the module docstring for control period ``dt`` (s)."""
    return ForceTare(
        dt,
        time_constant=math.inf,
        max_bias=TARE_MAX_BIAS,
        deadband=0.0,
        window=TARE_MAX_BIAS,
        centred=False,
    )


class ForceSensorCheck:
    """The plausibility rules of the module docstring; ``implausible`` latches.

    Args:
        dt: control period, s.
        approach_speed: the commanded approach speed, m/s (the stall rule's descent).
        contact_threshold: N, the phase machine's contact threshold (no contact below it).
    """

    def __init__(self, dt: float, approach_speed: float, contact_threshold: float) -> None:
        self.dt = dt
        self.approach_speed = approach_speed
        self.contact_threshold = contact_threshold
        self.reset()

    def reset(self) -> None:
        self.implausible = False
        self._implausible_ticks = 0
        self._frozen_ticks = 0
        self._f_last = math.nan
        self._stall = (0, 0.0, math.nan)  # ticks, commanded descent (m), height at the start

    def update(
        self,
        f_meas: float,
        x: float,
        y: float,
        h: float,
        contacted: bool,
        in_contact: bool,
        approaching: bool,
        speed_sq: float,
    ) -> bool:
        """One tick; returns ``implausible``. ``f_meas`` the tared force (N); (x, y, h) the tip
        in the told surface frame (m); ``contacted``: the stroke has touched; ``in_contact``:
        the phase machine is in contact; ``approaching``: the last tick's stage was
        ``"approach"``; ``speed_sq``: the last commanded tip speed squared, m²/s²."""
        threshold = self.contact_threshold
        deep = not contacted and not in_contact and h < -contact_tolerance(x, y)
        deep = deep and f_meas < threshold
        wrong_sign = f_meas < -NEGATIVE_FORCE_N
        self._implausible_ticks = self._implausible_ticks + 1 if (deep or wrong_sign) else 0
        moving = speed_sq > FROZEN_MIN_SPEED**2
        frozen = in_contact and moving and f_meas == self._f_last
        self._frozen_ticks = self._frozen_ticks + 1 if frozen else 0
        self._f_last = f_meas
        stalled = False
        if approaching and not in_contact and f_meas < threshold:
            n, commanded, h0 = self._stall
            if n == 0:
                h0 = h
            n, commanded = n + 1, commanded + self.approach_speed * self.dt
            if n > STALL_TICKS:
                stalled = (h0 - h) < STALL_FRACTION * commanded
                n, commanded, h0 = 0, 0.0, h
            self._stall = (n, commanded, h0)
        else:
            self._stall = (0, 0.0, math.nan)
        if (
            self._implausible_ticks >= IMPLAUSIBLE_TICKS
            or self._frozen_ticks >= FROZEN_TICKS
            or stalled
        ):
            self.implausible = True
        return self.implausible
