"""Issue 15 for the admittance controller: limits that never vanish, the force cap, honest flags,
the fixed ``info`` keys and the pre-contact move from any start.

The closed loop here is kinematic (perfect velocity tracking, q ← q + q̇ dt) on a spring plane
f = k·max(0, −h) with h the Pinocchio tip height above the real plane; the MuJoCo loops are in
``tests/sim/test_admittance_safety_loop.py``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import (
    AdmittanceController,
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    RobotState,
    Setpoint,
    SurfaceFrame,
)
from kdtransfer.control.admittance.flags import CAP_HEADROOM
from kdtransfer.control.admittance.force_sensor import FROZEN_TICKS, IMPLAUSIBLE_TICKS
from kdtransfer.control.admittance.ik import VELOCITY_LIMIT_FRACTION
from kdtransfer.control.admittance.info import INFO_KEYS
from kdtransfer.control.admittance.law import (
    SCHEDULE_FORCE,
    AdmittanceGains,
    scheduled_admittance,
)
from kdtransfer.control.admittance.limits import (
    EFFECTIVE_TIP_MASS_KG,
    JOINT_ACCEL_LIMIT,
    PLANE_ERROR_LIMIT,
    PRE_CONTACT_SPEED,
    PRE_DONE_TILT,
    ROTATION_ACCEL_LIMIT,
    ROTATION_RATE_LIMIT,
    SOFT_SURFACE_STIFFNESS,
    STIFF_SURFACE_STIFFNESS,
    TIP_ACCEL_LIMIT,
    TIP_SPEED_LIMIT,
    bound_velocity,
    impact_speed_limit,
    pen_tilt,
    rotation_step,
)
from kdtransfer.control.shared.tick_monitor import NEGATIVE_FORCE_N as NEGATIVE_FORCE_TOL
from kdtransfer.control.shared.tick_monitor import contact_tolerance as depth_tolerance

DT = 0.01
X0 = -0.04  # first setpoint, m (surface x)


def tilted(deg: float, shift=(0.0, 0.0)) -> SurfaceFrame:
    """The nominal surface turned ``deg`` about world y, its origin moved in its own plane."""
    s = kd.sim.true_surface(0.0, deg)
    return SurfaceFrame(
        origin=s.origin + s.rotation[:, :2] @ np.asarray(shift), rotation=s.rotation
    )


class Loop:
    """Kinematic closed loop; ``sense(f_true, t) -> reading`` models the force sensor."""

    def __init__(self, robot, ctrl, q0, world=None, k=5e3, offset=0.0, sense=None) -> None:
        self.robot, self.ctrl, self.q, self.k = robot, ctrl, np.array(q0, float), k
        self.world = SurfaceFrame() if world is None else world
        self.offset = offset  # m, real plane above the ``world`` frame's plane
        self.sense = sense or (lambda f, h: f)
        self.t = 0.0
        self.outs: list = []
        self.forces: list[float] = []
        self.tips: list[np.ndarray] = []
        self.qs: list[np.ndarray] = []

    def height(self) -> float:
        return float(self.world.to_surface(self.robot.tip_pose(self.q).translation)[2]) - (
            self.offset
        )

    def force(self) -> float:
        return self.k * max(0.0, -self.height())

    def run(self, n: int, setpoint) -> None:
        """``setpoint(k, loop) -> Setpoint`` for n ticks."""
        for _ in range(n):
            f = self.force()
            sp = setpoint(len(self.outs), self)
            sp.t = self.t
            out = self.ctrl.step(
                RobotState(self.q.copy(), np.zeros(6), self.sense(f, self.t), None, self.t), sp
            )
            self.outs.append(out)
            self.qs.append(self.q.copy())
            self.forces.append(f)
            self.tips.append(self.ctrl.surface.to_surface(self.robot.tip_pose(self.q).translation))
            self.q = self.q + out.qdot * DT
            self.t += DT


def noisy(f: float, t: float) -> float:
    """A reading with a deterministic 0.1 mN ripple, as a live sensor never repeats exactly."""
    return f + 1e-4 * math.sin(977.0 * t)


def hold(x=X0, y=0.0, force=5.0, v=(0.0, 0.0), a=(0.0, 0.0)):
    return lambda k, loop: Setpoint(p=np.array([x, y]), v=np.array(v), a=np.array(a), force=force)


def start(robot, surface=None, xy=(X0, 0.0), height=0.015):
    return kd.control.start_posture(robot, surface or SurfaceFrame(), xy=xy, height=height)


def flags_of(outs) -> ControlFlag:
    acc = ControlFlag.NONE
    for o in outs:
        acc |= o.flags
    return acc


def assert_limits(robot, loop) -> None:
    lim = robot.limits
    qdot = np.array([o.qdot for o in loop.outs])
    assert np.all(np.abs(qdot) <= lim.velocity + 1e-12)
    assert np.all(np.abs(np.diff(qdot, axis=0)) <= JOINT_ACCEL_LIMIT * DT + 1e-12)
    assert np.all(loop.q >= lim.position_lower - 1e-9) and np.all(
        loop.q <= lim.position_upper + 1e-9
    )


@pytest.fixture(scope="module")
def nominal(robot):
    """A clean kinematic approach, press and short hold at 5 N (the reference of the flags)."""
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot))
    loop.run(400, hold())
    return loop


# ---------------------------------------------------------------------- limits, both sides
@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_final_clip_keeps_joint_positions_in_range_towards_either_limit(robot, side):
    lim = robot.limits
    ctrl = AdmittanceController(robot, dt=DT)
    q = 0.5 * (lim.position_lower + lim.position_upper)
    near = lim.position_upper - 0.003 if side > 0 else lim.position_lower + 0.003
    q[[1, 2, 4]] = near[[1, 2, 4]]
    ctrl.ik.solve = lambda dt: np.full(6, 50.0 * side)
    for _ in range(40):
        out = ctrl.step(RobotState(q, np.zeros(6), 0.0), Setpoint(p=np.array([X0, 0.0])))
        nxt = q + out.qdot * DT
        assert np.all(nxt <= lim.position_upper + 1e-12) and np.all(
            nxt >= lim.position_lower - 1e-12
        )
        assert np.all(np.abs(out.qdot) <= lim.velocity + 1e-12)
    assert np.all(np.sign(out.qdot[[0, 3, 5]]) == side)  # the free joints run at their limit
    np.testing.assert_allclose(np.abs(out.qdot[[0, 3, 5]]), lim.velocity[[0, 3, 5]])
    bound = lim.position_upper if side > 0 else lim.position_lower
    np.testing.assert_allclose(out.qdot[[1, 2, 4]], (bound - q)[[1, 2, 4]] / DT)  # exactly to it


@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_joint_command_rate_is_limited_both_ways(robot, q_draw, side):
    ctrl = AdmittanceController(robot, dt=DT)
    ctrl.ik.solve = lambda dt: np.full(6, 50.0 * side)
    prev = np.zeros(6)
    for _ in range(5):
        out = ctrl.step(RobotState(q_draw, np.zeros(6), 0.0), Setpoint(p=np.array([-0.05, 0.0])))
        np.testing.assert_allclose(out.qdot - prev, side * JOINT_ACCEL_LIMIT * DT)
        prev = out.qdot


def test_qp_itself_keeps_joint_speeds_under_mink_velocity_limit(robot, q_draw):
    """mink's VelocityLimit (at VELOCITY_LIMIT_FRACTION of v̄) bounds the QP's own q̇, without
    the final clip, for a target 10 cm away in either direction."""
    ctrl = AdmittanceController(robot, dt=DT)
    ik = ctrl.ik
    assert 0.5 <= VELOCITY_LIMIT_FRACTION < 1.0  # headroom under the real limit, not above it
    lim = VELOCITY_LIMIT_FRACTION * robot.limits.velocity
    for d in (np.array([0.1, 0.0, 0.0]), np.array([-0.1, 0.0, 0.05]), np.array([0.0, -0.1, 0.0])):
        pos, xmat = ik.update(q_draw)
        ik.set_orientation(xmat.reshape(3, 3).copy())
        ik.set_posture(q_draw)
        ik.set_position(pos + d)
        qdot = ik.solve(DT)
        assert np.all(np.abs(qdot) <= lim + 1e-6), (d, qdot / lim)
        assert np.all(np.abs(qdot) < robot.limits.velocity)
        assert np.abs(qdot / lim).max() > 0.99  # the limit is what bounds it


def test_commanded_tip_speed_and_acceleration_are_bounded():
    v_prev = np.zeros(3)
    v, lim = bound_velocity(np.array([1.0, 0.0, 0.0]), v_prev, DT)
    assert lim and np.linalg.norm(v) == pytest.approx(TIP_ACCEL_LIMIT * DT)
    v_prev = np.array([0.0, -0.199, 0.0])
    v, lim = bound_velocity(np.array([0.0, -0.5, 0.0]), v_prev, DT)
    assert lim and np.linalg.norm(v) == pytest.approx(TIP_SPEED_LIMIT)
    v, lim = bound_velocity(np.array([0.0, 0.005, 0.0]), np.zeros(3), DT)
    assert not lim and v[1] == 0.005


def test_pen_rotation_is_rate_and_acceleration_limited():
    goal = SurfaceFrame().tool_rotation()
    cur = tilted(30.0).tool_rotation()
    omega, rates = 0.0, []
    for _ in range(400):
        nxt, omega = rotation_step(cur, goal, 10.0, DT, omega)
        moved = math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(cur.T @ nxt) - 1.0))))
        rates.append(moved / DT)
        cur = nxt
    rates = np.array(rates)
    assert rates.max() <= ROTATION_RATE_LIMIT + 1e-9
    assert np.all(np.diff(rates) <= ROTATION_ACCEL_LIMIT * DT + 1e-9)
    assert rates.max() == pytest.approx(ROTATION_RATE_LIMIT)
    assert pen_tilt(cur, SurfaceFrame().normal) < 1e-6


def test_impact_speed_law_and_the_approach_speed_it_limits(robot):
    cap = 15.0
    v = impact_speed_limit(cap)
    soft = v * math.sqrt(EFFECTIVE_TIP_MASS_KG * SOFT_SURFACE_STIFFNESS)
    stiff = v * math.sqrt(EFFECTIVE_TIP_MASS_KG * STIFF_SURFACE_STIFFNESS)
    assert soft <= cap + 1e-9 and stiff <= 2 * cap + 1e-9
    assert max(soft / cap, stiff / (2 * cap)) == pytest.approx(1.0)
    low = AdmittanceController(robot, dt=DT, force_cap=0.5)  # 0.5 N: 1.9 mm/s
    assert low.approach_speed == pytest.approx(impact_speed_limit(0.5))
    assert low.approach_speed < low.gains.approach_speed
    q0 = start(robot)
    out = low.step(RobotState(q0, np.zeros(6), 0.0), Setpoint(p=np.array([X0, 0.0]), force=0.4))
    assert out.info["v_normal"] == pytest.approx(-low.approach_speed)


def test_admittance_is_scheduled_down_above_the_schedule_force():
    g = AdmittanceGains()
    assert scheduled_admittance(g, SCHEDULE_FORCE) == g.admittance
    assert scheduled_admittance(g, 2.0) == g.admittance
    assert scheduled_admittance(g, 16.0) < scheduled_admittance(g, 12.0) < g.admittance


# ---------------------------------------------------------------------- force cap
def test_force_request_above_the_ceiling_is_capped_and_flagged(robot):
    ctrl = AdmittanceController(robot, dt=DT, force_cap=10.0)
    loop = Loop(robot, ctrl, start(robot))
    loop.run(500, hold(force=30.0))
    f_max = (1.0 - CAP_HEADROOM) * 10.0
    assert all(o.flags & ControlFlag.FORCE_CAPPED for o in loop.outs)
    assert not any(o.ok for o in loop.outs)
    assert max(o.info["f_ref"] for o in loop.outs) == pytest.approx(f_max)
    assert max(loop.forces) <= 10.0 + 0.5


def test_request_between_the_ceiling_and_the_cap_is_flagged_too(robot):
    """The reference stops at f_max = (1 − CAP_HEADROOM)·cap: a request above it is not met."""
    ctrl = AdmittanceController(robot, dt=DT, force_cap=10.0)
    f_max = (1.0 - CAP_HEADROOM) * 10.0
    assert ctrl.f_max == pytest.approx(f_max)
    q0 = start(robot)
    for f, flagged in ((9.5, True), (f_max + 0.1, True), (f_max - 0.1, False)):
        out = ctrl.step(RobotState(q0, np.zeros(6), 0.0), Setpoint(p=np.array([X0, 0.0]), force=f))
        assert bool(out.flags & ControlFlag.FORCE_CAPPED) == flagged


def test_force_request_below_the_ceiling_is_not_flagged(nominal):
    assert not any(o.flags & ControlFlag.FORCE_CAPPED for o in nominal.outs)
    assert nominal.forces[-1] == pytest.approx(5.0, abs=0.1)


# ---------------------------------------------------------------------- flags on the nominal loop
def test_nominal_loop_raises_no_flag_and_every_tick_is_ok(robot, nominal):
    assert flags_of(nominal.outs) == ControlFlag.NONE
    assert all(o.ok for o in nominal.outs)
    assert nominal.outs[-1].info["phase"] is ContactPhase.DRAW
    assert {o.info["stage"] for o in nominal.outs} == {"approach", "contact"}  # no re-posing
    assert_limits(robot, nominal)


def test_info_has_the_same_keys_on_every_kind_of_tick(robot, q_draw, nominal):
    ctrl = AdmittanceController(robot, dt=DT)
    sp = Setpoint(p=np.array([-0.05, 0.0]), force=5.0, t=0.0)
    outs = [o for o in nominal.outs]
    outs.append(ctrl.step(RobotState(q_draw, np.zeros(6), math.nan, None, 0.0), sp))  # bad state
    outs.append(
        ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.01), Setpoint(p=np.full(2, np.nan)))
    )
    outs.append(ctrl.step(None, None))
    for k in range(10):  # stale setpoint time
        outs.append(ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.02 + k * DT), sp))
    ctrl.ik.solve = lambda dt: 1 / 0  # internal error → safe output
    outs.append(ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 1.0), sp))
    flipped = AdmittanceController(robot, dt=DT)
    for k in range(5):  # implausible sensor → safe hold
        outs.append(flipped.step(RobotState(q_draw, np.zeros(6), -3.0, None, k * DT), sp))
    statuses = {o.status for o in outs}
    assert {
        ControllerStatus.OK,
        ControllerStatus.INVALID_STATE,
        ControllerStatus.INVALID_SETPOINT,
        ControllerStatus.STALE_SETPOINT,
        ControllerStatus.SAFE_HOLD,
    } <= statuses
    for o in outs:
        assert tuple(o.info) == INFO_KEYS
        assert o.info["flags"] == o.flags


# ---------------------------------------------------------------------- reference infeasible
@pytest.mark.parametrize(
    "v, a, flagged",
    [
        ((0.1, 0.0), (0.0, 0.0), False),
        ((0.3, 0.0), (0.0, 0.0), True),
        ((0.0, 0.15), (0.0, 5.0), True),
        ((0.0, 0.0), (0.5, 0.5), False),
    ],
)
def test_reference_too_fast_or_too_sharp_is_flagged_and_followed_at_the_limit(robot, v, a, flagged):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot))
    x = [X0]

    def moving(k, lp):
        x[0] += v[0] * DT
        return Setpoint(p=np.array([x[0], v[1] * k * DT]), v=np.array(v), a=np.array(a), force=0.0)

    loop.run(60, moving)
    assert all(bool(o.flags & ControlFlag.REFERENCE_INFEASIBLE) == flagged for o in loop.outs)
    speeds = np.array([o.info["tip_speed"] for o in loop.outs])
    assert speeds.max() <= TIP_SPEED_LIMIT + 1e-12
    assert np.all(np.abs(np.diff(speeds)) <= TIP_ACCEL_LIMIT * DT + 1e-9)
    assert_limits(robot, loop)


def test_setpoint_jump_in_contact_is_flagged_and_tracked_smoothly(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot))
    loop.run(300, hold())
    assert ctrl.phase is ContactPhase.DRAW
    n0 = len(loop.outs)
    loop.run(100, hold(x=X0 + 0.05))  # 5 cm jump (e.g. a setpoint in the wrong frame)
    after = loop.outs[n0:]
    assert after[0].flags & ControlFlag.REFERENCE_INFEASIBLE
    assert not any(o.flags & ControlFlag.REFERENCE_INFEASIBLE for o in loop.outs[:n0])
    steps = np.diff(np.array(loop.tips)[n0 - 1 :, 0])
    assert steps.max() <= TIP_SPEED_LIMIT * DT + 1e-6  # no jump: at most the speed limit
    plane = max(math.hypot(*o.info["v_plane"]) for o in after)  # saturated error feedback
    assert plane == pytest.approx(ctrl.gains.k_xy * PLANE_ERROR_LIMIT)
    assert max(loop.forces) <= ctrl.force_cap + 0.5
    assert_limits(robot, loop)


# ---------------------------------------------------------------------- tracking degraded
def test_path_error_held_above_threshold_flags_tracking_degraded(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot))
    loop.run(300, hold())
    assert not flags_of(loop.outs) & ControlFlag.TRACKING_DEGRADED
    ctrl.ik.solve = lambda dt: np.zeros(6)  # the arm stops following the IK
    loop.sense = noisy  # a live sensor (a bit-for-bit constant reading is a frozen one)
    n0 = len(loop.outs)
    loop.run(30, hold(x=X0 + 0.015))
    degraded = [bool(o.flags & ControlFlag.TRACKING_DEGRADED) for o in loop.outs[n0:]]
    # after DEGRADED_TIME (0.1 s), before the saturated error counts as a limit (0.2 s)
    assert not any(degraded[:10]) and all(degraded[11:])


def test_force_error_held_above_threshold_flags_tracking_degraded(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot))
    loop.run(300, hold())
    n0 = len(loop.outs)
    loop.sense = lambda f, t: noisy(f + 2.0 if f > 0.5 else f, t)  # 2 N off in contact
    ctrl.ik.solve = lambda dt: np.zeros(6)
    loop.run(30, hold())
    degraded = [bool(o.flags & ControlFlag.TRACKING_DEGRADED) for o in loop.outs[n0:]]
    assert not any(degraded[:10]) and all(degraded[-10:])


# ---------------------------------------------------------------------- approach timeout
def test_approach_timeout_is_flagged_and_the_pen_backs_up(robot):
    ctrl = AdmittanceController(robot, dt=DT, approach_timeout=0.5)
    loop = Loop(robot, ctrl, start(robot), k=0.0)  # no surface: the contact never comes
    loop.run(45, hold())
    assert not flags_of(loop.outs) & ControlFlag.APPROACH_TIMEOUT
    loop.run(65, hold())
    assert loop.outs[-1].flags & ControlFlag.APPROACH_TIMEOUT
    assert all(o.flags & ControlFlag.APPROACH_TIMEOUT for o in loop.outs[52:])
    assert loop.outs[-1].info["v_normal"] >= 0.0  # back up, not further down
    with pytest.raises(kd.exceptions.ParameterError, match="approach_timeout"):
        AdmittanceController(robot, dt=DT, approach_timeout=0.0)


# ---------------------------------------------------------------------- force sensor
def test_sign_flipped_sensor_is_flagged_and_the_pen_retreats(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot), sense=lambda f, h: -f)
    loop.run(300, hold())
    bad = [i for i, o in enumerate(loop.outs) if o.flags & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE]
    assert bad and all(loop.outs[i].status is ControllerStatus.SAFE_HOLD for i in bad)
    first = bad[0]
    assert all(o.flags & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE for o in loop.outs[first:])
    # found within IMPLAUSIBLE_TICKS (+ 1) ticks of the approach into the 5 kN/m spring
    rise = ctrl.approach_speed * 5e3 * DT
    assert max(loop.forces) <= NEGATIVE_FORCE_TOL + (IMPLAUSIBLE_TICKS + 1) * rise
    assert loop.forces[-1] == 0.0 and loop.height() > 0.01  # retreated


def test_frozen_zero_sensor_is_flagged_below_the_depth_tolerance(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot), k=0.0)  # reads 0 N while the tip goes through
    loop.run(600, hold())
    bad = [i for i, o in enumerate(loop.outs) if o.flags & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE]
    assert bad
    h_flag = loop.tips[bad[0]][2]
    tol = depth_tolerance(X0, 0.0)
    assert -tol - 0.001 <= h_flag <= -tol + 1e-9


@pytest.mark.parametrize("offset, tilt", [(-0.01, 0.0), (0.01, 0.0), (-0.008, 8.0), (0.0, -8.0)])
def test_untold_offsets_and_tilts_do_not_trigger_the_sensor_flag(robot, offset, tilt):
    ctrl = AdmittanceController(robot, dt=DT)
    world = tilted(tilt)
    loop = Loop(robot, ctrl, start(robot), world=world, offset=offset)
    loop.run(500, hold())
    assert not flags_of(loop.outs) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
    assert ctrl.phase is ContactPhase.DRAW


def test_negative_noise_within_tolerance_is_not_implausible(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    rng = np.random.default_rng(0)
    loop = Loop(
        robot,
        ctrl,
        start(robot),
        sense=lambda f, h: f + float(np.clip(rng.normal(0, 0.1), -0.4, 0.4)),
    )
    loop.run(300, hold())
    assert not flags_of(loop.outs) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE


@pytest.mark.parametrize("bias", [1.0, -1.0])
def test_sensor_bias_is_tared_in_free_space(robot, nominal, bias):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot), sense=lambda f, h: f + bias)
    loop.run(400, hold())
    assert loop.outs[-1].info["f_bias"] == pytest.approx(bias)
    assert ctrl.machine.contact_height == pytest.approx(
        nominal.ctrl.machine.contact_height, abs=2e-4
    )
    assert loop.forces[-1] == pytest.approx(5.0, abs=0.1)
    assert flags_of(loop.outs) == ControlFlag.NONE


# ---------------------------------------------------------------------- any start
@pytest.mark.parametrize(
    "told_tilt, shift, height, clean",
    [
        (30.0, (0.0, 0.0), 0.03, True),
        (20.0, (0.0, 0.1), 0.015, True),
        (0.0, (0.1, 0.0), 0.1, True),
        (-20.0, (0.0, 0.0), 0.015, False),  # the wrist passes q5 = π at its speed limits
    ],
)
def test_any_start_moves_to_the_pre_contact_pose_then_approaches(
    robot, told_tilt, shift, height, clean
):
    """Pen up to 30° off the told normal, 10 cm away in the plane or 10 cm above: the pen is
    first re-posed within the limits (no contact detection meanwhile), then the stroke runs."""
    told = tilted(told_tilt, shift)
    ctrl = AdmittanceController(robot, dt=DT, surface=told)
    q0 = start(robot, SurfaceFrame(), xy=(X0, 0.0), height=height)  # perpendicular to the table
    # the wrist sensor sees the arm's inertia while it re-poses: not a contact
    loop = Loop(robot, ctrl, q0, world=told, sense=lambda f, t: f + (0.8 if t < 0.5 else 0.0))
    loop.run(700, hold())
    stages = [o.info["stage"] for o in loop.outs]
    assert stages[0] == "pre_contact"
    n_pre = stages.index("approach")
    assert "pre_contact" not in stages[n_pre:]
    pre = loop.outs[:n_pre]
    assert all(o.info["phase"] is ContactPhase.APPROACH for o in pre)
    assert max(o.info["tip_speed"] for o in pre) <= PRE_CONTACT_SPEED + 1e-9
    assert max(loop.forces[:n_pre]) == 0.0  # the pose is reached in free space
    assert pen_tilt(robot.tip_pose(loop.q).rotation, told.normal) < 2 * PRE_DONE_TILT
    rots = [robot.tip_pose(q).rotation for q in loop.qs[:n_pre]]
    rates = [
        math.acos(min(1.0, 0.5 * (np.trace(a.T @ b) - 1.0))) / DT
        for a, b in itertools.pairwise(rots)
    ]
    assert max(rates) <= 1.2 * ROTATION_RATE_LIMIT  # the pen is turned at the limited rate
    assert ctrl.phase is ContactPhase.DRAW
    assert max(loop.forces) <= ctrl.force_cap + 0.5
    assert_limits(robot, loop)
    if clean:
        assert all(o.ok for o in loop.outs)
    else:  # honest: a limit was active for longer than LIMIT_ACTIVE_TIME
        assert flags_of(loop.outs) == ControlFlag.TRACKING_DEGRADED


def test_setpoint_in_world_coordinates_by_mistake_is_flagged_and_not_jumped_to(robot):
    """(0.45, 0) m is the mat's centre in world coordinates, 49 cm from the first setpoint."""
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot))
    loop.run(30, hold(x=0.45))
    assert all(o.flags & ControlFlag.REFERENCE_INFEASIBLE for o in loop.outs)
    assert not any(o.ok for o in loop.outs)
    assert max(o.info["tip_speed"] for o in loop.outs) <= PRE_CONTACT_SPEED + 1e-9
    assert_limits(robot, loop)


