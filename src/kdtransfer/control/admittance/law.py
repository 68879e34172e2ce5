"""Gains of the admittance controller and its normal-direction law.

Sign convention: v_n is the commanded pen-tip velocity along the outward surface normal n̂
(m/s, positive = away from the surface); the force error is e = f_ref − f_meas (N, positive =
press harder). In contact the law is a damper with a dead band, a feed-forward of the force
reference's rate, and a speed bound:

    v_n = clip( −K_a · db(e) − ḟ_ref / k̂ ,  ±v̄_n )
    db(e) = sign(e) · max(|e| − δ, 0)

K_a (m/s per N) is the admittance, δ (N) the dead band, k̂ (N/m) the expected stiffness of
pen, surface and servoed arm in series, v̄_n (m/s) the bound. On a surface of stiffness k the
force then obeys ḟ ≈ k K_a (f_ref − f): a first-order lag of time constant 1/(k K_a), which the
sampled loop (period dt) keeps only while k K_a dt is well below 1 (the sampled lag alternates
with period two as k K_a dt reaches 2, and at the loop's Nyquist rate the servoed arm is
stiffer than its quasi-static k, so the margin is smaller than that k suggests). The default
K_a keeps k K_a dt ≈ 0.3 at 100 Hz for the quasi-static stiffness of the simulated scene
through its velocity servo (:mod:`kdtransfer.sim.velocity_servo`); README gives the measured
stiffness and the force RMSE of neighbouring K_a.

**Gain schedule.** The contact stiffness grows with the force (k ∝ f^e with e below
``SCHEDULE_EXPONENT`` in that scene), so above ``SCHEDULE_FORCE`` the admittance is lowered to
keep k·K_a·dt at its value there: K_a(f_ref) = K_a · min(1, (``SCHEDULE_FORCE`` /
f_ref)^``SCHEDULE_EXPONENT``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from kdtransfer.exceptions import ParameterError

SCHEDULE_FORCE = 8.0  # N, the force up to which K_a is used unscaled
SCHEDULE_EXPONENT = 0.3  # exponent of the stiffness's growth with the force (rounded up)

# (lower, upper) bounds of every gain, in the field's unit.
GAIN_RANGES: dict[str, tuple[float, float]] = {
    "k_xy": (0.0, 200.0),
    "k_rot": (0.0, 200.0),
    "k_lift": (0.0, 200.0),
    "admittance": (1e-5, 1.0),
    "dead_band": (0.0, 5.0),
    "max_normal_speed": (1e-3, 0.2),
    "approach_speed": (1e-4, 0.1),
    "lift_speed": (1e-4, 0.1),
    "max_plane_speed": (1e-3, 1.0),
    "contact_stiffness": (10.0, 1e7),
    "unload_stiffness": (10.0, 1e7),
    "position_cost": (1e-6, 1e6),
    "orientation_cost": (1e-6, 1e6),
    "posture_cost": (0.0, 1e3),
    "lm_damping": (0.0, 1.0),
}


@dataclass(frozen=True)
class AdmittanceGains:
    """Gains of :class:`~kdtransfer.control.admittance.controller.AdmittanceController`.

    Attributes:
        k_xy: in-plane position gain, 1/s: v_xy = v_ref + k_xy (p_ref − p).
        k_rot: orientation gain, 1/s: each tick the target rotation is a fraction
            min(1, k_rot·dt) of the way from the tip's rotation to the pen-perpendicular one.
        k_lift: gain holding the hover height after lift-off, 1/s.
        admittance: K_a, m/s per N of force error.
        dead_band: δ, N.
        max_normal_speed: v̄_n, m/s, bound of the admittance output.
        approach_speed: downward speed in free space before contact, m/s.
        lift_speed: upward speed after the stroke or on contact loss, m/s.
        max_plane_speed: bound of the in-plane velocity command, m/s.
        contact_stiffness: k̂, N/m, tangent stiffness for the feed-forward of ḟ_ref (of pen,
            surface and servoed arm in series; README gives the simulated scene's).
        unload_stiffness: N/m, secant stiffness assumed when the contact is unloaded without a
            usable force reading (open loop at ``force_rate / unload_stiffness``); lower than
            the real one on purpose, so the pen retreats too far rather than too little.
        position_cost, orientation_cost: mink FrameTask costs (per m, per rad).
        posture_cost: mink PostureTask cost (per rad).
        lm_damping: Levenberg-Marquardt damping of the IK QP (mink ``damping``).
    """

    k_xy: float = 20.0
    k_rot: float = 10.0
    k_lift: float = 5.0
    admittance: float = 0.004
    dead_band: float = 0.02
    max_normal_speed: float = 0.03
    approach_speed: float = 0.01
    lift_speed: float = 0.02
    max_plane_speed: float = 0.3
    contact_stiffness: float = 6e3
    unload_stiffness: float = 2.5e3
    position_cost: float = 1.0
    orientation_cost: float = 0.3
    posture_cost: float = 1e-3
    lm_damping: float = 1e-9

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            lo, hi = GAIN_RANGES[f.name]
            ok = isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi
            if not ok:
                raise ParameterError(
                    f"AdmittanceGains.{f.name} must be in [{lo}, {hi}], got {value}"
                )

    @classmethod
    def for_period(cls, dt: float) -> AdmittanceGains:
        """Defaults for control period ``dt`` (s): the loop gains k·dt are kept at or below
        their 100 Hz values at longer periods."""
        scale = min(1.0, 0.01 / dt)
        return cls(k_xy=20.0 * scale, k_rot=10.0 * scale, admittance=0.004 * scale)


def dead_band(e: float, width: float) -> float:
    """sign(e)·max(|e| − width, 0): zero inside the band, continuous outside it."""
    if e > width:
        return e - width
    if e < -width:
        return e + width
    return 0.0


def scheduled_admittance(g: AdmittanceGains, f_ref: float) -> float:
    """K_a(f_ref), m/s per N (module docstring, gain schedule)."""
    if f_ref <= SCHEDULE_FORCE:
        return g.admittance
    return g.admittance * (SCHEDULE_FORCE / f_ref) ** SCHEDULE_EXPONENT


def normal_velocity(
    f_ref: float, f_meas: float, g: AdmittanceGains, f_ref_rate: float = 0.0
) -> float:
    """The admittance law v_n (m/s, + = away from the surface) of the module docstring, with
    the scheduled admittance K_a(f_ref)."""
    v = (
        -scheduled_admittance(g, f_ref) * dead_band(f_ref - f_meas, g.dead_band)
        - f_ref_rate / g.contact_stiffness
    )
    vmax = g.max_normal_speed
    return vmax if v > vmax else (-vmax if v < -vmax else v)
