"""Every limit pinned down on both sides and at both control rates (1 kHz and 100 Hz).

Expected values are computed here from the documented formulas and ``robot.limits`` (plus the
documented constants: position margin, braking acceleration, the input-check bounds), never
from the values a limit object stores, and checked three ways: the limit's own NumPy/CasADi
evaluation, the compiled tick kernel's QP box (``ctrl.lb``/``ctrl.ub``), and the controller's
output on the tick.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import kdtransfer as kd
from kdtransfer.control import RobotState, Setpoint
from kdtransfer.control.hybrid.kernel.graph import TICK_OUTPUT
from kdtransfer.control.hybrid.limits import ForceLimit, JointLimit, TorqueLimit
from kdtransfer.control.hybrid.limits.joint_limits import (
    BRAKING_ACCELERATION_RAD_S2,
    POSITION_MARGIN_RAD,
    RETURN_SPEED_FRACTION,
    SPEED_MARGIN,
)
from kdtransfer.control.hybrid.limits.speed_bound import REVERSAL_SHARE
from kdtransfer.control.shared.input_checks import (
    MAX_FORCE_REQUEST,
    MAX_SETPOINT_ACCELERATION,
    MAX_SETPOINT_SPEED,
    MAX_TARGET_DISTANCE,
    InputChecker,
)
from kdtransfer.interface.messages import ContactPhase, ControllerStatus

RATES = (1e-3, 1e-2)  # 1 kHz and the Gen2's 100 Hz
SIDES = (-1, +1)  # towards the lower / the upper joint limits
_SETPOINT_OK = TICK_OUTPUT.index("setpoint_ok")


@pytest.fixture(scope="module")
def controllers(robot):
    """One controller per rate (the kernel is compiled once and cached)."""
    return {dt: kd.control.HybridForcePositionController(robot, dt=dt) for dt in RATES}


def _id(x):
    return {1e-3: "1kHz", 1e-2: "100Hz", -1: "lower", 1: "upper"}.get(x, str(x))


# ---------------------------------------------------------------------------- helpers
def expected_speed_bounds(limits, dt: float, v, M=None) -> tuple[np.ndarray, np.ndarray]:
    """The documented speed bound, joint by joint: x = (v̄ − v)/dt, y = (v̄ + v)/dt and, with
    the inertia M, δ_i = κ min_j ρ_j dt / |M_ji|,

        q̈ ≤ 2x / (1 + √(1 + 2 max(x, 0)/δ)),   q̈ ≥ −2y / (1 + √(1 + 2 max(y, 0)/δ)),

    past +v̄ (x < 0) the lower bound at most the upper one, past −v̄ (y < 0) the upper at least
    the lower one (the braking side wins);

    without M (δ = ∞) the one-tick bound (±v̄ − v)/dt."""
    lo, hi = [], []
    for i in range(len(limits.velocity)):
        vbar, vi = float(SPEED_MARGIN * limits.velocity[i]), float(v[i])
        x, y = (vbar - vi) / dt, (vbar + vi) / dt
        if M is None:
            hi.append(x)
            lo.append(-y)
            continue
        delta = REVERSAL_SHARE * min(
            float(limits.torque_rate[j]) * dt / max(abs(float(M[j][i])), 1e-12)
            for j in range(len(limits.velocity))
        )
        up = 2.0 * x / (1.0 + math.sqrt(1.0 + 2.0 * max(x, 0.0) / delta))
        down = -2.0 * y / (1.0 + math.sqrt(1.0 + 2.0 * max(y, 0.0) / delta))
        hi.append(max(up, down) if y < 0.0 else up)  # past ∓v̄ the braking side wins
        lo.append(min(down, up) if x < 0.0 else down)
    return np.array(lo), np.array(hi)


def inertia(robot, q) -> np.ndarray:
    """The joint-space inertia at q (symmetric), kg·m²."""
    m = pin.crba(robot.model, robot.data, np.asarray(q, float))
    return np.triu(m) + np.triu(m, 1).T


def expected_joint_bounds(limits, dt: float, q, v, M=None) -> tuple[np.ndarray, np.ndarray]:
    """The joint-limit module's documented bounds, from ``robot.limits``, joint by joint:
    with q⁻ + margin ≤ q ≤ q⁺ − margin, q₁ = q + v dt, ā the braking acceleration and
    [q̈⁻_v, q̈⁺_v] the speed bound (:func:`expected_speed_bounds`, rate-aware with M),

        q̈ ≤ min(q̈⁺_v, 2 (q⁺ − m − q₁)/dt², (√(2 ā max(q⁺ − m − q₁, 0)) − v)/dt)
        q̈ ≥ max(q̈⁻_v, 2 (q⁻ + m − q₁)/dt², (−√(2 ā max(q₁ − q⁻ − m, 0)) − v)/dt)

    where a position q already beyond q± ∓ m asks for a return at v_ret = 0.1 v̄ instead of
    the whole distance in one tick (the position term becomes max(2 (q⁺ − m − q₁)/dt²,
    (−v_ret − v)/dt), and symmetrically), and the lower bound never above the upper one (the
    upper one wins)."""
    lo, hi = [], []
    speed_lo, speed_hi = expected_speed_bounds(limits, dt, v, M)
    for i in range(len(limits.velocity)):
        top = float(limits.position_upper[i]) - POSITION_MARGIN_RAD
        bottom = float(limits.position_lower[i]) + POSITION_MARGIN_RAD
        vbar, qi, vi = float(SPEED_MARGIN * limits.velocity[i]), float(q[i]), float(v[i])
        q1 = qi + vi * dt
        v_ret = RETURN_SPEED_FRACTION * vbar
        pos_up = 2.0 * (top - q1) / dt**2
        pos_down = 2.0 * (bottom - q1) / dt**2
        if qi > top:
            pos_up = max(pos_up, (-v_ret - vi) / dt)
        if qi < bottom:
            pos_down = min(pos_down, (v_ret - vi) / dt)
        up = min(
            float(speed_hi[i]),
            pos_up,
            (math.sqrt(2.0 * BRAKING_ACCELERATION_RAD_S2 * max(top - q1, 0.0)) - vi) / dt,
        )
        down = max(
            float(speed_lo[i]),
            pos_down,
            (-math.sqrt(2.0 * BRAKING_ACCELERATION_RAD_S2 * max(q1 - bottom, 0.0)) - vi) / dt,
        )
        hi.append(up)
        lo.append(min(down, up))
    return np.array(lo), np.array(hi)


def limit_side(limits, side: int) -> np.ndarray:
    """q⁺ − margin (side +1) or q⁻ + margin (side −1), from the robot's table."""
    if side > 0:
        return limits.position_upper - POSITION_MARGIN_RAD
    return limits.position_lower + POSITION_MARGIN_RAD


