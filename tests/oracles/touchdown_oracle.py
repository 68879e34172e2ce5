"""A readable Python reference of the touch-down law (:mod:`kdtransfer.control.shared.touchdown`),
the oracle its CasADi expressions are checked against (``test_touchdown.py``)."""

from __future__ import annotations

import math

from contact_law_oracles import ContactPhaseMachine

from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.touchdown import TouchdownSettings
from kdtransfer.interface.messages import ContactPhase


def landing_speed_ref(h: float, f_des: float, v_touch: float, s: TouchdownSettings) -> float:
    """v_land = clip(ε F / √(m k), v_min, v_touch);
    v = v_land + (v_touch − v_land) · min(|h| / h_land, 1)."""
    v_land = min(
        max(s.impact_fraction * f_des / math.sqrt(s.mass * s.k_max), s.v_land_min), v_touch
    )
    blend = min(abs(h) / s.h_land, 1.0) if s.h_land > 0 else 1.0
    return v_land + (v_touch - v_land) * blend


class ShapedRampMachine(ContactPhaseMachine):
    """The contact-phase machine with the shaped end of RAMP_UP:
    ḟ = clip((F_des − f_ref)/T_end, r_min, force_rate) while f_ref rises in RAMP_UP."""

    def __init__(self, settings: PhaseSettings, dt: float, td: TouchdownSettings) -> None:
        super().__init__(settings, dt)
        self.td = td

    def _ramp(self, target: float) -> None:
        if self.phase is ContactPhase.RAMP_UP and self.f_ref < target and self.td.ramp_end_time > 0:
            rate = (target - self.f_ref) / self.td.ramp_end_time
            rate = min(max(rate, self.td.ramp_min_rate), self.s.force_rate)
            self.f_ref = min(target, self.f_ref + rate * self.dt)
            return
        super()._ramp(target)
