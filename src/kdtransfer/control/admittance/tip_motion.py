"""The tip velocity the admittance controller wants, in the told surface frame, before its bounds.

**By stage** (:class:`WantedTipVelocity`): ``"pre_contact"`` the pre-contact pose's P-law;
``"timeout"`` the in-plane law with :func:`height_speed` back to the pre-contact height;
every other stage the in-plane law with the phase's normal speed.

**In the plane** (:func:`plane_velocity`): v_xy = v_ref + k_xy·sat(p_ref − p_xy,
``PLANE_ERROR_LIMIT``), the sum bounded in norm by the plane speed (sat scales a vector to a
norm; v_ref is already saturated at ``TIP_SPEED_LIMIT``).

**Pre-contact pose** (:func:`pre_contact_velocity`): v = K_pre·(p_pre − p), bounded in norm by
``PRE_CONTACT_SPEED`` (K_pre = ``PRE_CONTACT_GAIN``; :mod:`~kdtransfer.control.admittance.limits`).

**Along the normal n̂** (m/s, + = away from the surface), by contact phase
(:func:`phase_normal_speed`):

* APPROACH: −v_app, the impact-limited approach speed
  (:func:`~kdtransfer.control.admittance.limits.impact_speed_limit`);
* LIFT: up at the lift speed v_l while more than ``LIFT_BAND_M`` below the hover height, then
  :func:`height_speed` towards it;
* RAMP_UP, DRAW, RAMP_DOWN: the admittance law
  (:func:`~kdtransfer.control.admittance.law.normal_velocity`); while the measured force is
  below the phase machine's contact threshold (outside RAMP_DOWN) the contact has not built up
  (or has faded), and the speed is at least the approach speed into the surface.

:func:`height_speed` is the bounded P-law to a height: v = clip(k_lift·Δh, ±v_l), Δh the
height error (m).
"""

from __future__ import annotations

import math

from kdtransfer.control.admittance.law import AdmittanceGains, normal_velocity
from kdtransfer.control.admittance.limits import (
    PLANE_ERROR_LIMIT,
    PRE_CONTACT_GAIN,
    PRE_CONTACT_SPEED,
    TIP_SPEED_LIMIT,
    saturate,
)
from kdtransfer.control.shared.contact_law_function import ContactLaws
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase

LIFT_BAND_M = 0.002  # below hover − this, LIFT moves up at full lift speed


def plane_velocity(
    ex: float, ey: float, v_ref_x: float, v_ref_y: float, k_xy: float, plane_speed: float
) -> tuple[float, float, bool]:
    """(vx, vy) m/s in the plane for the in-plane error (ex, ey) m and the reference velocity
    (m/s), and whether a saturation was active."""
    sx, sy, limited = saturate(ex, ey, PLANE_ERROR_LIMIT)
    vx, vy = v_ref_x + k_xy * sx, v_ref_y + k_xy * sy
    vx, vy, limited_sum = saturate(vx, vy, plane_speed)
    return vx, vy, limited or limited_sum


def pre_contact_velocity(ex: float, ey: float, ez: float) -> tuple[float, float, float]:
    """(vx, vy, vz) m/s towards the pre-contact pose, (ex, ey, ez) m away."""
    vx, vy, vz = PRE_CONTACT_GAIN * ex, PRE_CONTACT_GAIN * ey, PRE_CONTACT_GAIN * ez
    n = math.sqrt(vx * vx + vy * vy + vz * vz)
    if n > PRE_CONTACT_SPEED:
        vx, vy, vz = (c * PRE_CONTACT_SPEED / n for c in (vx, vy, vz))
    return vx, vy, vz


def height_speed(dz: float, g: AdmittanceGains) -> float:
    """clip(k_lift·dz, ±lift_speed), m/s, for a height error ``dz`` (m, + = below the goal)."""
    return max(-g.lift_speed, min(g.lift_speed, g.k_lift * dz))


def phase_normal_speed(
    phase: ContactPhase,
    f_ref: float,
    f_meas: float,
    f_rate: float,
    height: float,
    lift_height: float,
    contact_threshold: float,
    approach_speed: float,
    g: AdmittanceGains,
) -> float:
    """v_n of the module docstring: ``f_ref``, ``f_meas`` (tared) in N, ``f_rate`` ḟ_ref in
    N/s, ``height`` and ``lift_height`` (the hover height) in m above the told surface,
    ``contact_threshold`` in N, ``approach_speed`` in m/s."""
    if phase is ContactPhase.APPROACH:
        return -approach_speed
    if phase is ContactPhase.LIFT:
        dz = lift_height - height
        if dz > LIFT_BAND_M:
            return g.lift_speed
        return height_speed(dz, g)
    v_n = normal_velocity(f_ref, f_meas, g, f_rate)
    if f_meas < contact_threshold and phase is not ContactPhase.RAMP_DOWN:
        v_n = min(v_n, -approach_speed)  # the force has not built up (yet): approach
    return v_n


class WantedTipVelocity:
    """The wanted tip velocity by stage (module docstring) with ``gains``, the contact ``laws``
    (their force reference, hover height and contact threshold), the impact-limited
    ``approach_speed`` and the in-plane speed bound ``plane_speed`` (m/s)."""

    def __init__(
        self, gains: AdmittanceGains, laws: ContactLaws, approach_speed: float, plane_speed: float
    ) -> None:
        self.gains, self.laws = gains, laws
        self.approach_speed, self.plane_speed = approach_speed, plane_speed

    def __call__(
        self,
        stage: str,
        phase: ContactPhase,
        ex: float,
        ey: float,
        h: float,
        h_pre: float,
        v_ref: FloatArray,
        f_meas: float,
        f_rate: float,
    ) -> tuple[float, float, float, bool]:
        """(vx, vy, v_n) m/s, told frame, and whether an in-plane saturation was active, for
        the tick's ``stage`` and ``phase``: (ex, ey) the in-plane error (m), ``h`` the height
        and ``h_pre`` the pre-contact height (m), ``v_ref`` the in-plane reference velocity
        (m/s, saturated here at ``TIP_SPEED_LIMIT``), ``f_meas`` the normal force (N) and
        ``f_rate`` ḟ_ref (N/s)."""
        if stage == "pre_contact":
            return (*pre_contact_velocity(ex, ey, h_pre - h), False)
        g, laws = self.gains, self.laws
        v_ref_x, v_ref_y, _ = saturate(float(v_ref[0]), float(v_ref[1]), TIP_SPEED_LIMIT)
        vx, vy, limited = plane_velocity(ex, ey, v_ref_x, v_ref_y, g.k_xy, self.plane_speed)
        if stage == "timeout":  # back up to the pre-contact height and wait there
            return vx, vy, height_speed(h_pre - h, g), limited
        v_n = phase_normal_speed(
            phase,
            laws.f_ref,
            f_meas,
            f_rate,
            h,
            laws.lift_height,
            laws.s.contact_threshold,
            self.approach_speed,
            g,
        )
        return vx, vy, v_n, limited