def kernel_tick(ctrl, q, v, setpoint=None, force: float = 0.0):
    """Evaluate the controller's compiled tick kernel once at (q, v) without stepping the
    controller: (lb, ub, tick output) copies of what it wrote into the QP buffers."""
    q, v = np.array(q, dtype=float), np.array(v, dtype=float)
    sp = Setpoint(p=np.zeros(2)) if setpoint is None else setpoint
    loaded = ctrl.kernel.load(RobotState(q, v, float(force), None, 0.0), sp)
    assert isinstance(loaded, tuple), loaded
    pin.computeAllTerms(ctrl.robot.model, ctrl.robot.data, q, v)
    ctrl.kernel.eval_tick()
    return ctrl.lb.copy(), ctrl.ub.copy(), ctrl.kernel.tick_out.copy()


def states_near(limits, side: int):
    """States near one side's limit, every joint at once: inside (10 µrad to 0.3 rad from
    q± ∓ margin), on it and past it, at rest, moving towards it (0.1 to 1.2 × v̄) and away."""
    edge = limit_side(limits, side)
    for gap in (0.3, 0.05, 0.01, 1e-3, 1e-5, 0.0, -1e-4, -5e-3):
        for speed in (0.0, 0.1, 0.5, 1.0, 1.2, -0.5):
            yield edge - side * gap, side * speed * limits.velocity


