"""The rate-aware joint-speed bound (``control/hybrid/limits/speed_bound.py``), its use as a cap
on user q̈ limits, and the relaxed problem that keeps it hard.

Expected values come from the documented law, written out here joint by joint: with
x = (v̄ − v)/dt, y = (v̄ + v)/dt and δ the reversal rate,

    q̈⁺_v = 2x / (1 + √(1 + 2 max(x, 0)/δ)),   q̈⁻_v = −2y / (1 + √(1 + 2 max(y, 0)/δ)),

the root of dt (a + a²/(2δ)) = v̄ − v (the velocity's peak when q̈ = a is taken back by δ a
tick), and δ_i = κ min_j ρ_j dt / |M_ji|.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import kdtransfer as kd
from kdtransfer.control import Limit, RobotState, Setpoint, default_limits
from kdtransfer.control.hybrid.limits import JointLimit
from kdtransfer.control.hybrid.limits.joint_limits import SPEED_MARGIN
from kdtransfer.control.hybrid.limits.speed_bound import REVERSAL_SHARE, inverse_reversal_rate
from kdtransfer.control.hybrid.solvers.soft_limits import SoftJointLimitQP

RATES = (1e-3, 1e-2)


def _id(x):
    return {1e-3: "1kHz", 1e-2: "100Hz"}.get(x, str(x))


def inertia(robot, q) -> np.ndarray:
    m = pin.crba(robot.model, robot.data, np.asarray(q, float))
    return np.triu(m) + np.triu(m, 1).T


def expected_delta(limits, dt: float, M) -> np.ndarray:
    nv = len(limits.velocity)
    return np.array(
        [
            REVERSAL_SHARE
            * min(limits.torque_rate[j] * dt / max(abs(M[j, i]), 1e-12) for j in range(nv))
            for i in range(nv)
        ]
    )


def _speeds(limits, rng, n=40):
    """Velocities inside ±v̄ (both signs, near 0 and near the limit)."""
    vbar = SPEED_MARGIN * limits.velocity
    for frac in (0.0, 0.5, 0.9, 0.999, -0.5, -0.999):
        yield frac * vbar
    for _ in range(n):
        yield rng.uniform(-1.0, 1.0, size=vbar.size) * vbar


# ---------------------------------------------------------------------------- the law
def test_reversal_rate_is_the_column_minimum_of_the_torque_rate_steps(robot, q_draw):
    rng = np.random.default_rng(3)
    Ms, ts = ca.SX.sym("M", 6, 6), ca.SX.sym("t", 6)
    fn = ca.Function("inv_delta", [Ms, ts], [inverse_reversal_rate(Ms, ts)])
    for dt in RATES:
        for q in (q_draw, q_draw + rng.normal(scale=0.3, size=6)):
            M = inertia(robot, q)
            M[0, 5] = M[5, 0] = 0.0  # an uncoupled pair: counts as no bound from it
            got = 1.0 / np.asarray(fn(M, 1.0 / (robot.limits.torque_rate * dt))).ravel()
            np.testing.assert_allclose(got, expected_delta(robot.limits, dt, M), rtol=1e-13)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_speed_band_is_the_root_of_the_peak_condition_on_both_sides(robot, q_draw, dt):
    """At a = q̈⁺_v the velocity's peak v + dt (a + a²/(2δ)) is v̄ exactly, at a = q̈⁻_v the
    trough is −v̄: a flipped sign or a dropped term moves one of them."""
    lim, rng = JointLimit(robot.limits, dt), np.random.default_rng(4)
    vbar = SPEED_MARGIN * robot.limits.velocity
    for q in (q_draw, q_draw + rng.normal(scale=0.3, size=6)):
        M = inertia(robot, q)
        delta = expected_delta(robot.limits, dt, M)
        for v in _speeds(robot.limits, rng):
            lo, hi = lim.numeric_speed_bounds(v, M)
            assert np.all(lo < 0.0) and np.all(hi > 0.0)
            peak = v + dt * (hi + hi**2 / (2.0 * delta))
            trough = v + dt * (lo - lo**2 / (2.0 * delta))
            np.testing.assert_allclose(peak, vbar, rtol=1e-11)
            np.testing.assert_allclose(trough, -vbar, rtol=1e-11)
            # strictly inside the one-tick bound: the rate box takes room
            assert np.all(hi < (vbar - v) / dt) and np.all(lo > (-vbar - v) / dt)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_speed_band_past_the_limit_brakes_in_one_tick(robot, q_draw, dt):
    """Past +v̄ the upper bound is the one-tick (v̄ − v)/dt and the lower one at most that;
    past −v̄ symmetrically (the braking side wins)."""
    lim = JointLimit(robot.limits, dt)
    vbar = SPEED_MARGIN * robot.limits.velocity
    M = inertia(robot, q_draw)
    for over in (1.001, 1.05, 2.0, 3.5):
        lo, hi = lim.numeric_speed_bounds(over * vbar, M)
        np.testing.assert_allclose(hi, (vbar - over * vbar) / dt, rtol=1e-12)
        assert np.all(lo <= hi)
        lo, hi = lim.numeric_speed_bounds(-over * vbar, M)
        np.testing.assert_allclose(lo, (-vbar + over * vbar) / dt, rtol=1e-12)
        assert np.all(hi >= lo)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_without_a_rate_box_the_band_is_the_one_tick_bound_exactly(robot, q_draw, dt):
    lim = JointLimit(robot.limits, dt, rate_aware=False)
    vbar = SPEED_MARGIN * robot.limits.velocity
    M = inertia(robot, q_draw)
    for v in _speeds(robot.limits, np.random.default_rng(5), 10):
        lo, hi = lim.numeric_speed_bounds(v, M)
        np.testing.assert_array_equal(hi, (vbar - v) / dt)
        np.testing.assert_array_equal(lo, -(vbar + v) / dt)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_a_rate_limited_push_keeps_the_band_feasible_and_the_speed_under_the_limit(
    robot, q_draw, dt
):
    """q̈ may change by at most δ a tick (the rate box): pushing as hard as the band allows,
    then reversing as hard as allowed, the band always meets the reachable interval
    [a − δ, a + δ] and |v| ≤ v̄. The one-tick bound (no rate awareness) loses both."""
    vbar = SPEED_MARGIN * robot.limits.velocity
    M = inertia(robot, q_draw)
    delta = expected_delta(robot.limits, dt, M)

    def run(lim: JointLimit) -> tuple[bool, float]:
        v, a = np.zeros(6), np.zeros(6)
        feasible, worst = True, 0.0
        for k in range(round(3.0 / dt)):
            lo, hi = lim.numeric_speed_bounds(v, M)
            reach_lo, reach_hi = a - delta, a + delta
            feasible &= bool(np.all(reach_lo <= hi + 1e-9) and np.all(reach_hi >= lo - 1e-9))
            want = hi if (k * dt) % 1.0 < 0.5 else lo  # the hardest push, then back
            a = np.clip(want, reach_lo, reach_hi)
            v = v + a * dt
            worst = max(worst, float(np.max(np.abs(v) / vbar)))
        return feasible, worst

    feasible, worst = run(JointLimit(robot.limits, dt))
    assert feasible and worst <= 1.0 + 1e-9
    feasible_1, worst_1 = run(JointLimit(robot.limits, dt, rate_aware=False))
    assert not feasible_1 and worst_1 > 1.05  # the case bites


# ---------------------------------------------------------------------------- the kernel
class PinJoint(Limit):
    """A user limit fixing joint ``joint``'s q̈ at ``value`` (rad/s²)."""

    block = "qdd"

    def __init__(self, joint: int, value: float) -> None:
        super().__init__({"a": 1})
        self.joint = joint
        self.set("a", value)

    def bounds(self, s, p):
        lo, hi = ca.SX.zeros(s.nv) - 1e6, ca.SX.zeros(s.nv) + 1e6
        lo[self.joint] = p["a"]
        hi[self.joint] = p["a"]
        return lo, hi


