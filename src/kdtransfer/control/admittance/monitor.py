"""The admittance controller's honesty: force tare, flag conditions, and its fixed ``info`` keys.

**Force tare.** The normal-force reading is offset by a bias b estimated in free space before
contact: b is the running mean of the readings taken while the stroke is approaching at constant
speed (stage ``"approach"``, before any contact) with the tip more than ``TARE_MIN_HEIGHT`` above
the told surface — above every untold surface offset the controller tolerates
(``SURFACE_OFFSET_TOL``) — and each reading within ±``TARE_MAX_BIAS`` (a larger one is not a bias
but a contact or a fault). The controller uses f = f_meas − b from then on; b is kept until
``reset()``. Contact detection therefore works with any bias up to ``TARE_MAX_BIAS``.

**Flags** (:class:`~kdtransfer.interface.messages.ControlFlag`), each tick:

* ``FORCE_CAPPED`` — the requested force is above f_max = (1 − ``CAP_HEADROOM``)·cap, the
  ceiling of the force reference (the headroom keeps the true force, with its tracking
  overshoot, under the cap in the world).
* ``REFERENCE_INFEASIBLE`` — the setpoint is more than ``TARGET_DISTANCE_LIMIT`` from the tip in
  the plane while in contact, ‖v_ref‖ > ``TIP_SPEED_LIMIT`` or ‖a_ref‖ > ``TIP_ACCEL_LIMIT``
  (:mod:`~kdtransfer.control.admittance.limits`); it is then tracked at those limits.
* ``TRACKING_DEGRADED`` — in DRAW, for longer than ``DEGRADED_TIME``: the in-plane path error
  above ``PATH_ERROR_LIMIT`` or the force error above max(``FORCE_ERROR_ABS``,
  ``FORCE_ERROR_REL``·f_ref); or a Cartesian or joint limit active for longer than
  ``LIMIT_ACTIVE_TIME`` in any stage.
* ``APPROACH_TIMEOUT`` — no contact ``approach_timeout`` s after the approach started.
* ``FORCE_SENSOR_IMPLAUSIBLE`` — before contact, the tip is more than the depth tolerance
  d = :func:`kdtransfer.control.shared.tick_monitor.contact_tolerance` (the hybrid controller's
  law: the
  untold offset and tilt both controllers tolerate, plus the contact's sink) below the
  told surface (p_xy the tip's in-plane distance from the told origin: the height error an
  untold tilt makes there) while the tared force is below the contact threshold; or, any time,
  the tared force is below −``NEGATIVE_FORCE_TOL`` (the wrong sign) for ``IMPLAUSIBLE_TICKS``
  ticks in a row; or, in contact while the commanded tip speed is above ``FROZEN_MIN_SPEED``,
  the reading is bit-for-bit the same for ``FROZEN_TICKS`` ticks in a row (a live sensor's
  noise never repeats exactly: a frozen bus or driver); or, approaching with no contact
  force, the tip descends less than ``STALL_FRACTION`` of the commanded descent over
  ``STALL_TICKS`` ticks (something the force sensor does not see stops the pen: a frozen or
  disconnected sensor reading zero on the surface). Latched until ``reset()``: the
  controller retreats (open loop, to the pre-contact height) and holds.
"""

from __future__ import annotations

import math
from typing import Any

from kdtransfer.control.shared.tick_monitor import SURFACE_OFFSET_TOL_M, contact_tolerance
from kdtransfer.interface.messages import ControlFlag

CAP_HEADROOM = 0.2  # of the force cap: room for the stick-slip overshoot at the stroke start
TARGET_DISTANCE_LIMIT = 0.02  # m
PATH_ERROR_LIMIT = 0.005  # m
FORCE_ERROR_ABS = 1.0  # N
FORCE_ERROR_REL = 0.2  # of f_ref
DEGRADED_TIME = 0.1  # s
LIMIT_ACTIVE_TIME = 0.2  # s
SURFACE_OFFSET_TOL = SURFACE_OFFSET_TOL_M  # m, untold surface offset the controller tolerates
NEGATIVE_FORCE_TOL = 0.5  # N, ≈ 15σ of the wrist sensor's noise
IMPLAUSIBLE_TICKS = 3
FROZEN_TICKS = 10
FROZEN_MIN_SPEED = 1e-3  # m/s
STALL_TICKS = 4  # controller ticks of the stall window
STALL_FRACTION = 0.25  # of the commanded descent
TARE_MIN_HEIGHT = SURFACE_OFFSET_TOL + 0.002  # m
TARE_MAX_BIAS = 2.0  # N

# every ``info`` of every tick has exactly these keys (NaN / None where not applicable)
INFO_KEYS = (
    "phase",  # ContactPhase
    "stage",  # "pre_contact", "approach", "contact", "lift", "hold"
    "reason",  # why the tick is not OK ("" when it is)
    "f_ref",  # N, the force reference (NaN on a hold tick)
    "f_max",  # N, ceiling of the force reference
    "f_bias",  # N, the tared sensor bias
    "f_hold",  # N, force still being unloaded by the safe output
    "force_error",  # N, f_ref − tared force in contact (0 out of contact, NaN on hold)
    "path_error",  # m, in-plane distance tip–setpoint (NaN without a setpoint or state)
    "v_normal",  # m/s, commanded tip speed along n̂ (+ away)
    "v_plane",  # (vx, vy), m/s, commanded in-plane tip velocity (NaN on hold)
    "tip_speed",  # m/s, norm of the commanded tip velocity (NaN on hold)
    "clipped",  # the final joint clip changed the QP's q̇
    "limited",  # a Cartesian limit (speed, acceleration, error saturation) was active
    "solver",  # qpsolvers backend
    "build_us",  # µs, problem build (NaN on hold)
    "solve_us",  # µs, IK solve (NaN on hold)
    "tick_us",  # µs, whole tick
    "tip",  # [x, y, h] of the tip in the told surface frame, m (NaNs without a state)
    "flags",  # ControlFlag, as in ControlOutput.flags
)


def blank_info(solver: str) -> dict[str, Any]:
    """An ``info`` with every key of :data:`INFO_KEYS` at its not-applicable value."""
    nan = math.nan
    return {
        "phase": None,
        "stage": "hold",
        "reason": "",
        "f_ref": nan,
        "f_max": nan,
        "f_bias": nan,
        "f_hold": nan,
        "force_error": nan,
        "path_error": nan,
        "v_normal": nan,
        "v_plane": (nan, nan),
        "tip_speed": nan,
        "clipped": False,
        "limited": False,
        "solver": solver,
        "build_us": nan,
        "solve_us": nan,
        "tick_us": nan,
        "tip": [nan, nan, nan],
        "flags": ControlFlag.NONE,
    }


depth_tolerance = contact_tolerance  # d (m) of the module docstring at (x, y) m: one law


class ForceTare:
    """Running mean of free-space readings (module docstring); ``bias`` N (0 until a sample)."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.bias = 0.0
        self.n = 0

    def sample(self, f_meas: float) -> None:
        """Add one free-space reading (N) if within ±TARE_MAX_BIAS."""
        if abs(f_meas) <= TARE_MAX_BIAS:
            self.n += 1
            self.bias += (f_meas - self.bias) / self.n


class Timer:
    """Time a condition has held without interruption, s."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.t = 0.0

    def update(self, active: bool) -> float:
        self.t = self.t + self.dt if active else 0.0
        return self.t