# ---------------------------------------------------------------------------- joint bounds
@pytest.mark.parametrize("side", SIDES, ids=_id)
@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_joint_bounds_near_each_limit_match_the_documented_formula(robot, dt, side):
    lim = JointLimit(robot.limits, dt)
    for q, v in states_near(robot.limits, side):
        lo, hi = lim.numeric_bounds(q, v)
        ref_lo, ref_hi = expected_joint_bounds(robot.limits, dt, q, v)
        np.testing.assert_allclose(lo, ref_lo, rtol=1e-12, atol=1e-9, err_msg=f"q={q} v={v}")
        np.testing.assert_allclose(hi, ref_hi, rtol=1e-12, atol=1e-9, err_msg=f"q={q} v={v}")


@pytest.mark.parametrize("side", SIDES, ids=_id)
@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_compiled_joint_bounds_near_each_limit_match_the_documented_formula(
    robot, controllers, dt, side
):
    """The q̈ part of the kernel's QP box, as the tick writes it."""
    ctrl, nv = controllers[dt], robot.nv
    for q, v in states_near(robot.limits, side):
        lb, ub, _ = kernel_tick(ctrl, q, v)
        ref_lo, ref_hi = expected_joint_bounds(robot.limits, dt, q, v, inertia(robot, q))
        np.testing.assert_allclose(lb[:nv], ref_lo, rtol=1e-12, atol=1e-9, err_msg=f"q={q}")
        np.testing.assert_allclose(ub[:nv], ref_hi, rtol=1e-12, atol=1e-9, err_msg=f"q={q}")


@pytest.mark.parametrize("side", SIDES, ids=_id)
@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_joint_bounds_at_rest_on_the_margin_forbid_moving_outwards(robot, dt, side):
    """At rest exactly on q± ∓ margin no acceleration outwards is allowed, and the full
    speed-limit step inwards is (the other limit is far)."""
    lim, vbar = JointLimit(robot.limits, dt), SPEED_MARGIN * robot.limits.velocity
    lo, hi = lim.numeric_bounds(limit_side(robot.limits, side), np.zeros(6))
    outward, inward = (hi, -lo) if side > 0 else (-lo, hi)
    np.testing.assert_allclose(outward, 0.0, atol=1e-9)
    np.testing.assert_allclose(inward, vbar / dt, rtol=1e-12)


@pytest.mark.parametrize("side", SIDES, ids=_id)
@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_joint_bounds_beyond_the_margin_ask_for_a_slow_return(robot, dt, side):
    """A joint at rest halfway into the margin (a start on its stop) must come back at
    v_ret = 0.1 v̄ within one tick, no faster, and may not move further out; the others keep
    their full speed step."""
    lim, vbar = JointLimit(robot.limits, dt), SPEED_MARGIN * robot.limits.velocity
    q = limit_side(robot.limits, side) + side * 0.5 * POSITION_MARGIN_RAD
    lo, hi = lim.numeric_bounds(q, np.zeros(6))
    exp_lo, exp_hi = expected_joint_bounds(robot.limits, dt, q, np.zeros(6))
    np.testing.assert_allclose(lo, exp_lo, rtol=1e-12)
    np.testing.assert_allclose(hi, exp_hi, rtol=1e-12)
    back = RETURN_SPEED_FRACTION * vbar / dt
    if side > 0:
        np.testing.assert_allclose(hi, -back, rtol=1e-12)  # at least v_ret back, no more
        np.testing.assert_allclose(lo, -vbar / dt, rtol=1e-12)
    else:
        np.testing.assert_allclose(lo, back, rtol=1e-12)
        np.testing.assert_allclose(hi, vbar / dt, rtol=1e-12)