@pytest.mark.parametrize("dt", RATES, ids=_id)
@pytest.mark.parametrize("sign", (1.0, -1.0))
def test_a_user_limit_cannot_push_a_joint_past_its_speed_band(robot, q_draw, dt, sign):
    """Joint 1 moving at 0.9 v̄ (sign ±), a user limit pins its q̈ at 20 rad/s² further out:
    the kernel's box moves that joint to the band's edge; a pin inside the band is kept."""
    vbar = SPEED_MARGIN * robot.limits.velocity
    v = np.zeros(6)
    v[1] = sign * 0.9 * vbar[1]
    M = inertia(robot, q_draw)
    for value, inside in ((sign * 20.0, False), (-sign * 5.0, True)):
        pin_limit = PinJoint(1, value)
        ctrl = kd.control.HybridForcePositionController(
            robot, dt, limits=[*default_limits(robot, dt), pin_limit]
        )
        ctrl.step(RobotState(q_draw, v, 0.0, None, 0.0), Setpoint(p=np.zeros(2)))
        lo_v, hi_v = ctrl.joint_limit.numeric_speed_bounds(v, M)
        edge = hi_v[1] if sign > 0 else lo_v[1]
        assert abs(value) > abs(edge) or inside
        expected = value if inside else edge
        assert ctrl.lb[1] == pytest.approx(expected, rel=1e-12)
        assert ctrl.ub[1] == pytest.approx(expected, rel=1e-12)
        assert np.all(ctrl.lb[:6] >= lo_v - 1e-9) and np.all(ctrl.ub[:6] <= hi_v + 1e-9)


