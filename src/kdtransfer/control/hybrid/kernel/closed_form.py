"""The tick's QP in closed form when no joint-acceleration or torque bound is active.

The controller's QP (x = [q̈, τ, f_n], ProxSuite's convention ½ xᵀHx + gᵀx)::

    min  ½ q̈ᵀ H_qq q̈ + g_qᵀ q̈ + ½ ε ‖τ‖² + ½ h_f f_n² + g_f f_n
    s.t. M q̈ − τ − J_cᵀ f_n = b,   q̈⁻ ≤ q̈ ≤ q̈⁺,   τ⁻ ≤ τ ≤ τ⁺,   f⁻ ≤ f_n ≤ f⁺

The dynamics give τ = T z − b with z = [q̈, f_n] and T = [M, −J_cᵀ], so without the q̈ and τ
bounds the problem is the convex quadratic in z

    min  ½ zᵀ H_z z + g_zᵀ z,   H_z = blkdiag(H_qq, h_f) + ε TᵀT,   g_z = [g_q; g_f] − ε Tᵀ b,

subject only to f⁻ ≤ f_n ≤ f⁺. Writing H_z = [[A, c], [cᵀ, d]] and g_z = [g_a; g_d]: for a
given f_n the best q̈ is q̈(f) = a₀ + a₁ f with a₀ = −A⁻¹ g_a, a₁ = −A⁻¹ c; the reduced cost
is a 1-D convex quadratic with its minimum at f_a = −(g_d + cᵀ a₀) / (d + cᵀ a₁) (the
denominator is the Schur complement of A, > 0). Its minimum on the interval is
f* = clip(f_a, f⁻, f⁺), and (q̈(f*), T z* − b, f*) solves the problem with only the force
bound. If that point also satisfies every q̈ and τ bound, it is the QP's optimum (the optimum
of a relaxation that is feasible for the full problem), exact up to rounding: no iteration,
no tolerance. Otherwise the controller hands the QP to ProxSuite.

In free space f⁻ = f⁺ = 0 and f* = 0; in contact the force bound is the common active one
(f* = f_cap), which the clip covers exactly.
"""

from __future__ import annotations

import casadi as ca


def closed_form_solution(
    H_qq: ca.SX,
    g_q: ca.SX,
    h_f: ca.SX,
    g_f: ca.SX,
    M: ca.SX,
    j_c: ca.SX,
    b: ca.SX,
    eps: ca.SX,
    lb: ca.SX,
    ub: ca.SX,
) -> tuple[ca.SX, ca.SX]:
    """(x*, ok): the QP's solution with only the force bound, and 1 where x* meets every
    bound (``lb``/``ub`` over x = [q̈, τ, f_n]) and is finite, else 0 (see the module
    docstring). ``j_c`` is the contact row J_c (1 × nv), ``b`` the dynamics' right side."""
    nv = M.shape[0]
    T = ca.horzcat(M, -j_c.T)
    H_z = ca.diagcat(H_qq, h_f) + eps * ca.mtimes(T.T, T)
    g_z = ca.vertcat(g_q, g_f) - eps * ca.mtimes(T.T, b)
    A, c, d = H_z[:nv, :nv], H_z[:nv, nv], H_z[nv, nv]
    a = -ca.solve(A, ca.horzcat(g_z[:nv], c))
    a0, a1 = a[:, 0], a[:, 1]
    f_a = -(g_z[nv] + ca.dot(c, a0)) / (d + ca.dot(c, a1))
    f = ca.fmin(ca.fmax(f_a, lb[2 * nv]), ub[2 * nv])
    qdd = a0 + a1 * f
    tau = ca.mtimes(M, qdd) - j_c.T * f - b
    x = ca.vertcat(qdd, tau, f)
    inside = ca.logic_and(ca.mmin(x >= lb), ca.mmin(x <= ub))
    finite = ca.mmin(ca.fabs(x) <= 1e300)  # false for NaN and ±inf
    return x, ca.logic_and(inside, finite)