@pytest.mark.parametrize("sign", SIDES, ids=_id)
@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_joint_speed_bound_on_each_side_mid_range(robot, dt, sign):
    """Far from the position limits: at v = ±v̄ no further acceleration that way; at v = 0
    the step to ±v̄ in one tick."""
    lim, vbar = JointLimit(robot.limits, dt), SPEED_MARGIN * robot.limits.velocity
    mid = 0.5 * (robot.limits.position_lower + robot.limits.position_upper)
    lo, hi = lim.numeric_bounds(mid, sign * vbar)
    if sign > 0:
        np.testing.assert_allclose(hi, 0.0, atol=1e-9)
        np.testing.assert_allclose(lo, -2.0 * vbar / dt, rtol=1e-12)
    else:
        np.testing.assert_allclose(lo, 0.0, atol=1e-9)
        np.testing.assert_allclose(hi, 2.0 * vbar / dt, rtol=1e-12)
    lo, hi = lim.numeric_bounds(mid, np.zeros(6))
    np.testing.assert_allclose(hi, vbar / dt, rtol=1e-12)
    np.testing.assert_allclose(lo, -vbar / dt, rtol=1e-12)


def _integrate(q, v, a, dt, scheme):
    if scheme == "exact":  # constant q̈ over the tick: what the bounds are written for
        return q + v * dt + 0.5 * a * dt * dt, v + a * dt
    v = v + a * dt  # semi-implicit Euler (MuJoCo's default integrator)
    return q + v * dt, v


@pytest.mark.parametrize("scheme", ["exact", "semi_implicit"])
@pytest.mark.parametrize("side", SIDES, ids=_id)
@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_closed_loop_within_compiled_bounds_never_crosses_a_limit(
    robot, controllers, dt, side, scheme
):
    """From 0.3 rad inside, at full speed towards one side's limits, 2 s of the hardest
    allowed push that way, then of random accelerations inside the compiled bounds: with the
    exact constant-q̈ discretisation q never crosses q± ∓ margin; with semi-implicit Euler it
    stays inside q± (the margin absorbs the discretisation difference); |v| ≤ v̄ always."""
    ctrl, nv, lim = controllers[dt], robot.nv, robot.limits
    edge = limit_side(lim, side)
    hard = lim.position_upper if side > 0 else lim.position_lower
    bound = edge if scheme == "exact" else hard
    q, v = edge - side * 0.3, side * lim.velocity.copy()
    rng = np.random.default_rng(1)
    n = round(2.0 / dt)
    closest = np.inf  # the smallest, over ticks, of the largest distance of a joint to q± ∓ m
    for k in range(2 * n):
        lb, ub, _ = kernel_tick(ctrl, q, v)
        lo, hi = lb[:nv], ub[:nv]
        if k < n:
            a = hi if side > 0 else lo
        else:
            a = rng.uniform(lo, hi)
        q, v = _integrate(q, v, a, dt, scheme)
        past = side * (q - bound)
        assert np.all(past <= 1e-12), f"tick {k}: {past.max():.3g} rad past the limit"
        assert np.all(np.abs(v) <= lim.velocity * (1 + 1e-12)), f"tick {k}: v={v}"
        closest = min(closest, float(np.max(side * (edge - q))))
    # the push really reached the limit: the test is not passing by staying away (semi-implicit
    # Euler at 100 Hz creeps the last 0.3 mrad; the exact scheme reaches it to 1 µrad)
    assert closest <= (1e-6 if scheme == "exact" else 1e-3)


@pytest.mark.parametrize("side", SIDES, ids=_id)
@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_controller_step_writes_the_joint_bounds_near_each_limit(
    robot, controllers, q_draw, dt, side
):
    """After ``step`` from a state near one side's limits, heading there at 0.3 v̄ (two ticks
    from a reset: without and with the torque-rate box), the QP's q̈ box is the documented
    one on the ticks whose QP kept its bounds — all of them today."""
    ctrl, nv, lim = controllers[dt], robot.nv, robot.limits
    edge = limit_side(lim, side)
    gaps = (0.2, 0.1, 0.05, 0.02, 0.01, 5e-3)
    checked = 0
    for gap in gaps:
        ctrl.reset()
        q = q_draw.copy()
        q[[1, 2, 4]] = edge[[1, 2, 4]] - side * gap  # the joints with finite travel
        v = side * 0.3 * lim.velocity
        for k in range(2):
            t = k * dt
            out = ctrl.step(RobotState(q, v, 0.0, None, t), Setpoint(p=np.zeros(2), t=t))
            if out.status is not ControllerStatus.OK or out.info.get("relaxed"):
                continue
            ref_lo, ref_hi = expected_joint_bounds(lim, dt, q, v, inertia(robot, q))
            np.testing.assert_allclose(ctrl.lb[:nv], ref_lo, rtol=1e-12, atol=1e-9)
            np.testing.assert_allclose(ctrl.ub[:nv], ref_hi, rtol=1e-12, atol=1e-9)
            checked += 1
    assert checked >= 2 * len(gaps) - 2, checked


