"""Limits: joint bounds stay feasible in discrete time; torque box; the kernel uses them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import kdtransfer as kd
from kdtransfer.control import RobotState, Setpoint
from kdtransfer.control.hybrid.limits import JointLimit, TorqueLimit


def _reference_joint_bounds(lim: JointLimit, q: np.ndarray, v: np.ndarray):
    """The module docstring's three bounds, written out per joint in plain Python (with the
    slow return, at 0.1 v̄, of a joint already outside its shrunk range)."""
    val = {k: np.asarray(x, float) for k, x in lim.values.items()}
    dt, a = float(val["dt"][0]), float(val["braking"][0])
    lo_out, hi_out = [], []
    for i in range(lim.nv):
        vm, room_hi = val["v_max"][i], val["q_hi"][i] - q[i] - v[i] * dt
        room_lo = q[i] + v[i] * dt - val["q_lo"][i]
        pos_hi, pos_lo = 2 * room_hi / dt**2, -2 * room_lo / dt**2
        if q[i] > val["q_hi"][i]:
            pos_hi = max(pos_hi, (-0.1 * vm - v[i]) / dt)
        if q[i] < val["q_lo"][i]:
            pos_lo = min(pos_lo, (0.1 * vm - v[i]) / dt)
        hi = min((vm - v[i]) / dt, pos_hi)
        hi = min(hi, (np.sqrt(2 * a * room_hi) - v[i]) / dt if room_hi > 0 else -v[i] / dt)
        lo = max((-vm - v[i]) / dt, pos_lo)
        lo = max(lo, (-np.sqrt(2 * a * room_lo) - v[i]) / dt if room_lo > 0 else -v[i] / dt)
        lo_out.append(min(lo, hi))
        hi_out.append(hi)
    return np.array(lo_out), np.array(hi_out)


def test_joint_bounds_equal_the_written_formula(robot):
    lim = JointLimit(robot.limits, 1e-3)
    rng = np.random.default_rng(0)
    for _ in range(300):
        q = rng.uniform(robot.limits.position_lower - 0.1, robot.limits.position_upper + 0.1)
        v = rng.uniform(-1.5, 1.5, size=6) * robot.limits.velocity
        lo, hi = lim.numeric_bounds(q, v)
        ref_lo, ref_hi = _reference_joint_bounds(lim, q, v)
        np.testing.assert_allclose(lo, ref_lo, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(hi, ref_hi, rtol=1e-12, atol=1e-9)
        assert np.all(lo <= hi)


def test_joint_bounds_keep_position_and_speed_inside_the_limits(robot):
    """Integrating the most aggressive allowed acceleration never leaves the limits."""
    dt = 1e-3
    lim = JointLimit(robot.limits, dt)
    q = robot.limits.position_upper - 0.3
    v = np.zeros(6)
    for _ in range(3000):
        _lo, hi = lim.numeric_bounds(q, v)
        v = v + hi * dt  # push towards the upper limits as hard as allowed
        q = q + v * dt
        assert np.all(q <= robot.limits.position_upper + 1e-9)
        assert np.all(np.abs(v) <= robot.limits.velocity + 1e-9)


def test_torque_box_respects_limit_and_rate(robot):
    tl = TorqueLimit(robot.limits, 1e-3)
    prev = robot.limits.torque * 0.99
    lb, ub = tl.box(prev)
    assert np.all(ub <= robot.limits.torque) and np.all(lb <= prev) and np.all(prev <= ub)
    np.testing.assert_allclose(prev - lb, robot.limits.torque_rate * 1e-3)
    out = np.zeros(6)
    assert tl.clip(np.full(6, 1e3), prev, out) and np.all(out <= ub)
    lb, ub = tl.box(None)
    np.testing.assert_allclose(ub, robot.limits.torque)


def test_compiled_qp_box_is_the_limits_box(robot, q_draw):
    """The controller's QP bounds are the joint-limit and torque-limit boxes of this tick."""
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3)
    rng = np.random.default_rng(5)
    nv = robot.nv
    for k in range(20):
        q = q_draw + rng.normal(scale=0.2, size=6)
        v = rng.normal(scale=0.3, size=6)
        tau_prev = None if ctrl.tau_prev is None else ctrl.tau_prev.copy()
        out = ctrl.step(RobotState(q, v, 0.0, None, k * 1e-3), Setpoint(p=np.zeros(2), t=k * 1e-3))
        if not out.info["qp_status"] or out.info["relaxed"]:
            continue
        m = pin.crba(robot.model, robot.data, q)
        lo, hi = ctrl.joint_limit.numeric_bounds(q, v, np.triu(m) + np.triu(m, 1).T)
        np.testing.assert_allclose(ctrl.lb[:nv], lo, rtol=1e-14, atol=1e-12)
        np.testing.assert_allclose(ctrl.ub[:nv], hi, rtol=1e-14, atol=1e-12)
        t_lo, t_hi = ctrl.torque_limit.box(tau_prev)
        np.testing.assert_allclose(ctrl.lb[nv : 2 * nv], t_lo, atol=1e-12)
        np.testing.assert_allclose(ctrl.ub[nv : 2 * nv], t_hi, atol=1e-12)
