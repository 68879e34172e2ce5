"""Cartesian limits of the admittance controller's commanded pen-tip motion, each with its source.

The velocity-level controller commands a tip velocity v (world, m/s) each tick; the joint
limits are mink's ``ConfigurationLimit`` and ``VelocityLimit`` inside the IK QP plus the final
clip (:mod:`~kdtransfer.control.admittance.ik`). On top of them, the commanded tip motion obeys

| constant                     | value      | source                                              |
|------------------------------|------------|-----------------------------------------------------|
| ``TIP_SPEED_LIMIT``          | 0.20 m/s   | ``GEN2_MAX_LINEAR_SPEED`` of                        |
|                              |            | :mod:`kdtransfer.tracking.limits` (Gen2 spec sheet) |
| ``TIP_ACCEL_LIMIT``          | 1.0 m/s²   | kdtransfer choice: twice the drawing reference's    |
|                              |            | ``DRAWING_MAX_ACCELERATION``, so a retimed          |
|                              |            | reference is followed with headroom                 |
| ``PLANE_ERROR_LIMIT``        | 5 mm       | kdtransfer choice: k_xy·5 mm = 0.1 m/s of feedback  |
|                              |            | at the default k_xy, half the tip speed limit       |
| ``ROTATION_RATE_LIMIT``      | 0.25 rad/s | kdtransfer choice: 30° in ≈ 2 s, well below the     |
|                              |            | 36°/s wrist speed limit                             |
| ``ROTATION_ACCEL_LIMIT``     | 0.5 rad/s² | kdtransfer choice: full rate after 0.5 s            |
| ``PRE_CONTACT_SPEED``        | 0.05 m/s   | kdtransfer choice: a quarter of the tip speed limit |
| ``JOINT_ACCEL_LIMIT``        | 4 rad/s²   | kdtransfer choice: the 48°/s limit reached in 0.2 s;|
|                              |            | a joint command reversing at the wrist singularity |
|                              |            | is ramped, so the servo does not overshoot it      |

**Pre-contact pose (any start).** Before a stroke's first contact, when the pen is more than
``PRE_ENTRY_TILT`` off the told normal or the tip more than ``PRE_ENTRY_DISTANCE`` from the first
setpoint in the plane, the controller first moves the tip to the pre-contact pose: above the
setpoint (x, y) at h_pre = clip(h_start, ``PRE_MIN_HEIGHT``, ``PRE_MAX_HEIGHT``) over the told
surface, pen perpendicular. The tip velocity is v = K_pre·(p_pre − p) bounded in norm by
``PRE_CONTACT_SPEED`` (K_pre = ``PRE_CONTACT_GAIN``), the pen turned at the rotation rate
above; force readings are not used for contact detection meanwhile (the wrist sensor sees the
arm's inertia). The stage ends when the pen is within ``PRE_DONE_TILT`` of perpendicular and the
tip within ``PRE_DONE_DISTANCE`` of p_pre, or after ``PRE_TIMEOUT`` (e.g. stuck at the wrist
singularity q₅ = π; the approach then starts from where the pen is, flagged
``TRACKING_DEGRADED`` until contact); the approach follows at the impact-limited speed.
``PRE_MIN_HEIGHT`` (15 mm) leaves 5 mm over a surface up to ``SURFACE_OFFSET_TOL_M`` (1 cm,
:mod:`~kdtransfer.control.shared.tick_monitor`) higher than told.

**Saturated errors (smooth, bounded motion from any start).** The in-plane feedback is
k_xy·sat(p_ref − p, ``PLANE_ERROR_LIMIT``) (the error vector scaled to that norm), the
orientation target moves towards the pen-perpendicular one at ω_k = min(k_rot·θ, ω̄,
ω_{k−1} + α̇·dt) (θ the rotation angle left, ω̄ = ``ROTATION_RATE_LIMIT``, α̇ =
``ROTATION_ACCEL_LIMIT``), and the whole commanded tip velocity is first bounded
in norm by ``TIP_SPEED_LIMIT`` and then rate-limited: ‖v_k − v_{k−1}‖ ≤ ``TIP_ACCEL_LIMIT``·dt
(in contact only its in-plane part: the admittance law's normal speed is not delayed). The
IK's joint command is rate-limited last, |q̇_k − q̇_{k−1}| ≤ ``JOINT_ACCEL_LIMIT``·dt, before
the hard clip to the joint speed and position limits.

**Impact model (approach speed).** A tip of effective mass m meeting a surface of stiffness k
at speed v peaks, undamped, at F = v·√(m k) (the energy ½ m v² stored as ½ F²/k). With
m ≈ ``EFFECTIVE_TIP_MASS_KG`` = 2.8 kg (the Gen2's operational-space inertia along the vertical
at the drawing posture, an assumption of this bound) the approach speed is limited to
v ≤ F_imp/√(m k): F_imp = the force cap for the default soft surface
(``SOFT_SURFACE_STIFFNESS``, the quasi-static stiffness of pen, mat and servoed arm, ≈ 6e3 N/m)
and 2 × the cap for a stiff one (``STIFF_SURFACE_STIFFNESS`` = 1e5 N/m, a bare table); the
smaller of the two speeds is used.
"""

