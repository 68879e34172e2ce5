"""The tick's second compiled function: the torque that leaves, and which limits are active.

    output(x, lb, ub, τ̄) → τ, x_ok, active

τ = clip(round(x_τ, 10^−``TORQUE_DECIMALS`` N·m), lb_τ, ub_τ) (rounding makes closed-loop runs
bit-reproducible across processes: a QP backend's summation order may differ by ~1e-17 N·m);
x_ok = every entry of x finite; active = how many joint-acceleration bounds, torque bounds at
±τ̄ and torque-rate bounds the solution sits on (within ``ACTIVE_TOL``), and whether the force
is at its cap (:data:`ACTIVE_LIMITS`).
"""

from __future__ import annotations

import casadi as ca

TORQUE_DECIMALS = 9  # τ is rounded to 1e-9 N·m before the clip (bit-reproducible runs)
ACTIVE_TOL = 1e-7  # a bound is active when the solution is this close to it (rad/s², N·m, N)
ACTIVE_LIMITS = ("joint", "torque", "torque_rate", "force_cap")  # the output's ``active``


def output_function(nv: int) -> ca.Function:
    """The output function for an arm with ``nv`` joints (x = [q̈, τ, f_n], 2 nv + 1)."""
    n = 2 * nv + 1
    x, xl, xu = ca.SX.sym("x", n), ca.SX.sym("lb", n), ca.SX.sym("ub", n)
    scale = 10.0**TORQUE_DECIMALS
    tau = ca.floor(x[nv : 2 * nv] * scale + 0.5) / scale
    tau = ca.fmin(ca.fmax(tau, xl[nv : 2 * nv]), xu[nv : 2 * nv])
    x_ok = ca.mmin(ca.fabs(x) <= 1e300)  # false for NaN and ±inf
    # active limits: counts of bounds the solution sits on (within ACTIVE_TOL)
    tau_max = ca.SX.sym("tau_max", nv)
    at_lo = x <= xl + ACTIVE_TOL
    at_hi = x >= xu - ACTIVE_TOL
    on_box = ca.logic_or(at_lo, at_hi)
    qdd_active = ca.sum1(on_box[:nv])
    tau_x = x[nv : 2 * nv]
    at_peak = ca.fabs(tau_x) >= tau_max - ACTIVE_TOL
    torque_active = ca.sum1(ca.logic_and(on_box[nv : 2 * nv], at_peak))
    rate_active = ca.sum1(ca.logic_and(on_box[nv : 2 * nv], ca.logic_not(at_peak)))
    f = 2 * nv
    cap_active = ca.logic_and(at_hi[f], xu[f] > 0.0)
    active = ca.vertcat(qdd_active, torque_active, rate_active, cap_active)
    tau, x_ok, active = ca.densify(tau), ca.densify(x_ok), ca.densify(active)
    return ca.Function(
        "kd_output",
        [x, xl, xu, tau_max],
        [tau, x_ok, active],
        ["x", "lb", "ub", "tau_max"],
        ["tau", "ok", "active"],
    )
