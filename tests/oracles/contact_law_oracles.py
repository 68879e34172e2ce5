"""Readable Python versions of the contact laws: the oracles of the compiled expressions.

The library writes the contact-phase machine and the leaky force PI once, as CasADi
expressions (``kdtransfer.control.shared.contact_laws``), compiled into the hybrid tick kernel
and, for Python callers, into ``kdtransfer.control.shared.contact_law_function.ContactLaws``.
These classes state the same laws (``kdtransfer.control.shared.phases`` and
``kdtransfer.control.hybrid.tasks.contact_force`` document them) as plain Python, one branch
per case; the tests check that the compiled laws take the same decisions on random input
sequences that visit every phase.
"""

from __future__ import annotations

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.interface.messages import ContactPhase


class ContactPhaseMachine:
    def __init__(self, settings: PhaseSettings, dt: float) -> None:
        self.s = settings
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        self.phase = ContactPhase.APPROACH
        self.f_ref = 0.0  # rate-limited force reference, N
        self.contact_height: float | None = None  # m, tip height where contact was found
        self.lost = False  # contact lost / surface not found, latched until f_des == 0
        self._above = 0
        self._below_time = 0.0

    @property
    def in_contact(self) -> bool:
        return self.phase in (ContactPhase.RAMP_UP, ContactPhase.DRAW, ContactPhase.RAMP_DOWN)

    @property
    def lift_height(self) -> float:
        base = 0.0 if self.contact_height is None else self.contact_height
        return base + self.s.hover

    def _ramp(self, target: float) -> None:
        rate = self.s.draw_force_rate if self.phase is ContactPhase.DRAW else self.s.force_rate
        step = rate * self.dt
        if self.f_ref < target:
            self.f_ref = min(target, self.f_ref + step)
        else:
            self.f_ref = max(target, self.f_ref - step)

    def update(
        self, f_des: float, f_meas: float, height: float, advance: float = 0.0
    ) -> ContactPhase:
        """Advance one tick. ``f_des`` desired force (N), ``f_meas`` measured (N), ``height``
        tip height above the nominal plane (m), ``advance`` the predicted change of the
        surface height under the pen this tick (m; the controller's slope estimate times the
        in-plane step): the contact height moves with it in every phase but RAMP_DOWN."""
        s, ph = self.s, self.phase
        free = ph in (ContactPhase.APPROACH, ContactPhase.LIFT)
        if (self.lost or free) and self.contact_height is not None:
            self.contact_height += advance  # a lifted pen's hover height follows the surface
        if self.lost:
            self.f_ref = 0.0
            self.phase = ContactPhase.LIFT
            if f_des <= 0.0:
                self.lost = False
            return self.phase
        if ph in (ContactPhase.APPROACH, ContactPhase.LIFT):
            self.f_ref = 0.0
            if f_des > 0.0:
                self.phase = ph = ContactPhase.APPROACH
                on = min(max(s.contact_fraction * f_des, s.contact_floor), s.contact_threshold)
                self._above = self._above + 1 if f_meas > on else 0
                if self._above >= s.debounce:
                    self.phase = ContactPhase.RAMP_UP
                    self.contact_height = height
                    self._below_time = 0.0
                    self.f_ref = min(max(f_meas, 0.0), f_des)
                elif height < -s.max_search:
                    self.lost = True
                    self.phase = ContactPhase.LIFT
            else:
                self.phase = ContactPhase.LIFT
            return self.phase
        # in contact
        if f_des <= 0.0:
            self.phase = ContactPhase.RAMP_DOWN
        elif ph is ContactPhase.RAMP_DOWN:
            self.phase = ContactPhase.RAMP_UP
        self._ramp(f_des if self.phase is not ContactPhase.RAMP_DOWN else 0.0)
        if self.phase is ContactPhase.RAMP_UP and self.f_ref >= f_des:
            self.phase = ContactPhase.DRAW
        if self.phase is ContactPhase.RAMP_DOWN:
            if self.f_ref <= 0.0:
                self.phase = ContactPhase.LIFT
            return self.phase
        # contact-loss detection (RAMP_UP, DRAW)
        floor = max(s.loss_floor, s.loss_fraction * self.f_ref)
        # a reference at or below twice the floor cannot be told from no contact: no loss then
        below = f_meas < floor and self.f_ref > 2.0 * s.loss_floor
        self._below_time = self._below_time + self.dt if below else 0.0
        if self.contact_height is not None:
            self.contact_height += advance
        sunk = self.contact_height is not None and height < self.contact_height - s.max_sink
        if self.contact_height is not None and not below:
            gain = min(1.0, self.dt / s.surface_track_time)
            self.contact_height += gain * (height - self.contact_height)
        if self._below_time >= s.loss_time or sunk:
            self.lost = True
            self.f_ref = 0.0
            self.phase = ContactPhase.LIFT
        return self.phase


class LeakyForcePI:
    """The PI law above, stepped at ``dt``."""

    def __init__(self, kp: float, ki: float, leak: float, f_cap: float, dt: float) -> None:
        self.kp = check_gain("kp_force", kp, 0.0, 100.0)
        self.ki = check_gain("ki_force", ki, 0.0, 1e4)
        self.leak = check_gain("force_leak", leak, 0.0, 1e3)
        self.f_cap = f_cap
        self.dt = dt
        self.integral = 0.0

    def reset(self) -> None:
        self.integral = 0.0

    def step(self, f_ref: float, f_meas: float, active: bool = True) -> float:
        """One tick; returns u in [−f_cap, f_cap] (N). Inactive: the integral decays, u = f_ref."""
        cap = self.f_cap
        if not active:
            self.integral -= self.dt * self.leak * self.integral
            return min(max(f_ref, 0.0), cap)
        e = f_ref - f_meas
        u = f_ref + self.kp * e + self.ki * self.integral
        saturated_hi = u >= cap and e > 0.0
        saturated_lo = u <= -cap and e < 0.0
        if not (saturated_hi or saturated_lo):
            self.integral += self.dt * (e - self.leak * self.integral)
        if self.ki > 0.0:
            bound = cap / self.ki
            self.integral = min(max(self.integral, -bound), bound)
        u = f_ref + self.kp * e + self.ki * self.integral
        return min(max(u, -cap), cap)