# ---------------------------------------------------------------------------- force box
def test_force_box_expressions_free_space_and_contact():
    cap_sym, contact_sym = ca.SX.sym("cap"), ca.SX.sym("c")
    lo, hi = ForceLimit.expressions({"cap": cap_sym}, contact_sym > 0.5)
    fn = ca.Function("force_box", [cap_sym, contact_sym], [lo, hi])
    for cap in (0.1, 12.0, 50.0):
        free = [float(x) for x in fn(cap, 0.0)]
        contact = [float(x) for x in fn(cap, 1.0)]
        assert free == [0.0, 0.0]
        assert contact == [0.0, cap]


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_compiled_force_box_is_zero_in_free_space_and_the_cap_in_contact(robot, q_draw, dt):
    """In APPROACH and LIFT the QP's f_n is boxed to [0, 0] and solved as 0; once contact is
    found (RAMP_UP) the box is [0, cap] and the solution inside it (to 1e-9 N: ProxSuite's
    tolerance when the box is active)."""
    cap = 12.0
    ctrl = kd.control.HybridForcePositionController(robot, dt=dt, force_cap=cap)
    i_f = ctrl.layout.force
    rng = np.random.default_rng(3)
    # free space, moving: approach (a force is wanted, none measured) and lift (none wanted)
    for f_des, phase in ((5.0, ContactPhase.APPROACH), (0.0, ContactPhase.LIFT)):
        ctrl.reset()
        for k in range(10):
            q = q_draw + rng.normal(scale=0.02, size=6)
            v = rng.normal(scale=0.2, size=6) * robot.limits.velocity
            out = ctrl.step(
                RobotState(q, v, 0.0, None, k * dt), Setpoint(p=np.zeros(2), force=f_des)
            )
            assert ctrl.phase is phase
            assert out.status is ControllerStatus.OK, out.info
            assert ctrl.lb[i_f] == 0.0 and ctrl.ub[i_f] == 0.0
            # the solver's tolerance, far below any force the sensor could measure
            assert abs(ctrl.solution[i_f]) <= 1e-9
            assert abs(out.info["qp_force"]) <= 1e-9
    # contact: 3 N measured against 8 N wanted, held for the debounce
    ctrl.reset()
    for k in range(12):
        out = ctrl.step(
            RobotState(q_draw.copy(), np.zeros(6), 3.0, None, k * dt),
            Setpoint(p=np.zeros(2), force=8.0),
        )
    assert ctrl.phase in (ContactPhase.RAMP_UP, ContactPhase.DRAW)
    assert out.status is ControllerStatus.OK, out.info
    assert ctrl.lb[i_f] == 0.0 and ctrl.ub[i_f] == cap
    assert 0.0 <= ctrl.solution[i_f] <= cap


