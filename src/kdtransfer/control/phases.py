"""The contact phases of a drawing stroke, as a small state machine.

    APPROACH ──contact──▶ RAMP_UP ──f_ref reached──▶ DRAW ──f_des = 0──▶ RAMP_DOWN ──▶ LIFT
       ▲                                                                             │
       └──────────────────────────── f_des > 0 again ◀──────────────────────────────┘

* Contact is detected when the measured force exceeds
  clip(``contact_fraction`` × f_des, ``contact_floor``, ``contact_threshold``) (N) for
  ``debounce`` consecutive ticks — so sub-newton commands (the paper's α = 20 gives F̂ of
  0.1-1.5 N) are detected as well as 8 N ones.
* While in contact the force reference moves towards the desired force at ``force_rate``
  (N/s) in RAMP_UP — the onset — and at ``draw_force_rate`` (N/s) in DRAW, a pre-filter
  fast enough for the loop's own bandwidth (a 6 ± 2 N sine at 5 Hz changes at ≤ 63 N/s) that
  still turns a jump of the request into a ramp; RAMP_DOWN brings it to zero at
  ``force_rate``.
* Contact is *lost* when, in RAMP_UP or DRAW, the measured force stays below
  max(``loss_floor``, ``loss_fraction`` × f_ref) for ``loss_time`` s (only while f_ref is above
  2 × ``loss_floor``: a smaller reference cannot be told from no contact), or the tip sinks more
  than ``max_sink`` (m) below the *surface height estimate*: the height where contact was
  found, then tracked while the pen presses (measured force at or above the loss floor) by a
  first-order filter of time constant ``surface_track_time`` (s),
  c_h ← c_a + (dt / T) (h − c_a), where c_a = c_h + g·v_xy dt is the height advanced along
  the estimated slope (:mod:`.surface_law`; c_a = c_h without an estimate). A surface that is
  tilted, offset or curved without the controller being told changes under a sliding pen at
  a few mm/s and is followed; a pen falling into a hole moves faster than T allows and is a
  loss. The machine then goes to
  LIFT and stays latched in ``lost`` until the desired force returns to zero (end of stroke).
* APPROACH gives up (``lost``) when the tip is ``max_search`` (m) below the nominal plane
  without finding the surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kdtransfer.control.types import ContactPhase
from kdtransfer.exceptions import ParameterError


@dataclass
class PhaseSettings:
    contact_threshold: float = 0.3  # N, the most ever required to declare contact
    contact_fraction: float = 0.5  # of the desired force
    contact_floor: float = 0.1  # N: ≈ 3σ of the wrist sensor noise (0.03 N), so noise and pen
    # inertia seen by the sensor during the approach are not taken for contact
    debounce: int = 5  # ticks
    force_rate: float = 20.0  # N/s, onset (RAMP_UP) and release (RAMP_DOWN)
    draw_force_rate: float = 100.0  # N/s, while drawing
    loss_threshold: float = 0.15  # N, a pen pressing harder than this counts as still pressed
    loss_fraction: float = 0.2  # of the force reference
    loss_floor: float = 0.02  # N
    loss_time: float = 0.015  # s
    max_sink: float = 0.005  # m
    surface_track_time: float = 0.1  # s, time constant of the contact-height estimate
    max_search: float = 0.03  # m
    hover: float = 0.015  # m above the contact height (or the nominal plane)

    def __post_init__(self) -> None:
        ranges = {
            "contact_threshold": (1e-3, 100.0),
            "contact_fraction": (0.0, 1.0),
            "contact_floor": (1e-4, 100.0),
            "force_rate": (1e-3, 1e4),
            "draw_force_rate": (1e-3, 1e5),
            "loss_threshold": (0.0, 100.0),
            "loss_fraction": (0.0, 1.0),
            "loss_floor": (0.0, 100.0),
            "loss_time": (0.0, 10.0),
            "max_sink": (0.0, 0.1),
            "surface_track_time": (1e-3, 1e3),
            "max_search": (0.0, 0.5),
            "hover": (0.0, 0.2),
        }
        for name, (lo, hi) in ranges.items():
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
                raise ParameterError(f"PhaseSettings.{name} must be in [{lo}, {hi}], got {value!r}")
        if not (isinstance(self.debounce, int) and 1 <= self.debounce <= 1000):
            raise ParameterError(
                f"PhaseSettings.debounce must be an int in [1, 1000], got {self.debounce!r}"
            )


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
        surface height under the pen this tick (m, in contact; the controller's slope estimate
        times the in-plane step)."""
        s, ph = self.s, self.phase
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
