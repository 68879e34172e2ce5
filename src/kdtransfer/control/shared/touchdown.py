"""The touch-down law: how the pen meets the surface (end of APPROACH) and how the force
reference hands over to DRAW (end of RAMP_UP).

Both parts are CasADi expressions compiled into the tick kernel (:mod:`.kernel`); their
settings are parameters of the kernel (group ``touchdown``, :data:`TOUCHDOWN_SETTINGS`), so
tuning them needs no recompile. Their readable Python reference (the oracle the expressions are
checked against) is in ``tests/control/test_touchdown.py``.

**The impact.** A tip of effective mass m along the normal arriving at speed v on a surface of
stiffness k, undamped, stops when its kinetic energy is stored in the spring,
½ m v² = ½ F²/k, so the contact force peaks at

    F_impact = v √(m k)

a quarter period (π/2) √(m/k) after first contact: 14 ms for m = 2.8 kg on k = 3.3e4 N/m
(0.2 mm sink at 6 N), before the 5-tick contact debounce and the force loop (Kp 0.3,
Ki 8 1/s) can act. The in-contact damping of the normal task (a_n* = −K_c ż, K_c = 20 1/s,
c = m K_c = 56 N·s/m) is a damping ratio c / (2√(k m)) of only 0.09 there. At the 10 mm/s
approach the impact is 0.9 N on 3e3 N/m, 1.3 N on 6e3 N/m and 3.0 N on 3.3e4 N/m — 150 % of
a 2 N target on the stiff surface.

**1. Landing speed** (:func:`landing_speed`). Within ``h_land`` of the believed plane the
approach speed v_touch of :func:`~.tick_logic.height_target` blends down to a landing speed
that bounds the undamped impact on the stiffest surface planned for (k_max) to a fraction ε
of the requested force F_des:

    v_land = clip(ε F_des / √(m k_max), v_land_min, v_touch)
    v(h)   = v_land + (v_touch − v_land) · clip(|h| / h_land, 0, 1)

(``land_speed_per_newton`` = ε / √(m k_max), m/s per N). The band is symmetric about the
believed plane: a surface more than ``h_land`` below it (an untold offset) is met at v_touch
again, as before this law, so an offset surface is not searched for at the landing speed.

**2. The end of the force ramp** (:func:`ramp_up_rate`). While the force reference ramps at
ḟ in RAMP_UP, the tip sinks at ż = ḟ / k; when the ramp stops at F_des that momentum m ż
overshoots by the same law as an impact, ḟ √(m / k) — 0.6 N for 20 N/s on a 3e3 N/m surface
(2 mm at 6 N), 30 % of 2 N — and the force PI, which lagged all along the ramp, has wound up
on top. Ending the ramp exponentially removes the step in ḟ:

    ḟ_ref = clip((F_des − f_ref) / T_end, r_min, force_rate)

so the sink speed decays over T_end (longer than the soft surface's 1/ω = √(m/k) ≈ 30 ms)
instead of stopping at once; r_min keeps the time to DRAW finite (DRAW starts when f_ref
reaches F_des). The reference still starts from the measured force at first contact
(:func:`~.tick_logic.phase_step`).

Rejected by measurement (``benchmarks/onset_stiffness.py``, docs/contact_models.md): normal
damping raised at touch-down and faded out (critically damped on k_max): it cut the stiff
impact (61 → 11 % at 2 N) but resists the sinking the ramp needs on soft surfaces
(c ż = c ḟ / k), which doubled their overshoot.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import casadi as ca

from kdtransfer.exceptions import ParameterError

TOUCHDOWN_SETTINGS = (
    "h_land",  # m, half-width of the landing band around the believed plane
    "land_speed_per_newton",  # m/s per N of requested force: ε / √(m k_max)
    "v_land_min",  # m/s, the landing speed is never slower than this
    "ramp_end_time",  # s, time constant of the end of the force ramp (0: a plain ramp)
    "ramp_min_rate",  # N/s, the shaped ramp never rises slower than this
)


def landing_speed(height: ca.SX, f_des: ca.SX, v_touch: ca.SX, s: Mapping[str, ca.SX]) -> ca.SX:
    """The approach speed near the believed plane, m/s (module docstring, part 1): v_touch
    outside the band, v_land at the plane. ``height`` m above the believed plane, ``f_des`` N."""
    v_land = ca.fmin(ca.fmax(s["land_speed_per_newton"] * f_des, s["v_land_min"]), v_touch)
    band = ca.fmax(s["h_land"], 1e-9)
    blend = ca.fmin(ca.fabs(height) / band, 1.0)
    return v_land + (v_touch - v_land) * blend


def ramp_up_rate(f_ref: ca.SX, target: ca.SX, rate: ca.SX, s: Mapping[str, ca.SX]) -> ca.SX:
    """The RAMP_UP rate of the force reference, N/s (module docstring, part 2):
    clip((target − f_ref) / T_end, r_min, rate) while f_ref rises (T_end > 0), else ``rate``
    (a reference above its target falls at the plain rate)."""
    tau = ca.fmax(s["ramp_end_time"], 1e-9)
    shaped = ca.fmin(ca.fmax((target - f_ref) / tau, s["ramp_min_rate"]), rate)
    on = ca.logic_and(s["ramp_end_time"] > 0.0, f_ref < target)
    return ca.if_else(on, shaped, rate)


@dataclass(frozen=True)
class TouchdownSettings:
    """The touch-down law's settings (module docstring), SI units. The defaults state the
    assumptions: effective tip mass ``mass`` along the normal (the Gen2 over the mat), the
    stiffest surface planned for ``k_max`` (0.2 mm sink at 6 N) and the impact fraction
    ``impact_fraction`` ε; the band, the speed floor and the ramp end were chosen by
    measurement (``benchmarks/onset_stiffness.py``)."""

    mass: float = 2.8  # kg
    k_max: float = 3.0e4  # N/m
    impact_fraction: float = 0.3  # ε: undamped impact on k_max ≤ ε F_des
    h_land: float = 0.002  # m
    v_land_min: float = 0.003  # m/s
    ramp_end_time: float = 0.06  # s
    ramp_min_rate: float = 2.0  # N/s

    def __post_init__(self) -> None:
        ranges = {
            "mass": (1e-3, 1e3),
            "k_max": (1.0, 1e9),
            "impact_fraction": (1e-3, 10.0),
            "h_land": (0.0, 0.05),
            "v_land_min": (1e-4, 1.0),
            "ramp_end_time": (0.0, 10.0),
            "ramp_min_rate": (1e-3, 1e4),
        }
        for f in fields(self):
            lo, hi = ranges[f.name]
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
                raise ParameterError(
                    f"TouchdownSettings.{f.name} must be a number in [{lo}, {hi}], got {value!r}"
                )

    def values(self) -> dict[str, float]:
        """The kernel's ``touchdown`` parameters (:data:`TOUCHDOWN_SETTINGS`)."""
        return {
            "h_land": float(self.h_land),
            "land_speed_per_newton": self.impact_fraction / math.sqrt(self.mass * self.k_max),
            "v_land_min": float(self.v_land_min),
            "ramp_end_time": float(self.ramp_end_time),
            "ramp_min_rate": float(self.ramp_min_rate),
        }