# ---------------------------------------------------------------------------- relaxed problem
@pytest.mark.parametrize(("dt", "joint"), [(1e-3, 3), (1e-2, 1)], ids=["1kHz", "100Hz"])
def test_relaxed_problem_lets_a_conflicting_limit_yield_not_the_speed_band(
    robot, q_draw, dt, joint
):
    """Every joint at 0.95 v̄, a user limit pins one joint's q̈ at its band's edge, which the
    torque-rate box cannot reach: the hard QP fails; the relaxed problem keeps every joint in
    its speed band, where the one-slack relaxation (every bound soft at once) lets another
    joint leave its band by more than 1 rad/s²."""
    ctrl = kd.control.HybridForcePositionController(robot, dt)
    vbar = SPEED_MARGIN * robot.limits.velocity
    v = 0.95 * vbar * np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
    for k in range(2):
        ctrl.step(RobotState(q_draw, v, 0.0, None, k * dt), Setpoint(p=np.zeros(2), t=k * dt))
    H, g, A, b, lb, ub = (
        x.copy() for x in (ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub)
    )
    band = ctrl.joint_limit.numeric_speed_bounds
    lo_v, hi_v = band(v, inertia(robot, q_draw))
    lb[joint] = ub[joint] = hi_v[joint]
    assert not ctrl.backend.solve(H, g, A, b, lb, ub).success
    soft = SoftJointLimitQP(6, speed_band=band)
    sol = soft.solve(H, g, A, b, lb, ub, v)
    assert sol.success and soft.speed_held and soft.slack_active
    assert sol.status == "relaxed: soft joint limits"
    qdd = sol.x[:6]
    assert np.all(qdd <= hi_v + 1e-7) and np.all(qdd >= lo_v - 1e-7)
    np.testing.assert_allclose(A @ sol.x, b, atol=1e-8)
    assert np.all(sol.x[6:] >= lb[6:] - 1e-9) and np.all(sol.x[6:] <= ub[6:] + 1e-9)
    one = SoftJointLimitQP(6).solve(H, g, A, b, lb, ub)
    assert one.success
    assert float(np.max(np.maximum(one.x[:6] - hi_v, lo_v - one.x[:6]))) > 1.0


def test_relaxed_problem_falls_back_to_every_bound_soft_when_the_band_cannot_hold(robot, q_draw):
    """A band the torque box cannot meet (the whole band shifted far out of reach): the
    speed-hard problem is infeasible, the one-slack relaxation answers."""
    ctrl = kd.control.HybridForcePositionController(robot, 1e-3)
    for k in range(2):
        ctrl.step(
            RobotState(q_draw, np.zeros(6), 0.0, None, k * 1e-3),
            Setpoint(p=np.zeros(2), t=k * 1e-3),
        )
    H, g, A, b, lb, ub = ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub
    far = np.full(6, 5e3)
    soft = SoftJointLimitQP(6, speed_band=lambda v, M: (far, far + 1.0))
    sol = soft.solve(H, g, A, b, lb.copy(), ub.copy(), np.zeros(6))
    assert sol.success and not soft.speed_held
    assert sol.status == "relaxed: soft joint limits, the speed band too"
    assert math.isfinite(soft.max_slack)