from __future__ import annotations

import math

import numpy as np

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.tracking.limits import DRAWING_MAX_ACCELERATION, GEN2_MAX_LINEAR_SPEED

TIP_SPEED_LIMIT = GEN2_MAX_LINEAR_SPEED  # m/s
TIP_ACCEL_LIMIT = 2.0 * DRAWING_MAX_ACCELERATION  # m/s²
PLANE_ERROR_LIMIT = 0.005  # m
ROTATION_RATE_LIMIT = 0.25  # rad/s
ROTATION_ACCEL_LIMIT = 0.5  # rad/s²
PRE_CONTACT_SPEED = 0.05  # m/s
PRE_CONTACT_GAIN = 5.0  # 1/s
PRE_CONTACT_REACH = 0.15  # m, a first setpoint farther than this is flagged infeasible
PRE_ENTRY_TILT = math.radians(3.0)  # rad
PRE_ENTRY_DISTANCE = 0.005  # m
PRE_DONE_TILT = math.radians(0.5)  # rad
PRE_DONE_DISTANCE = 0.001  # m
PRE_TIMEOUT = 4.0  # s: 10 cm at PRE_CONTACT_SPEED plus 30° at ROTATION_RATE_LIMIT, doubled
PRE_MIN_HEIGHT = 0.015  # m above the told surface
PRE_MAX_HEIGHT = 0.03  # m above the told surface
JOINT_ACCEL_LIMIT = 4.0  # rad/s², bound of the joint command's change per second
JOINT_SPEED_ACTIVE = 0.99  # fraction of a joint speed limit at which it counts as active
EFFECTIVE_TIP_MASS_KG = 2.8  # kg, assumed effective mass of the arm at the tip
SOFT_SURFACE_STIFFNESS = 6e3  # N/m
STIFF_SURFACE_STIFFNESS = 1e5  # N/m


def impact_speed_limit(force_cap: float) -> float:
    """Largest approach speed (m/s) whose undamped impact v·√(m k) stays under the cap on the
    soft surface and under twice the cap on the stiff one (module docstring)."""
    soft = force_cap / math.sqrt(EFFECTIVE_TIP_MASS_KG * SOFT_SURFACE_STIFFNESS)
    stiff = 2.0 * force_cap / math.sqrt(EFFECTIVE_TIP_MASS_KG * STIFF_SURFACE_STIFFNESS)
    return min(soft, stiff)


def saturate(x: float, y: float, limit: float) -> tuple[float, float, bool]:
    """(x, y) scaled to norm ``limit`` if longer; the bool says whether it was."""
    n = math.hypot(x, y)
    if n > limit:
        s = limit / n
        return x * s, y * s, True
    return x, y, False


