"""The admittance controller's stages before a stroke's first contact.

While a force is wanted and the stroke has not touched yet, each tick is in one stage:

* ``"pre_contact"`` — entered from free space when the pen is more than ``PRE_ENTRY_TILT`` off
  the told normal or the tip more than ``PRE_ENTRY_DISTANCE`` from the setpoint in the plane:
  the tip goes to the pre-contact pose (above the setpoint at h_pre = clip(h,
  ``PRE_MIN_HEIGHT``, ``PRE_MAX_HEIGHT``), pen perpendicular;
  :mod:`~kdtransfer.control.admittance.limits`). It ends when the pen is within
  ``PRE_DONE_TILT`` and the tip within ``PRE_DONE_DISTANCE`` of that pose, or after
  ``PRE_TIMEOUT`` s (then ``pre_incomplete``: the approach starts from where the pen is);
* ``"approach"`` — down at the impact-limited speed towards the surface;
* ``"timeout"`` — ``approach_timeout`` s of approach without contact: back up to h_pre and
  wait there (flag ``APPROACH_TIMEOUT``).

Everything else — in contact, lifting, no force wanted, the contact lost — is ``"free"``: the
contact-phase machine decides. The stage also decides what the phase machine sees
(:meth:`StrokeStages.step_laws`): no force while re-posing (the wrist sensor sees the arm's
inertia), nothing at all while timed out, the tared reading otherwise — the tare sampling in
``"approach"`` above ``TARE_HEIGHT_M`` before the first contact — through the controller's
``measure`` (the normal force along the estimated normal and the predicted rise of the surface
under the pen, :mod:`~kdtransfer.control.admittance.surface_estimate`). The stroke's first contact
(``contacted``) ends the stages until the desired force returns to zero; after the phase
machine's step the tick is labelled ``"contact"`` or ``"lift"`` by its phase.

Defaults (:func:`default_phases`): the contact debounce is kept near 3 ms and the loss time
at least 3 ticks whatever the period; ``DEFAULT_APPROACH_TIMEOUT`` covers the approach from
``PRE_MAX_HEIGHT`` to the phase machine's search depth at the default approach speed.
"""

from __future__ import annotations

from collections.abc import Callable

from kdtransfer.control.admittance.limits import (
    PRE_DONE_DISTANCE,
    PRE_DONE_TILT,
    PRE_ENTRY_DISTANCE,
    PRE_ENTRY_TILT,
    PRE_MAX_HEIGHT,
    PRE_MIN_HEIGHT,
    PRE_TIMEOUT,
)
from kdtransfer.control.shared.contact_law_function import ContactLaws
from kdtransfer.control.shared.force_tare import ForceTare
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.tick_monitor import TARE_HEIGHT_M
from kdtransfer.interface.messages import ContactPhase

DEFAULT_APPROACH_TIMEOUT = 6.0  # s: from PRE_MAX_HEIGHT to max_search below at 1 cm/s


def default_phases(dt: float) -> PhaseSettings:
    """PhaseSettings with the contact debounce kept near 3 ms whatever the period (s)."""
    return PhaseSettings(debounce=max(1, round(3e-3 / dt)), loss_time=max(0.015, 3.0 * dt))


class StrokeStages:
    """The stage of the module docstring, ticked at ``dt`` (s) with ``approach_timeout`` (s).

    Attributes: ``stage`` (of the last tick), ``h_pre`` (m, the pre-contact height),
    ``contacted`` (the stroke has touched), ``pre_incomplete`` (the pre-contact pose was
    given up this stroke).
    """

    def __init__(self, dt: float, approach_timeout: float) -> None:
        self.dt = dt
        self.approach_timeout = approach_timeout
        self.reset()

    def reset(self) -> None:
        self.stage = "free"
        self.h_pre = PRE_MIN_HEIGHT
        self.contacted = False
        self.pre_incomplete = False
        self._approach_time = 0.0
        self._pre_time = 0.0

    def update(
        self, f_des: float, lost: bool, in_contact: bool, tilt: float, dist: float, h: float
    ) -> str:
        """The stage of this tick: "pre_contact", "approach", "timeout" or "free". ``f_des``
        desired force (N); ``lost``, ``in_contact`` the phase machine's before this tick;
        ``tilt`` pen tilt from the told normal (rad); ``dist`` in-plane distance to the
        setpoint (m); ``h`` tip height above the told surface (m)."""
        if f_des <= 0.0:
            self.contacted = False  # the stroke is over: the next one starts afresh
            self.pre_incomplete = False
        approaching = f_des > 0.0 and not lost and not in_contact
        if not approaching or self.contacted:
            self.stage = "free"
            self._approach_time = 0.0
            return "free"
        if self.stage == "pre_contact":
            done = (
                tilt <= PRE_DONE_TILT
                and dist <= PRE_DONE_DISTANCE
                and abs(h - self.h_pre) <= PRE_DONE_DISTANCE
            )
            self._pre_time += self.dt
            if not done and self._pre_time <= PRE_TIMEOUT:
                return "pre_contact"
            self.pre_incomplete = not done  # given up: the approach starts from here
        elif (
            self.stage != "approach"
            and self.stage != "timeout"
            and (tilt > PRE_ENTRY_TILT or dist > PRE_ENTRY_DISTANCE)
        ):
            self.stage = "pre_contact"
            self._pre_time = 0.0
            self.h_pre = min(PRE_MAX_HEIGHT, max(PRE_MIN_HEIGHT, h))
            return "pre_contact"
        if self.stage not in ("approach", "timeout"):
            self.stage = "approach"
            self._approach_time = 0.0
            self.h_pre = min(PRE_MAX_HEIGHT, max(PRE_MIN_HEIGHT, h))
        self._approach_time += self.dt
        if self._approach_time > self.approach_timeout:
            self.stage = "timeout"
        return self.stage

    def step_laws(
        self,
        stage: str,
        laws: ContactLaws,
        tare: ForceTare,
        f_des: float,
        f_raw: float,
        f_meas: float,
        h: float,
        measure: Callable[[float], tuple[float, float]] | None = None,
    ) -> tuple[ContactPhase, str, float]:
        """Step the contact laws for this tick's ``stage`` (module docstring): ``f_des``
        desired force, ``f_raw`` raw and ``f_meas`` tared reading (N), ``h`` tip height (m);
        ``measure`` maps the tared reading to (the normal force the laws see, N; the surface's
        predicted rise this tick, m) — None: (the reading, 0). Returns (phase, the tick's stage
        label, the normal force after this tick's tare)."""
        if stage == "pre_contact":
            return laws.update(f_des, 0.0, h), stage, f_meas
        if stage == "timeout":
            return laws.phase, stage, f_meas
        if stage == "approach" and h > TARE_HEIGHT_M and not self.contacted:
            tare.sample(f_raw)
            f_meas = f_raw - tare.bias
        advance = 0.0
        if measure is not None:
            f_meas, advance = measure(f_meas)
        phase = laws.update(f_des, f_meas, h, advance)
        if laws.in_contact:
            self.contacted = True
            stage = "contact"
        elif phase is ContactPhase.LIFT:
            stage = "lift"
        elif stage == "free":
            stage = "approach"
        return phase, stage, f_meas