# ---------------------------------------------------------------------------- torque box
def _torque_cases(limits, dt):
    """(τ_prev, expected lower, expected upper): near +τ̄, near −τ̄, at 0."""
    tau_max, step = limits.torque, limits.torque_rate * dt
    near_top = tau_max - 0.5 * step
    near_bottom = -tau_max + 0.5 * step
    return [
        (near_top, near_top - step, tau_max.copy()),
        (near_bottom, -tau_max.copy(), near_bottom + step),
        (np.zeros(6), -step, step),
    ]


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_torque_box_and_clip_on_both_sides(robot, dt):
    tl = TorqueLimit(robot.limits, dt)
    tau_max = robot.limits.torque
    lo, hi = tl.box(None)
    np.testing.assert_array_equal(lo, -tau_max)
    np.testing.assert_array_equal(hi, tau_max)
    out = np.zeros(6)
    for prev, e_lo, e_hi in _torque_cases(robot.limits, dt):
        lo, hi = tl.box(prev)
        np.testing.assert_allclose(lo, e_lo, rtol=0, atol=1e-12)
        np.testing.assert_allclose(hi, e_hi, rtol=0, atol=1e-12)
        assert tl.clip(np.full(6, 1e3), prev, out)
        np.testing.assert_allclose(out, e_hi, rtol=0, atol=1e-12)
        assert tl.clip(np.full(6, -1e3), prev, out)
        np.testing.assert_allclose(out, e_lo, rtol=0, atol=1e-12)
        inside = 0.5 * (e_lo + e_hi)
        assert not tl.clip(inside, prev, out)
        np.testing.assert_array_equal(out, inside)
    # no previous command: only ±τ̄ on both sides
    assert tl.clip(np.full(6, 1e3), None, out)
    np.testing.assert_array_equal(out, tau_max)
    assert tl.clip(np.full(6, -1e3), None, out)
    np.testing.assert_array_equal(out, -tau_max)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_torque_box_expressions_on_both_sides(robot, dt):
    tl = TorqueLimit(robot.limits, dt)
    syms = {k: ca.SX.sym(k, int(np.size(val))) for k, val in tl.values.items()}
    lo, hi = TorqueLimit.expressions(syms)
    names = ("tau_max", "step_max", "tau_prev", "rate_on")
    fn = ca.Function("torque_box", [syms[k] for k in names], [lo, hi])
    step = robot.limits.torque_rate * dt
    for prev, e_lo, e_hi in _torque_cases(robot.limits, dt):
        for rate_on in (1.0, 0.0):
            lo_v, hi_v = (
                np.asarray(x).ravel() for x in fn(robot.limits.torque, step, prev, rate_on)
            )
            if rate_on:
                np.testing.assert_allclose(lo_v, e_lo, rtol=0, atol=1e-12)
                np.testing.assert_allclose(hi_v, e_hi, rtol=0, atol=1e-12)
            else:
                np.testing.assert_array_equal(lo_v, -robot.limits.torque)
                np.testing.assert_array_equal(hi_v, robot.limits.torque)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_compiled_torque_box_on_both_sides(robot, controllers, q_draw, dt):
    """The τ part of the kernel's box: ρ dt from robot.limits at this rate (a step computed
    for another rate fails at the other one)."""
    ctrl, nv = controllers[dt], robot.nv
    ctrl.reset()
    for prev, e_lo, e_hi in _torque_cases(robot.limits, dt):
        ctrl.torque_limit.set_previous(prev)
        lb, ub, _ = kernel_tick(ctrl, q_draw, np.zeros(6))
        np.testing.assert_allclose(lb[nv : 2 * nv], e_lo, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ub[nv : 2 * nv], e_hi, rtol=0, atol=1e-12)
    ctrl.reset()  # no previous command
    lb, ub, _ = kernel_tick(ctrl, q_draw, np.zeros(6))
    np.testing.assert_array_equal(lb[nv : 2 * nv], -robot.limits.torque)
    np.testing.assert_array_equal(ub[nv : 2 * nv], robot.limits.torque)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_step_output_respects_torque_and_rate_limits_on_every_tick(robot, q_draw, dt):
    """A short random sequence — wild states held for a few ticks (so the torque ramps at
    its rate limit), setpoint jumps, bad force readings (safe hold): on every tick
    |τ| ≤ τ̄ and |Δτ| ≤ ρ dt, and ±τ̄ and ±ρ dt are each reached on some tick."""
    lim = robot.limits
    ctrl = kd.control.HybridForcePositionController(robot, dt=dt)
    rng = np.random.default_rng(11)
    step = lim.torque_rate * dt
    prev = None
    up = down = top = bottom = 0  # ticks x joints on each rate limit and each torque limit
    tick = 0
    for _block in range(16):
        q = q_draw + rng.normal(scale=0.4, size=6)
        v = np.clip(rng.normal(scale=1.2, size=6), -2.5, 2.5) * lim.velocity
        sp = Setpoint(p=rng.uniform(-0.1, 0.1, size=2), force=float(rng.uniform(0.0, 10.0)))
        bad = rng.random() < 0.3
        for _ in range(25):
            force = float("nan") if bad else float(rng.uniform(0.0, 6.0))
            out = ctrl.step(RobotState(q, v, force, None, tick * dt), sp)
            tick += 1
            tau = out.tau
            assert np.all(np.abs(tau) <= lim.torque), f"tick {tick}: {tau}"
            top += int(np.sum(tau >= lim.torque * (1 - 1e-9)))
            bottom += int(np.sum(tau <= -lim.torque * (1 - 1e-9)))
            if prev is not None:
                d = tau - prev
                assert np.all(np.abs(d) <= step * (1 + 1e-12)), f"tick {tick}: Δτ={d}"
                up += int(np.sum(d >= step * (1 - 1e-9)))
                down += int(np.sum(d <= -step * (1 - 1e-9)))
            prev = tau.copy()
    # both limits of both boxes were reached: the checks above did bite
    assert up > 0 and down > 0 and top > 0 and bottom > 0, (up, down, top, bottom)


