"""Closed loop against a pure-Pinocchio rigid-contact integrator (no MuJoCo)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import ContactPhase, ControllerStatus, RobotState, Setpoint
from kdtransfer.sim import min_jerk
from kdtransfer.sim.rigid_contact import RigidContactSim

DT = 1e-3


def run_line(robot, q0, force=8.0, length=0.10, duration=2.0, cap=15.0, t_end=4.0, sim=None):
    """Approach, press, draw a min-jerk line along x, release. Returns a log dict."""
    ctrl = kd.control.HybridForcePositionController(robot, dt=DT, force_cap=cap)
    sim = sim or RigidContactSim(robot, q0)
    x0 = -length / 2
    keys = ("t", "phase", "status", "force", "x_ref", "tip", "tau", "f_ref", "qp_force")
    log: dict = {k: [] for k in keys}
    t_draw = 0.0
    for k in range(int(t_end / DT)):
        t = k * DT
        if ctrl.phase is ContactPhase.DRAW:
            t_draw += DT
        s, sd, sdd = min_jerk(t_draw / duration)
        f_des = force if t_draw < duration + 0.3 else 0.0
        sp = Setpoint(
            p=np.array([x0 + length * s, 0.0]),
            v=np.array([length * sd / duration, 0.0]),
            a=np.array([length * sdd / duration**2, 0.0]),
            force=f_des,
            t=t,
        )
        out = ctrl.step(RobotState(sim.q.copy(), sim.v.copy(), sim.force, None, t), sp)
        sim.step(out.tau)
        log["t"].append(t)
        log["phase"].append(out.info["phase"])
        log["status"].append(out.status)
        log["force"].append(sim.force)
        log["x_ref"].append(sp.p[0])
        log["tip"].append(sim.tip())
        log["tau"].append(out.tau)
        log["f_ref"].append(out.info.get("f_ref", 0.0))
        log["qp_force"].append(out.info.get("qp_force", 0.0))
    return {k: np.array(v) if k not in ("phase", "status") else v for k, v in log.items()}


def _assert_torques_within_limits(robot, tau):
    lim = robot.limits
    assert np.all(np.abs(tau) <= lim.torque + 1e-12)
    assert np.all(np.abs(np.diff(tau, axis=0)) <= lim.torque_rate * DT + 1e-9)


def test_reaches_holds_force_and_tracks_a_line(robot, q_draw):
    q0 = kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.008)
    log = run_line(robot, q0, force=8.0, t_end=4.5)  # the landing band adds ≈ 0.4 s
    draw = np.array([p is ContactPhase.DRAW for p in log["phase"]])
    assert draw.sum() > 1500
    assert all(s is ControllerStatus.OK for s in log["status"])
    f = log["force"][draw]
    assert abs(f.mean() - 8.0) < 0.1
    assert np.abs(f - 8.0).max() < 0.5
    err = log["x_ref"][draw] - log["tip"][draw, 0]
    assert np.sqrt(np.mean(err**2)) < 5e-4
    assert np.abs(log["tip"][draw, 1]).max() < 5e-4
    _assert_torques_within_limits(robot, log["tau"])
    # released and lifted at the end
    assert log["phase"][-1] is ContactPhase.LIFT
    assert log["force"][-1] == 0.0


def test_force_beyond_what_torques_allow_saturates_without_exceeding():
    """Drawing at 50 N with a wrist limited to 1 N·m: the friction moment saturates joint 5.
    The torque reaches its limit and never passes it; the QP gives up force (its friction model
    scales with f_n), contact is declared lost and the pen lifts; the cap is never exceeded.

    The QP never asks for more than the cap. The rigid integrator's force may pass it by a
    little: its contact is a hard ``z ≤ 0`` test, so the pen can float off for one tick and
    land again with an impact. Where that tick falls depends on rounding-level differences in
    the torques. The worst we measured was 51.05 N (2.1 % over), when it fell at the cap with
    the closed-form QP; with ProxSuite on every tick it fell at 41.7 N and the peak was 50.05 N.
    """
    weak = kd.robot.kinova_gen2()
    torque = weak.limits.torque.copy()
    torque[4] = 1.0
    weak.limits = dataclasses.replace(weak.limits, torque=torque)
    q0 = kd.control.start_posture(weak, xy=(-0.05, 0.0), height=0.005)
    log = run_line(weak, q0, force=50.0, cap=50.0, duration=1.0, t_end=4.0)
    tau = log["tau"]
    _assert_torques_within_limits(weak, tau)
    assert np.isclose(np.abs(tau[:, 4]).max(), 1.0, rtol=1e-9)  # at the limit, not past it
    assert np.nanmax(log["qp_force"]) <= 50.0 + 1e-9
    assert log["force"].max() <= 50.0 * 1.03
    draw = np.array([p is ContactPhase.DRAW for p in log["phase"]])
    assert log["force"][draw].mean() < 40.0  # the request could not be met
    assert {s.value for s in log["status"]} <= {"ok", "contact_lost"}
    assert log["phase"][-1] is ContactPhase.LIFT


def test_contact_loss_is_detected_and_handled(robot):
    q0 = kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.005)
    ctrl = kd.control.HybridForcePositionController(robot, dt=DT)
    sim = RigidContactSim(robot, q0)
    removed_at = None
    lost_at = None
    depth = []
    for k in range(2500):
        t = k * DT
        if ctrl.phase is ContactPhase.DRAW and removed_at is None and t > 1.0:
            removed_at = t
            sim.h0 = -1.0  # the surface disappears
        sp = Setpoint(p=np.array([-0.05, 0.0]), force=8.0, t=t)
        out = ctrl.step(RobotState(sim.q.copy(), sim.v.copy(), sim.force, None, t), sp)
        sim.step(out.tau)
        if removed_at is not None:
            depth.append(sim.tip()[2])
            if lost_at is None and out.status is ControllerStatus.CONTACT_LOST:
                lost_at = t
    assert removed_at is not None and lost_at is not None
    assert lost_at - removed_at <= 0.05
    assert min(depth) > -0.02  # travelled less than 2 cm past the old surface
    assert depth[-1] > 0.0  # lifted back above it
    assert ctrl.phase is ContactPhase.LIFT


def test_stale_references_hold_then_latch_until_reset(robot, q_draw):
    ctrl = kd.control.HybridForcePositionController(robot, dt=DT)
    state = RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0)
    statuses = []
    for k in range(600):
        state.t = k * DT
        t_sp = min(k, 100) * DT  # the reference stream stops at 0.1 s
        out = ctrl.step(state, Setpoint(p=np.array([-0.05, 0.0]), t=t_sp))
        statuses.append(out.status)
        assert np.all(np.abs(out.tau) <= robot.limits.torque)
    assert statuses[99] is ControllerStatus.OK
    assert ControllerStatus.STALE_SETPOINT in statuses[100:400]
    assert statuses[-1] is ControllerStatus.FAULT_LATCHED
    # fresh references do not clear the latch ...
    out = ctrl.step(state, Setpoint(p=np.array([-0.05, 0.0]), t=10.0))
    assert out.status is ControllerStatus.FAULT_LATCHED
    # ... an explicit reset does
    ctrl.reset()
    out = ctrl.step(state, Setpoint(p=np.array([-0.05, 0.0]), t=10.0))
    assert out.status is ControllerStatus.OK


@pytest.mark.parametrize(
    "bad",
    [
        {"q": np.full(6, np.nan)},
        {"q": np.zeros(5)},
        {"v": np.full(6, np.inf)},
        {"v": np.full(6, 1e6)},
        {"force": np.nan},
        {"q": "not an array"},
    ],
)
def test_bad_state_gives_safe_finite_output(robot, q_draw, bad):
    ctrl = kd.control.HybridForcePositionController(robot, dt=DT)
    good = RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0)
    out0 = ctrl.step(good, Setpoint(p=np.array([-0.05, 0.0]), t=0.0))
    kwargs = {"q": q_draw.copy(), "v": np.zeros(6), "force": 0.0, "t": DT} | bad
    out = ctrl.step(RobotState(**kwargs), Setpoint(p=np.array([-0.05, 0.0]), t=DT))
    assert out.status is ControllerStatus.INVALID_STATE
    assert np.all(np.isfinite(out.tau))
    assert np.all(np.abs(out.tau) <= robot.limits.torque)
    assert np.all(np.abs(out.tau - out0.tau) <= robot.limits.torque_rate * DT + 1e-12)


@pytest.mark.parametrize(
    "bad",
    [
        {"p": np.array([np.nan, 0.0])},
        {"p": np.zeros(3)},
        {"p": np.array([5.0, 0.0])},
        {"force": -1.0},
        {"force": np.inf},
        {"v": np.array([1e6, 0.0])},
    ],
)
def test_bad_setpoint_gives_safe_hold(robot, q_draw, bad):
    ctrl = kd.control.HybridForcePositionController(robot, dt=DT)
    state = RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0)
    kwargs = {"p": np.array([-0.05, 0.0]), "t": 0.0} | bad
    out = ctrl.step(state, Setpoint(**kwargs))
    assert out.status is ControllerStatus.INVALID_SETPOINT
    assert np.all(np.isfinite(out.tau))
    # safe hold = gravity compensation (with zero velocity and no force)
    np.testing.assert_allclose(out.tau, robot.gravity(q_draw), atol=1e-9)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt": 0.0},
        {"dt": 1.0},
        {"force_cap": -1.0},
        {"force_cap": 1e4},
        {"friction_coefficient": 5.0},
        {"friction_compensation": "magic"},
        {"stale_timeout": 1.0, "latch_timeout": 0.5},
    ],
)
def test_bad_construction_raises_with_valid_range(robot, kwargs):
    with pytest.raises(kd.KdTransferError, match=r"\[|must"):
        kd.control.HybridForcePositionController(robot, **kwargs)


@pytest.mark.parametrize("bad", [{"force": math.nan}, {"tangential": np.array([np.inf, 0.0])}])
def test_a_bad_force_reading_holds_with_the_measured_q_and_v(robot, q_draw, bad):
    """Only the force reading is bad: the safe hold still uses the state's q and v (gravity at
    the current q, damping of the current v), not the last valid q without damping."""
    outs = []
    for v5 in (0.0, 0.5):
        ctrl = kd.control.HybridForcePositionController(robot, dt=DT)
        sp = Setpoint(p=np.array([-0.05, 0.0]), t=0.0)
        ctrl.step(RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0), sp)
        v = np.zeros(6)
        v[4] = v5
        q = q_draw.copy()
        q[1] += 0.01  # moved since the last valid tick
        kwargs = {"q": q, "v": v, "force": 0.0, "t": DT} | bad
        out = ctrl.step(RobotState(**kwargs), Setpoint(p=np.array([-0.05, 0.0]), t=DT))
        assert out.status is ControllerStatus.INVALID_STATE
        hold = ctrl.output.safe_hold
        outs.append((out.tau, hold.law(q, v, 0.0), hold.law(q_draw, None, 0.0)))
    (tau_a, law_a, stale_a), (tau_b, law_b, _) = outs
    assert not np.allclose(law_a, stale_a)  # the current q matters for the law...
    assert not np.allclose(tau_a, tau_b)  # ...and so does the current v (damping)
    assert law_b[4] < law_a[4]  # damping opposes the joint-5 velocity
