"""The rate-aware joint-speed bound: q̈ bounded so that the velocity can still be held at v̄
given how fast the torque-rate box lets q̈ be taken back (our derivation).

The one-tick bound v + q̈ dt ≤ v̄ keeps only the next velocity under v̄; but the torque-rate box
|τ(k) − τ(k−1)| ≤ ρ dt also limits how fast q̈ can be reversed afterwards, so a large q̈ allowed
now can carry the joint far past v̄ over the ticks it takes to cancel. Holding the other
accelerations, a change Δq̈_i of joint i needs Δτ = M_{:,i} Δq̈_i, so per tick q̈_i can be
reduced by at most

    δ_i = κ · min_j ρ_j dt / |M_ji|        (rad/s² per tick; κ = ``REVERSAL_SHARE``)

(M the joint-space inertia, kg·m²; ρ the torque rate, N·m/s; κ < 1 leaves torque rate for
the other joints and for the change of h(q, v) and of the contact force). If q̈ = a > 0 now
and it falls by δ each tick after, the velocity peaks at v + dt Σ_k max(a − k δ, 0) ≤
v + dt (a + a²/(2δ)) (the sum of a decreasing sequence is at most its first term plus its
integral). Requiring that peak ≤ v̄ with x = (v̄ − v)/dt gives a²/(2δ) + a − x ≤ 0, i.e.

    q̈ ≤ q̈⁺_v = 2x / (1 + √(1 + 2 max(x, 0)/δ)),      x = (v̄ − v)/dt
    q̈ ≥ q̈⁻_v = −2y / (1 + √(1 + 2 max(y, 0)/δ)),     y = (v̄ + v)/dt

(rad/s²; the root δ(√(1 + 2x/δ) − 1) in its cancellation-free form). For x ≤ 0 (at or past
v̄) the upper bound is the one-tick bound x itself (braking: the peak is the next velocity); it
is ≤ x always, and → x as δ → ∞ (δ = ∞ gives x exactly: no rate box, the one-tick bound). The
bound is recursively feasible: after a = q̈⁺_v the next tick's x' = a²/(2δ) admits a − δ,
since (a − δ) + (a − δ)²/(2δ) = a²/(2δ) − δ/2. Past +v̄ the lower bound could exceed the
upper one (a fast joint may not brake so hard that it could not stop the braking before −v̄);
there the braking side wins: q̈⁻_v ← min(q̈⁻_v, q̈⁺_v), and symmetrically past −v̄.
"""

from __future__ import annotations

import casadi as ca

REVERSAL_SHARE = 0.5  # κ: the share of a joint's torque-rate step its own q̈ reversal may use


def inverse_reversal_rate(M: ca.SX, inv_tau_step: ca.SX) -> ca.SX:
    """1/δ_i = max_j |M_ji| / (ρ_j dt) / κ, (rad/s² per tick)⁻¹ (module docstring; δ_i is how
    much q̈_i can be reduced in one tick with the others held), from ``inv_tau_step`` =
    1/(ρ dt) (1/(N·m); 0: no rate box) and the joint-space inertia ``M`` (kg·m², symmetric).
    The inverse needs no division (|M_ji| = 0: no bound from joint j) and 0 means δ = ∞."""
    nv = M.shape[0]
    scaled = ca.fabs(M) * ca.repmat(inv_tau_step / REVERSAL_SHARE, 1, nv)
    return ca.vertcat(*[ca.mmax(scaled[:, i]) for i in range(nv)])


def speed_bounds(
    v: ca.SX, v_max: ca.SX, dt: ca.SX, inv_delta: ca.SX | None = None
) -> tuple[ca.SX, ca.SX]:
    """(q̈⁻_v, q̈⁺_v), rad/s²: the rate-aware speed bound of the module docstring for the
    velocity ``v`` and speed limit ``v_max`` (rad/s), the period ``dt`` (s) and the inverse
    reversal rate ``inv_delta`` = 1/δ (:func:`inverse_reversal_rate`); None: the one-tick
    bound (±v̄ − v)/dt."""
    inv_dt = 1.0 / dt
    up, down = (v_max - v) * inv_dt, (v_max + v) * inv_dt
    if inv_delta is None:
        return -down, up
    hi = 2.0 * up / (1.0 + ca.sqrt(1.0 + 2.0 * ca.fmax(up, 0.0) * inv_delta))
    lo = -2.0 * down / (1.0 + ca.sqrt(1.0 + 2.0 * ca.fmax(down, 0.0) * inv_delta))
    # past ±v̄ the braking side wins (the band would otherwise be empty)
    return ca.if_else(up < 0.0, ca.fmin(lo, hi), lo), ca.if_else(down < 0.0, ca.fmax(hi, lo), hi)


def within(lo: ca.SX, hi: ca.SX, band_lo: ca.SX, band_hi: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(lo, hi) moved into [band_lo, band_hi]: each bound clipped into the band, so an interval
    that misses the band becomes its nearest end, and lo ≤ hi stays."""
    return ca.fmin(ca.fmax(lo, band_lo), band_hi), ca.fmax(ca.fmin(hi, band_hi), band_lo)