# ---------------------------------------------------------------------------- setpoint checks
def _edge_cases(bound: float):
    """(vector, accepted?) on each axis and sign: on the bound, just inside, just outside,
    and along the diagonal just inside and just outside."""
    for axis in (0, 1):
        for sign in (-1.0, 1.0):
            for scale, ok in ((1.0, True), (1.0 - 1e-9, True), (1.0 + 1e-9, False)):
                x = np.zeros(2)
                x[axis] = sign * bound * scale
                yield x, ok
    for sx in (-1.0, 1.0):
        for sy in (-1.0, 1.0):
            for scale, ok in ((1.0 - 1e-9, True), (1.0 + 1e-9, False)):
                yield np.array([sx, sy]) * (bound * scale / math.sqrt(2.0)), ok


def _setpoints():
    """(name, setpoint, accepted?) for the target distance, speed, acceleration and force."""
    for x, ok in _edge_cases(MAX_TARGET_DISTANCE):
        yield "p", Setpoint(p=x), ok
    for x, ok in _edge_cases(MAX_SETPOINT_SPEED):
        yield "v", Setpoint(p=np.zeros(2), v=x), ok
    for x, ok in _edge_cases(MAX_SETPOINT_ACCELERATION):
        yield "a", Setpoint(p=np.zeros(2), a=x), ok
    for f, ok in (
        (0.0, True),
        (-1e-9, False),
        (MAX_FORCE_REQUEST, True),
        (MAX_FORCE_REQUEST * (1 - 1e-9), True),
        (MAX_FORCE_REQUEST * (1 + 1e-9), False),
    ):
        yield "force", Setpoint(p=np.zeros(2), force=f), ok


def test_setpoint_checks_at_their_bounds_python(robot):
    checker = InputChecker(robot.limits)
    for name, sp, ok in _setpoints():
        res = checker.setpoint(sp)
        assert isinstance(res, tuple) is ok, (name, sp, res)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_setpoint_checks_at_their_bounds_compiled(robot, controllers, q_draw, dt):
    """The kernel's setpoint check (the fast path of plain float arrays)."""
    ctrl = controllers[dt]
    ctrl.reset()
    for name, sp, ok in _setpoints():
        _, _, tick = kernel_tick(ctrl, q_draw, np.zeros(6), setpoint=sp)
        assert bool(tick[_SETPOINT_OK] == 1.0) is ok, (name, sp)


@pytest.mark.parametrize("dt", RATES, ids=_id)
def test_step_rejects_exactly_the_setpoints_outside_the_bounds(robot, controllers, q_draw, dt):
    """Through ``step``, with plain arrays (kernel check) and with lists (Python check)."""
    ctrl = controllers[dt]
    for name, sp, ok in _setpoints():
        for as_list in (False, True):
            ctrl.reset()
            if as_list:
                sp = Setpoint(p=list(sp.p), v=list(sp.v), a=list(sp.a), force=sp.force)
            out = ctrl.step(RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0), sp)
            rejected = out.status is ControllerStatus.INVALID_SETPOINT
            assert rejected is not ok, (name, sp, out.status, out.info.get("reason"))
