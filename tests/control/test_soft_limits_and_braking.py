"""The relaxed problem (joint limits as soft bounds) and the safe hold's braking law."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import qpsolvers

import kdtransfer as kd
from kdtransfer.control.hybrid.safe_hold import BRAKE_AFTER_TICKS
from kdtransfer.control.hybrid.solvers.soft_limits import VIOLATION_WEIGHT, SoftJointLimitQP
from kdtransfer.interface.messages import ControlFlag, ControllerStatus, RobotState, Setpoint


def _qp_at_limit(robot, q_draw, joint: int, side: int, room: float, speed: float):
    """The controller's QP for a state heading at ``speed`` rad/s towards the ``side``
    (+1 upper, −1 lower) position limit of ``joint``, ``room`` rad away."""
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3)
    sp = Setpoint(p=np.array([-0.05, 0.0]), t=0.0)
    ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.0), sp)
    lim = robot.limits
    q = q_draw.copy()
    edge = lim.position_upper if side > 0 else lim.position_lower
    q[joint] = edge[joint] - side * room
    v = np.zeros(6)
    v[joint] = side * speed
    out = ctrl.step(RobotState(q, v, 0.0, None, 1e-3), Setpoint(p=np.array([-0.05, 0.0]), t=1e-3))
    return ctrl, out, q, v


def _reference(H, g, A, b, lb, ub, nv, w, band=None):
    """The same relaxed problem in the textbook slack form, by qpsolvers' DAQP:
    min ½xᵀHx + gᵀx + ½w‖s⁺‖² + ½w‖s⁻‖², q̈ − s⁺ ≤ q̈⁺, q̈ + s⁻ ≥ q̈⁻, s ≥ 0, and with a
    speed band (q̈⁻_v, q̈⁺_v) the hard rows q̈⁻_v ≤ q̈ ≤ q̈⁺_v."""
    n = H.shape[0]
    ny = n + 2 * nv
    P = np.zeros((ny, ny))
    P[:n, :n] = H
    P[n:, n:] = w * np.eye(2 * nv)
    q = np.concatenate([g, np.zeros(2 * nv)])
    Aeq = np.hstack([A, np.zeros((nv, 2 * nv))])
    G = np.zeros((2 * nv, ny))
    G[:nv, :nv], G[:nv, n : n + nv] = np.eye(nv), -np.eye(nv)
    G[nv:, :nv], G[nv:, n + nv :] = -np.eye(nv), -np.eye(nv)
    h = np.concatenate([ub[:nv], -lb[:nv]])
    if band is not None:
        rows = np.zeros((2 * nv, ny))
        rows[:nv, :nv], rows[nv:, :nv] = np.eye(nv), -np.eye(nv)
        G, h = np.vstack([G, rows]), np.concatenate([h, band[1], -band[0]])
    lo = np.full(ny, -np.inf)
    hi = np.full(ny, np.inf)
    lo[nv:n], hi[nv:n] = lb[nv:], ub[nv:]
    lo[n:] = 0.0
    y = qpsolvers.solve_qp(P, q, G, h, Aeq, b, lo, hi, solver="daqp")
    assert y is not None
    return y[:n], np.maximum(y[n : n + nv], y[n + nv :])


@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize(("joint", "room", "speed"), [(1, 0.02, 0.628), (2, 0.002, 0.628)])
def test_relaxed_problem_keeps_the_boxes_and_violates_the_joint_bounds_least(
    robot, q_draw, joint, room, speed, side
):
    ctrl, out, _, v = _qp_at_limit(robot, q_draw, joint, side, room, speed)
    assert out.status is ControllerStatus.QP_RELAXED and out.info["relaxed"]
    assert out.flags & ControlFlag.JOINT_LIMIT_SOFT
    H, g, A, b, lb, ub = ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub
    speed_band = ctrl.joint_limit.numeric_speed_bounds
    soft = SoftJointLimitQP(robot.nv, speed_band=speed_band)
    sol = soft.solve(H, g, A, b, lb, ub, v)
    assert sol.success
    x = sol.x
    nv = robot.nv
    np.testing.assert_allclose(A @ x, b, atol=1e-8)  # dynamics exact
    assert np.all(x[nv:] >= lb[nv:] - 1e-9) and np.all(x[nv:] <= ub[nv:] + 1e-9)  # boxes hard
    # the violation is on the side the joint is heading to, and the least the box allows
    viol = np.maximum(lb[:nv] - x[:nv], x[:nv] - ub[:nv])
    assert viol[joint] > 1.0
    if side > 0:
        assert x[joint] > ub[joint]
    else:
        assert x[joint] < lb[joint]
    band = speed_band(v, A[:, :nv]) if soft.speed_held else None
    x_ref, s_ref = _reference(H, g, A, b, lb, ub, nv, VIOLATION_WEIGHT, band)
    np.testing.assert_allclose(x, x_ref, rtol=1e-6, atol=1e-6)
    assert soft.max_slack == pytest.approx(float(s_ref.max()), rel=1e-6)
    # and the controller's output is that solution's torque
    np.testing.assert_allclose(
        out.tau, np.clip(x[nv : 2 * nv], lb[nv : 2 * nv], ub[nv : 2 * nv]), atol=1e-8
    )


def test_relaxed_problem_equals_the_hard_one_when_that_is_feasible(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3, closed_form=False)
    ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.0), Setpoint(p=np.array([-0.05, 0.0])))
    hard = ctrl.solution.copy()
    soft = SoftJointLimitQP(robot.nv)
    sol = soft.solve(ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub)
    assert sol.success and not soft.slack_active
    # a quadratic penalty lets the tasks pull the bounds by (their gradient)/w: ~1e-3 here
    np.testing.assert_allclose(sol.x, hard, rtol=0, atol=1e-2)


@pytest.mark.parametrize("dt", [1e-3, 1e-2])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_hold_brakes_an_overspeeding_arm_at_full_authority(robot, q_draw, dt, sign):
    """3.5 × the speed limit (an invalid state, so the hold runs): every joint is under its
    limit within the documented worst case, the torque stays in its box on every tick."""
    lim = robot.limits
    ctrl = kd.control.HybridForcePositionController(robot, dt=dt)
    ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.0), Setpoint(p=np.array([-0.05, 0.0])))
    q = q_draw.copy()
    v = sign * 3.5 * lim.velocity * np.array([0.0, 1.0, 1.0, 1.0, 0.0, 0.0])
    data = robot.model.createData()
    prev = ctrl.tau_prev.copy()
    t_under = None
    brakes = []
    for k in range(1, round(1.0 / dt)):
        out = ctrl.step(
            RobotState(q.copy(), v.copy(), 0.0, None, k * dt),
            Setpoint(p=np.array([-0.05, 0.0]), t=k * dt),
        )
        tau = out.tau
        assert np.all(np.abs(tau) <= lim.torque + 1e-12)
        assert np.all(np.abs(tau - prev) <= lim.torque_rate * dt * (1 + 1e-9))
        prev = tau.copy()
        brakes.append(out.info["braking"])
        for _ in range(round(dt / 1e-3)):  # the plant at 1 kHz under zero-order hold
            a = pin.aba(robot.model, data, q, v, tau)
            v = v + a * 1e-3
            q = pin.integrate(robot.model, q, v * 1e-3)
        if t_under is None and np.all(np.abs(v) <= lim.velocity):
            t_under = k * dt
    assert brakes[BRAKE_AFTER_TICKS - 1] and not brakes[0]  # a single sample does not brake
    assert t_under is not None
    # worst case of the docstring: Δτ₀/ρ + |v₀|/a_min with a_min from the box at q
    m = pin.crba(robot.model, data, q_draw)
    grav = np.abs(robot.gravity(q_draw))
    a_min = np.min((lim.torque - grav)[1:4] / np.diag(m)[1:4])
    bound = float(np.max(2 * lim.torque / lim.torque_rate) + 3.5 * lim.velocity.max() / a_min)
    assert t_under <= bound
    # the old law (joint damping only) took hundreds of ms from 3-5 ×: ours is far faster
    assert t_under <= 0.1
