"""The contact phases of a drawing stroke, as a small state machine: its law and settings.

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

The machine is written once, as CasADi expressions
(:func:`~kdtransfer.control.shared.contact_laws.phase_step`): compiled into the hybrid
controller's tick kernel, and stepped from Python through
:class:`~kdtransfer.control.shared.contact_law_function.ContactLaws`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
