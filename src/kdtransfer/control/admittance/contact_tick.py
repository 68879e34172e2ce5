"""The contact side of one admittance tick: from the force reading to the phase, the stage and
the force reference's rate.

In this order, each tick (f_raw the raw normal reading, N):

1. the tared reading f = f_raw − b, b the tare's bias so far
   (:mod:`~kdtransfer.control.admittance.force_sensor`);
2. the force sensor's plausibility rules on f and the tip's place and speed
   (:class:`~kdtransfer.control.admittance.force_sensor.ForceSensorCheck`); an implausible
   sensor ends the tick here (the controller's safe output);
3. the stage (:class:`~kdtransfer.control.admittance.stages.StrokeStages`) from the desired
   force, the pen's tilt, the in-plane distance to the setpoint and the height, with the phase
   machine's contact and loss *before* this tick;
4. the contact laws (:class:`~kdtransfer.control.shared.contact_law_function.ContactLaws`)
   stepped as the stage says (:meth:`~kdtransfer.control.admittance.stages.StrokeStages.
   step_laws`), on the normal force and the surface rise the slope estimate gives
   (:meth:`~kdtransfer.control.admittance.surface_estimate.EstimatedSurface.measure`);
5. the slope estimate's step with the force reference before and after the phase step
   (:meth:`~kdtransfer.control.admittance.surface_estimate.EstimatedSurface.step`);
6. the force reference's rate for the admittance law's feed-forward,
   ḟ_ref = clip((f_ref − f_ref,prev)/dt, ±ṙ), ṙ the phase settings' ``force_rate`` (N/s):
   f_ref jumps when contact is found or lost, its feed-forward must not.
"""

from __future__ import annotations

from kdtransfer.control.admittance.force_sensor import ForceSensorCheck
from kdtransfer.control.admittance.stages import StrokeStages
from kdtransfer.control.admittance.surface_estimate import EstimatedSurface
from kdtransfer.control.shared.contact_law_function import ContactLaws
from kdtransfer.control.shared.force_tare import ForceTare
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase


class ContactTick:
    """The steps of the module docstring over the controller's contact ``laws``, ``tare``,
    ``stages``, force ``sensor`` check and slope ``estimate``, at period ``dt`` (s). Owns
    ``f_ref_prev`` (N), the force reference of the last tick."""

    def __init__(
        self,
        laws: ContactLaws,
        tare: ForceTare,
        stages: StrokeStages,
        sensor: ForceSensorCheck,
        estimate: EstimatedSurface,
        dt: float,
    ) -> None:
        self.laws, self.tare, self.stages = laws, tare, stages
        self.sensor, self.estimate, self.dt = sensor, estimate, dt
        self.reset()

    def reset(self) -> None:
        """Every part back to its state after construction; no force reference yet."""
        self.laws.reset()
        self.estimate.reset()
        self.tare.reset()
        self.stages.reset()
        self.sensor.reset()
        self.f_ref_prev = 0.0

    def step(
        self,
        f_des: float,
        f_raw: float,
        tangential: FloatArray | None,
        tip: tuple[float, float, float],
        v_tip: FloatArray,
        tilt: float,
        dist: float,
        speed_sq: float,
    ) -> tuple[ContactPhase, str, float, float] | None:
        """One tick: ``f_des`` desired force, ``f_raw`` raw normal reading and ``tangential``
        the tangential one (told x, y; None: none), N; ``tip`` (x, y, h) in the told frame
        (m); ``v_tip`` its measured velocity (told frame, m/s); ``tilt`` the pen's tilt from
        the normal it is aimed along (rad); ``dist`` the in-plane distance to the setpoint
        (m); ``speed_sq`` the last commanded tip speed squared (m²/s²). Returns (phase, the
        tick's stage label, the normal force the laws acted on N, ḟ_ref N/s), or None when
        the force sensor is implausible."""
        laws, stages, est = self.laws, self.stages, self.estimate
        x, y, h = tip
        f_meas = f_raw - self.tare.bias
        approaching = stages.stage == "approach"  # the last tick's stage
        in_contact = laws.in_contact
        if self.sensor.update(f_meas, x, y, h, stages.contacted, in_contact, approaching, speed_sq):
            return None
        stage = stages.update(f_des, laws.lost, in_contact, tilt, dist, h)
        phase, stage, f_meas = stages.step_laws(
            stage,
            laws,
            self.tare,
            f_des,
            f_raw,
            f_meas,
            h,
            lambda f: est.measure(v_tip, f, tangential),
        )
        est.step(laws.in_contact, self.f_ref_prev, laws.f_ref)
        rate = laws.s.force_rate
        f_rate = max(-rate, min(rate, (laws.f_ref - self.f_ref_prev) / self.dt))
        self.f_ref_prev = laws.f_ref
        return phase, stage, f_meas, f_rate