def bound_velocity(v: FloatArray, v_prev: FloatArray, dt: float) -> tuple[FloatArray, bool]:
    """v bounded to ‖v‖ ≤ TIP_SPEED_LIMIT, then ‖v − v_prev‖ ≤ TIP_ACCEL_LIMIT·dt (3-vectors,
    m/s); the bool says whether either bound was active. Plain floats: cheaper at size 3."""
    x, y, z = (float(c) for c in v)
    px, py, pz = (float(c) for c in v_prev)
    limited = False
    n = math.sqrt(x * x + y * y + z * z)
    if n > TIP_SPEED_LIMIT:
        s = TIP_SPEED_LIMIT / n
        x, y, z = x * s, y * s, z * s
        limited = True
    dx, dy, dz = x - px, y - py, z - pz
    step = math.sqrt(dx * dx + dy * dy + dz * dz)
    dmax = TIP_ACCEL_LIMIT * dt
    if step > dmax:
        s = dmax / step
        x, y, z = px + dx * s, py + dy * s, pz + dz * s
        limited = True
    return np.array([x, y, z]), limited


def rotation_step(
    current: FloatArray, goal: FloatArray, k_rot: float, dt: float, omega_prev: float
) -> tuple[FloatArray, float]:
    """(The rotation a fraction of the way from ``current`` to ``goal`` (world-from-tip, 3×3),
    its rate ω_k rad/s): the angle moved this tick is ω_k·dt with ω_k = min(k_rot·θ,
    ROTATION_RATE_LIMIT, ω_{k−1} + ROTATION_ACCEL_LIMIT·dt), θ the angle between them
    (axis-angle of currentᵀ·goal; the step is Rodrigues' R = cI + sK + (1 − c)aaᵀ)."""
    rel = current.T @ goal
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rel.tolist()
    c = max(-1.0, min(1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    theta = math.acos(c)
    if theta < 1e-9:
        return np.array(goal, dtype=float), 0.0
    omega = min(k_rot * theta, ROTATION_RATE_LIMIT, omega_prev + ROTATION_ACCEL_LIMIT * dt)
    step = min(omega * dt, theta)
    if math.pi - theta < 1e-6:  # half-turn: axis from the symmetric part
        w, vecs = np.linalg.eigh(0.5 * (rel + rel.T))
        ax, ay, az = vecs[:, int(np.argmax(w))].tolist()
    else:
        k = 0.5 / math.sin(theta)
        ax, ay, az = (r21 - r12) * k, (r02 - r20) * k, (r10 - r01) * k
    cs, sn = math.cos(step), math.sin(step)
    t = 1.0 - cs
    r = np.array(
        [
            [cs + t * ax * ax, t * ax * ay - sn * az, t * ax * az + sn * ay],
            [t * ay * ax + sn * az, cs + t * ay * ay, t * ay * az - sn * ax],
            [t * az * ax - sn * ay, t * az * ay + sn * ax, cs + t * az * az],
        ]
    )
    return np.asarray(current @ r, dtype=float), omega


def pen_tilt(rotation: FloatArray, normal: FloatArray) -> float:
    """Angle (rad) between the pen axis (the tip frame's z, world) and −n̂."""
    c = -float(np.asarray(rotation)[:, 2] @ normal)
    return math.acos(max(-1.0, min(1.0, c)))


def pen_rotation(surface: SurfaceFrame, rotation: FloatArray) -> FloatArray:
    """The pen-perpendicular tip rotation over ``surface`` with the yaw of ``rotation``
    (world from tip, 3×3): the tool rotation whose yaw is atan2 of the tip x axis's surface
    components after flipping the pen's y and z axes."""
    m = np.ascontiguousarray(surface.rotation.T) @ rotation @ np.diag([1.0, -1.0, -1.0])
    return surface.tool_rotation(math.atan2(m[1, 0], m[0, 0]))
