"""The touch-down law: how the pen meets the surface (end of APPROACH, start of RAMP_UP).

Two parts, both CasADi expressions compiled into the tick kernel (:mod:`.kernel`), their
settings parameters of the kernel (group ``touchdown``, :data:`TOUCHDOWN_SETTINGS`: tuning them
needs no recompile). The readable Python reference they are checked against is in
``tests/control/test_touchdown.py``.

**Why.** A tip of effective mass m (along the normal) arriving at speed v on a surface of
stiffness k, with no damping, compresses it until the kinetic energy is stored in the spring,
½ m v² = ½ F²/k, so the force peaks at

    F_impact = v √(m k)

a quarter period π/2 · √(m/k) after first contact — 14 ms for m = 2.8 kg on 3.3e4 N/m (0.2 mm
sink at 6 N), before the 5-tick contact debounce and the force loop (Kp 0.3, Ki 8 1/s) can
act. At the 10 mm/s approach that is 0.9 N on 3e3 N/m (2 mm at 6 N), 1.3 N on 6e3 N/m and
3.0 N on 3.3e4 N/m: 150 % of a 2 N target on the stiff surface. The in-contact normal
damping of the QP, a_n* = −K_c ż (K_c = 20 1/s, a damper of c = m K_c = 56 N·s/m) is a
damping ratio ζ = c / (2√(k m)) of only 0.09 there.

**1. Final approach** (:func:`landing_speed`). Within ``h_land`` of the believed plane the
approach speed v_touch (the approach law of :func:`~.tick_logic.height_target`) blends down to
a landing speed that bounds the undamped impact to a fraction ε of the requested force:

    v_land = clip(ε F_des / √(m k_max), v_land_min, v_touch)
    v(h)   = v_land + (v_touch − v_land) · clip(|h| / h_land, 0, 1)

(``land_speed_per_newton`` = ε / √(m k_max), m/s per N). It is symmetric in h: a surface found
more than ``h_land`` below the believed plane (an untold offset) is met at v_touch again, as
before, so an offset surface is not searched for at the landing speed.

**2. Touch-down damping** (:func:`touchdown_damping`). From the tick contact is found (RAMP_UP
entered from APPROACH) the normal damping of the contact phases is raised by

    ΔK_c(t) = K_touch · clip(1 − t / T_fade, 0, 1)        (1/s; t the time since contact)

i.e. an impedance at touch-down, normal damping c = m (K_c + ΔK_c) faded out over T_fade, so
that the velocity the tip still has when contact is declared is absorbed by the controller's
damper instead of the surface's spring, and the force loop takes over as the damping fades
(the velocity-to-force handover). With K_touch = 2 √(k_max / m) the touch-down is critically
damped on the stiffest surface considered; a damped impact peaks at v√(mk) · e^{−ζ φ/√(1−ζ²)}
· sin φ (φ = atan(√(1−ζ²)/ζ)), 0.55 × the undamped peak at ζ = 0.5, 0.37 × at ζ = 1. On a soft
surface the extra damping resists the sinking the force ramp needs (ż = ḟ_ref / k), which is
why it is faded out within a few of the stiff surface's periods. The force reference itself
starts from the measured force at first contact (:func:`~.tick_logic.phase_step`).

``touch_time`` (s since contact, capped at ``T_fade``) is a state of the laws
(:data:`~.tick_logic.STATE`), reset to zero whenever the pen is in free space.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import casadi as ca

TOUCHDOWN_SETTINGS = (
    "h_land",  # m, half-width of the landing band around the believed plane
    "land_speed_per_newton",  # m/s per N of requested force: ε / √(m k_max)
    "v_land_min",  # m/s, the landing speed is never slower than this
    "kc_touch",  # 1/s, extra normal damping gain at the moment of contact
    "touch_fade",  # s, the extra damping fades linearly to zero over this time
)


def landing_speed(height: ca.SX, f_des: ca.SX, v_touch: ca.SX, s: Mapping[str, ca.SX]) -> ca.SX:
    """The approach speed near the believed plane (m/s, > 0; see the module docstring, part 1):
    v_touch far from it, v_land at it. ``height`` m above the believed plane, ``f_des`` N."""
    v_land = ca.fmin(ca.fmax(s["land_speed_per_newton"] * f_des, s["v_land_min"]), v_touch)
    band = ca.fmax(s["h_land"], 1e-9)
    blend = ca.fmin(ca.fabs(height) / band, 1.0)
    return v_land + (v_touch - v_land) * blend


def touch_timer(touch_time: ca.SX, in_contact: ca.SX, dt: ca.SX, s: Mapping[str, ca.SX]) -> ca.SX:
    """The next ``touch_time``: time since contact was found, s (0 in free space; it stops at
    ``touch_fade``, where the extra damping is zero anyway)."""
    return ca.if_else(in_contact, ca.fmin(touch_time + dt, s["touch_fade"]), 0.0)


def touchdown_damping(touch_time: ca.SX, s: Mapping[str, ca.SX]) -> ca.SX:
    """Extra normal damping gain ΔK_c (1/s) at ``touch_time`` s after contact (module
    docstring, part 2). Zero for ``touch_fade`` = 0."""
    fade = ca.fmax(s["touch_fade"], 1e-9)
    left = ca.fmin(ca.fmax(1.0 - touch_time / fade, 0.0), 1.0)
    return ca.if_else(s["touch_fade"] > 0.0, s["kc_touch"] * left, 0.0)


@dataclass(frozen=True)
class TouchdownSettings:
    """Settings of the touch-down law (module docstring), SI units; defaults from the stated
    assumptions: effective tip mass ``mass`` along the normal, stiffest surface ``k_max``,
    impact fraction ``impact_fraction`` ε of the requested force."""

    mass: float = 2.8  # kg, the Gen2's effective tip mass along the normal (≈, at the mat)
    k_max: float = 3.3e4  # N/m, the stiffest surface planned for (0.2 mm sink at 6 N)
    impact_fraction: float = 0.2  # ε: undamped impact ≤ ε F_des
    h_land: float = 0.003  # m
    v_land_min: float = 0.002  # m/s
    damping_ratio: float = 1.0  # ζ of the touch-down damping on k_max (0: off)
    touch_fade: float = 0.05  # s

    def values(self) -> dict[str, float]:
        """The kernel's ``touchdown`` parameters (:data:`TOUCHDOWN_SETTINGS`)."""
        return {
            "h_land": self.h_land,
            "land_speed_per_newton": self.impact_fraction / math.sqrt(self.mass * self.k_max),
            "v_land_min": self.v_land_min,
            "kc_touch": 2.0 * self.damping_ratio * math.sqrt(self.k_max / self.mass),
            "touch_fade": self.touch_fade,
        }