def test_frozen_reading_in_contact_is_flagged_and_the_pen_unloads(robot):
    ctrl = AdmittanceController(robot, dt=DT)
    loop = Loop(robot, ctrl, start(robot), sense=noisy)
    loop.run(300, hold())
    assert ctrl.phase is ContactPhase.DRAW
    n0 = len(loop.outs)
    frozen = loop.forces[-1]
    loop.sense = lambda f, t: frozen  # the bus keeps delivering the last value
    x = [X0]

    def moving(k, lp):  # a stroke at 2 cm/s: the arm moves, the reading does not
        x[0] += 0.02 * DT
        return Setpoint(p=np.array([x[0], 0.0]), v=np.array([0.02, 0.0]), force=5.0)

    loop.run(60, moving)
    flagged = [bool(o.flags & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE) for o in loop.outs[n0:]]
    assert not any(flagged[: FROZEN_TICKS - 1]) and all(flagged[FROZEN_TICKS + 2 :])
    assert not any(o.flags & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE for o in loop.outs[:n0])
    assert loop.forces[-1] == 0.0  # unloaded and lifted open loop


class BlockedLoop(Loop):
    """The pen stops on a rigid surface at height 0 (it cannot go lower) while the sensor
    reads ``reading`` (a frozen or disconnected sensor)."""

    def __init__(self, robot, ctrl, q0, reading: float = 0.0) -> None:
        super().__init__(robot, ctrl, q0, k=0.0, sense=lambda f, h: reading)

    def run(self, n: int, setpoint) -> None:
        for _ in range(n):
            q_before = self.q.copy()
            super().run(1, setpoint)
            if self.height() < 0.0:
                self.q = q_before  # blocked by the surface


def test_a_pen_stopped_by_something_the_sensor_does_not_see_is_implausible(robot):
    """Approaching with 0 N read while the tip no longer descends (stall rule): flagged within
    a stall window of stopping, then the pen retreats."""
    from kdtransfer.control.admittance.force_sensor import STALL_TICKS

    ctrl = AdmittanceController(robot, dt=DT)
    loop = BlockedLoop(robot, ctrl, start(robot, height=0.004))
    loop.run(300, hold())
    bad = [i for i, o in enumerate(loop.outs) if o.flags & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE]
    assert bad
    stopped = next(i for i, t in enumerate(loop.tips) if t[2] < 1e-4)
    assert stopped < bad[0] <= stopped + 2 * STALL_TICKS + 2
    assert loop.height() > 0.005  # retreated


def test_a_descending_pen_is_not_taken_for_a_stall(robot, nominal):
    """The clean approach (the nominal fixture) descends as commanded: no stall flag."""
    assert not flags_of(nominal.outs) & ControlFlag.FORCE_SENSOR_IMPLAUSIBLE
