"""The controller's per-tick decisions as CasADi expressions, compiled into the tick kernel.

Three small laws run every tick before the QP is built:

* the contact-phase machine (:func:`phase_step`; the law in
  :mod:`~kdtransfer.control.shared.phases`);
* the leaky force PI (:func:`force_pi_step`; the law in
  :mod:`~kdtransfer.control.hybrid.tasks.contact_force`);
* the free-space height target of the normal-motion task (approach down, lift up at
  ``v_lift`` to the hover height; the target never leads the tip by more than ``max_lead``;
  entering free space it starts from the tip's height). The approach speed depends on the
  height h above the believed surface (the *approach law*)::

      v_app(h) = v_touch + (v_far − v_touch) · clip((h − h_slow) / (h_far − h_slow), 0, 1)

  with v_touch = ``v_approach``: contact can only be made within ``h_slow`` of the believed
  plane (which covers the untold offsets the controller tolerates), and there the tip moves at
  v_touch, whose impact on a surface of stiffness k with the tip's effective mass m is about
  v_touch √(m k) (a spring hit at speed); the kernel passes the touch-down law's landing
  speed (:func:`.touchdown.landing_speed`: slower within ``h_land`` of the plane) as v_touch.
  *Pre-contact pose*: while the tip is not ``ready``
  (pen axis error above ``ready_axis`` or in-plane distance to the reference above
  ``ready_dist``), the target does not descend: below ``h_pre`` it rises at ``v_lift`` to
  ``h_pre``, above it holds, until the pen is perpendicular above its first setpoint.

These expressions are the laws' only definition: Python callers step the first two through
:class:`~kdtransfer.control.shared.contact_law_function.ContactLaws` (the same expressions,
compiled), and ``tests/control/test_tick_logic.py`` checks them against readable Python
oracles in ``tests/oracles`` on random input sequences.

Their state lives in the kernel's parameter vector (group ``state``, :data:`STATE`); the
kernel returns the next state and the controller stores it back only when the tick is valid
(an invalid or stale tick leaves every law where it was).

Phases are coded as numbers, :data:`PHASE_CODE`. Expressions are branch-free (``if_else``
evaluates both sides), so every intermediate is finite for finite inputs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import casadi as ca

from kdtransfer.interface.messages import ContactPhase

PHASES = (
    ContactPhase.APPROACH,
    ContactPhase.RAMP_UP,
    ContactPhase.DRAW,
    ContactPhase.RAMP_DOWN,
    ContactPhase.LIFT,
)
PHASE_CODE = {p: float(i) for i, p in enumerate(PHASES)}
APPROACH, RAMP_UP, DRAW, RAMP_DOWN, LIFT = (PHASE_CODE[p] for p in PHASES)

# the laws' state, in this order (the kernel's ``state`` group and its ``state_next`` output)
STATE = (
    "phase",  # PHASE_CODE of the phase
    "f_ref",  # rate-limited force reference, N
    "contact_height",  # tip height where contact was found, m (valid if has_contact_height)
    "has_contact_height",
    "lost",  # 1: contact lost / surface not found, latched until f_des = 0
    "above",  # ticks the force has been above the contact threshold
    "below_time",  # s the force has been below the loss threshold
    "integral",  # force PI integral, N·s
    "z_target",  # free-space height target, m
    "free",  # 1 if the last tick moved in free space (height target active)
    "ix",  # in-plane integral of the path error, surface x, m·s
    "iy",  # … surface y
    "gx",  # surface slope estimate along told x, m/m (:mod:`.surface_law`)
    "gy",  # … along told y
    "gw",  # the slope estimate's information, in units of slope_track_length (0 … 1)
)
PHASE_SETTINGS = (
    "contact_threshold",
    "contact_fraction",
    "contact_floor",
    "debounce",
    "force_rate",
    "draw_force_rate",
    "loss_fraction",
    "loss_floor",
    "loss_time",
    "max_sink",
    "surface_track_time",
    "max_search",
    "hover",
    "dt",
)
PI_SETTINGS = ("kp", "ki", "leak", "cap")
MOTION_SETTINGS = (
    "v_approach",  # m/s
    "v_lift",  # m/s
    "max_lead",  # m
    "excess_to_accel",  # m/s² per N of negative push
    "mu",  # μ̂ of the Coulomb model
    "friction_model",  # 1: Coulomb model along the reference velocity
    "friction_measured",  # 1: measured tangential force as a disturbance
    "speed_eps",  # m/s, smoothing of sign(v)
    "v_far",  # m/s, approach speed far above the believed surface
    "h_slow",  # m, below this height the approach is at v_approach
    "h_far",  # m, above this height the approach is at v_far
    "h_pre",  # m, pre-contact height: a tip that is not ready rises to it
    "ready_axis",  # sin θ, pen-axis error below which the pen counts as perpendicular
    "ready_dist",  # m, in-plane distance below which the tip is above its reference
)


def in_contact(phase: ca.SX) -> ca.SX:
    return ca.logic_or(ca.logic_or(phase == RAMP_UP, phase == DRAW), phase == RAMP_DOWN)


def phase_step(
    st: Mapping[str, ca.SX],
    f_des: ca.SX,
    f_meas: ca.SX,
    height: ca.SX,
    s: Mapping[str, ca.SX],
    ramp_rate: Callable[[ca.SX, ca.SX, ca.SX], ca.SX] | None = None,
    advance: ca.SX | float = 0.0,
) -> dict[str, ca.SX]:
    """One tick of the contact-phase machine (see :mod:`kdtransfer.control.shared.phases`): the new
    phase, f_ref, contact height, lost flag and debounce/loss timers.

    ``st``: the state entries of :data:`STATE` it reads; ``f_des``, ``f_meas`` desired and
    measured normal force (N); ``height`` tip height above the believed plane (m); ``s``: the
    settings of :data:`PHASE_SETTINGS` (``dt`` in s). ``advance`` (m) is the predicted change
    of the surface height under the pen this tick (the slope estimate times the in-plane step,
    :mod:`.surface_law`), added to the contact height in every phase (in contact it is what
    contact loss is decided against; lifted, the hover height above it)."""
    ie = ca.if_else
    ph, f_ref, lost = st["phase"], st["f_ref"], st["lost"]
    above, below, c_h, has_h = (
        st["above"],
        st["below_time"],
        st["contact_height"],
        st["has_contact_height"],
    )
    dt = s["dt"]
    # the surface under the pen moves with it (in every phase: a lifted pen's hover height
    # follows a rising surface, so the lift clears it)
    c_a = ie(has_h > 0.5, c_h + advance, c_h)

    # latched loss: stay lifted until the stroke ends
    lost_br = {
        "phase": LIFT + 0 * ph,
        "f_ref": 0 * f_ref,
        "lost": ie(f_des <= 0.0, 0.0, 1.0),
        "above": above,
        "below_time": below,
        "contact_height": c_a,
        "has_contact_height": has_h,
    }

    # free space (approach or lift): look for contact while a force is wanted
    wanted = f_des > 0.0
    on = ca.fmin(ca.fmax(s["contact_fraction"] * f_des, s["contact_floor"]), s["contact_threshold"])
    above_new = ie(f_meas > on, above + 1.0, 0.0)
    found = ca.logic_and(wanted, above_new >= s["debounce"])
    gave_up = ca.logic_and(ca.logic_and(wanted, ca.logic_not(found)), height < -s["max_search"])
    free_br = {
        "phase": ie(wanted, ie(found, RAMP_UP, ie(gave_up, LIFT, APPROACH)), LIFT),
        "f_ref": ie(found, ca.fmin(ca.fmax(f_meas, 0.0), f_des), 0.0),
        "lost": ie(gave_up, 1.0, lost),
        "above": ie(wanted, above_new, above),
        "below_time": ie(found, 0.0, below),
        "contact_height": ie(found, height, c_a),
        "has_contact_height": ie(found, 1.0, has_h),
    }

    # in contact: ramp the reference, detect the end of the ramps and contact loss
    ph1 = ie(f_des <= 0.0, RAMP_DOWN, ie(ph == RAMP_DOWN, RAMP_UP, ph))
    target = ie(ph1 == RAMP_DOWN, 0.0, f_des)
    rate = ie(ph1 == DRAW, s["draw_force_rate"], s["force_rate"])
    if ramp_rate is not None:
        rate = ie(ph1 == RAMP_UP, ramp_rate(f_ref, target, rate), rate)
    step = rate * dt
    f1 = ie(f_ref < target, ca.fmin(target, f_ref + step), ca.fmax(target, f_ref - step))
    ph2 = ie(ca.logic_and(ph1 == RAMP_UP, f1 >= f_des), DRAW, ph1)
    ramping_down = ph2 == RAMP_DOWN
    floor = ca.fmax(s["loss_floor"], s["loss_fraction"] * f1)
    is_below = ca.logic_and(f_meas < floor, f1 > 2.0 * s["loss_floor"])
    below1 = ie(is_below, below + dt, 0.0)
    sunk = ca.logic_and(has_h > 0.5, height < c_a - s["max_sink"])
    lose = ca.logic_or(below1 >= s["loss_time"], sunk)
    track = ca.fmin(1.0, dt / s["surface_track_time"])
    c_h_next = ie(
        ca.logic_and(has_h > 0.5, ca.logic_not(is_below)), c_a + track * (height - c_a), c_a
    )
    contact_br = {
        "phase": ie(ramping_down, ie(f1 <= 0.0, LIFT, RAMP_DOWN), ie(lose, LIFT, ph2)),
        "f_ref": ie(ramping_down, f1, ie(lose, 0.0, f1)),
        "lost": ie(ramping_down, lost, ie(lose, 1.0, lost)),
        "above": above,
        "below_time": ie(ramping_down, below, below1),
        "contact_height": ie(ramping_down, c_h, c_h_next),
        "has_contact_height": has_h,
    }

    free = ca.logic_or(ph == APPROACH, ph == LIFT)
    is_lost = lost > 0.5
    return {k: ie(is_lost, lost_br[k], ie(free, free_br[k], contact_br[k])) for k in contact_br}


def force_pi_step(
    integral: ca.SX, f_ref: ca.SX, f_meas: ca.SX, active: ca.SX, p: Mapping[str, ca.SX], dt: ca.SX
) -> tuple[ca.SX, ca.SX]:
    """(u, next integral) of the leaky force PI (:mod:`~kdtransfer.control.hybrid.tasks.
    contact_force`): force reference and measured force in N, the integral in N·s, ``active``
    1 in contact (else the integral only leaks and u = clip(f_ref, 0, cap)), ``p`` the
    settings of :data:`PI_SETTINGS`, ``dt`` in s."""
    ie = ca.if_else
    cap, kp, ki, leak = p["cap"], p["kp"], p["ki"], p["leak"]
    e = f_ref - f_meas
    u0 = f_ref + kp * e + ki * integral
    saturated = ca.logic_or(ca.logic_and(u0 >= cap, e > 0.0), ca.logic_and(u0 <= -cap, e < 0.0))
    i1 = ie(saturated, integral, integral + dt * (e - leak * integral))
    bound = cap / ca.fmax(ki, 1e-300)
    i2 = ie(ki > 0.0, ca.fmin(ca.fmax(i1, -bound), bound), i1)
    u_active = ca.fmin(ca.fmax(f_ref + kp * e + ki * i2, -cap), cap)
    u_idle = ca.fmin(ca.fmax(f_ref, 0.0), cap)
    i_idle = integral - dt * leak * integral
    return ie(active, u_active, u_idle), ie(active, i2, i_idle)


def height_target(
    phase: ca.SX,
    height: ca.SX,
    z_target: ca.SX,
    was_free: ca.SX,
    lift_height: ca.SX,
    m: Mapping[str, ca.SX],
    dt: ca.SX,
    ready: ca.SX,
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(free, z_ref, ż_ref) of the normal-motion task: free = 1 in APPROACH and LIFT, where
    the task tracks a height target moving at the approach or lift speed (module docstring:
    the approach law and the pre-contact pose; ``ready`` is 1 when the pen is perpendicular
    above its reference)."""
    ie = ca.if_else
    free = ca.logic_or(phase == APPROACH, phase == LIFT)
    z0 = ie(was_free > 0.5, z_target, height)  # entering free space: start at the tip
    lead = m["max_lead"]
    span = ca.fmax(m["h_far"] - m["h_slow"], 1e-9)
    blend = ca.fmin(ca.fmax((height - m["h_slow"]) / span, 0.0), 1.0)
    v_app = m["v_approach"] + (m["v_far"] - m["v_approach"]) * blend
    z_down = ca.fmax(z0 - v_app * dt, height - lead)
    z_up = ca.fmin(ca.fmin(z0 + m["v_lift"] * dt, m["h_pre"]), height + lead)
    z_wait = ie(z0 < m["h_pre"], ca.fmax(z_up, z0), z0)
    is_ready = ready > 0.5
    z_app = ie(is_ready, z_down, z_wait)
    v_app = ie(is_ready, v_app, ie(z0 < m["h_pre"], -m["v_lift"], 0.0))
    z_lift = ca.fmin(ca.fmin(z0 + m["v_lift"] * dt, lift_height), height + lead)
    z_lift = ca.fmax(z_lift, ca.fmin(z0, lift_height))
    approaching = phase == APPROACH
    z_ref = ie(approaching, z_app, z_lift)
    zdot_ref = ie(approaching, -v_app, ie(z_lift < lift_height, m["v_lift"], 0.0))
    return free, ie(free, z_ref, z_target), zdot_ref
