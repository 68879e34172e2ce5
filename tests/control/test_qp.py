"""Every QP the controller builds: dynamics equality, bounds, and agreement with qpsolvers."""

from __future__ import annotations

import numpy as np
import pytest
from random_ticks import random_tick

import kdtransfer as kd
from kdtransfer.control import RobotState, Setpoint
from kdtransfer.control.hybrid.solvers import QpSolversBackend


@pytest.mark.parametrize("closed_form", [True, False])
def test_solution_matches_independent_solver_on_random_ticks(robot, q_draw, closed_form):
    """1000 random ticks: the controller's QP solution (the closed form where no q̈/τ bound is
    active and warm-started ProxSuite elsewhere; or ProxSuite on every tick) against DAQP
    (dual active set) through qpsolvers. (quadprog needs a strictly positive-definite H and
    rejects the τ block.)"""
    solver = "daqp"
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3, closed_form=closed_form)
    other = QpSolversBackend(ctrl.layout.n, robot.nv, solver=solver)
    rng = np.random.default_rng(7)
    lay = ctrl.layout
    worst_eq = worst_bound = worst_diff = worst_gap = 0.0
    relaxed = 0
    for k in range(1000):
        state, sp = random_tick(rng, q_draw, k)
        out = ctrl.step(state, sp)
        assert np.all(np.isfinite(out.tau))
        assert np.all(np.abs(out.tau) <= robot.limits.torque + 1e-12)
        if not out.info["qp_status"]:
            continue  # a safe-hold tick: no QP
        x = ctrl.solution
        if out.info["relaxed"]:
            # joint bounds soft: dynamics exact (to DAQP's accuracy, relative to the largest
            # torque term), torque and force boxes hard
            scale = max(1.0, float(np.abs(ctrl.b_eq).max()))
            np.testing.assert_allclose(ctrl.A_eq @ x, ctrl.b_eq, rtol=0, atol=1e-8 * scale)
            box = slice(robot.nv, None)
            # the solution meets the hard boxes to DAQP's primal tolerance, the emitted torque
            # exactly (the output clips it to this tick's box last)
            assert np.all(x[box] >= ctrl.lb[box] - 1e-7) and np.all(x[box] <= ctrl.ub[box] + 1e-7)
            tau_box = lay.tau
            assert np.all(out.tau >= ctrl.lb[tau_box]) and np.all(out.tau <= ctrl.ub[tau_box])
            relaxed += 1
            continue
        H, g, A, b, lb, ub = ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub
        worst_eq = max(worst_eq, float(np.abs(A @ x - b).max()))
        worst_bound = max(worst_bound, float(max(np.max(lb - x), np.max(x - ub))))
        ref = other.solve(H, g, A, b, lb, ub)
        assert ref.success, ref.status
        worst_diff = max(worst_diff, float(np.abs(ref.x - x).max() / max(1.0, np.abs(x).max())))
        # optimal, not just close: H is ε-regularised (cond ≈ 1e8), so along its flattest
        # directions two exact solvers may differ by more than the objective does
        cost = float(g @ x + 0.5 * x @ H @ x)
        cost_ref = float(g @ ref.x + 0.5 * ref.x @ H @ ref.x)
        worst_gap = max(worst_gap, (cost - cost_ref) / max(1.0, abs(cost_ref)))
        # the emitted torque is the QP's, rounded to 1e-9 N·m (it already satisfies the box)
        np.testing.assert_allclose(
            out.tau, np.clip(x[lay.tau], lb[lay.tau], ub[lay.tau]), rtol=0, atol=1e-9
        )
    assert worst_eq <= 1e-8
    assert worst_bound <= 1e-8
    assert worst_gap <= 1e-9
    assert worst_diff <= 1e-5
    assert relaxed > 0


def test_dynamics_equality_holds_in_world_terms(robot, q_draw):
    """M q̈ + h = τ + J_linᵀ n̂ f_n for the solution (independently of the QP's own matrices)."""
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3)
    rng = np.random.default_rng(3)
    lay = ctrl.layout
    for k in range(50):
        state, sp = random_tick(rng, q_draw, k)
        out = ctrl.step(state, sp)
        if not out.info["qp_status"]:
            continue
        x = ctrl.solution
        qdd, tau, f = x[lay.qdd], x[lay.tau], x[lay.force]
        lhs = robot.mass_matrix(state.q) @ qdd + robot.bias(state.q, state.v)
        jn = ctrl.surface.normal @ robot.tip_jacobian(state.q)[:3]
        np.testing.assert_allclose(lhs, tau + jn * f, atol=1e-8)


def test_backend_is_persistent_and_warm_started(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3, closed_form=False)
    qp_object = ctrl.backend._qp
    state = RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0)
    iters = []
    for k in range(50):
        state.t = k * 1e-3
        out = ctrl.step(state, Setpoint(p=np.array([-0.05, 0.0]), force=0.0, t=k * 1e-3))
        iters.append(out.info["iterations"])
    assert ctrl.backend._qp is qp_object  # never rebuilt in the loop
    assert np.mean(iters[10:]) <= np.mean(iters[:1]) + 1  # warm starts need few iterations
