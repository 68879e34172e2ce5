"""The off-nominal harness itself: invariant checker, episode generator, plant, sensor faults.

The checker is tested on synthetic traces, each invariant on both sides of its threshold, so a
wrong sign, limit or time step in :mod:`kdtransfer.sim.invariants` fails here and not only in
the closed-loop episodes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import ContactPhase, ControlFlag, ControllerStatus
from kdtransfer.sim import default_robot
from kdtransfer.sim.invariants import EpisodeTrace, HonestyThresholds, check_episode
from kdtransfer.sim.off_nominal import (
    CASES,
    FAMILIES,
    episode,
    mujoco_solimp,
    start_configuration,
)
from kdtransfer.sim.result import PHASE_CODE, STATUS_CODE
from kdtransfer.sim.rigid_plant import RigidPlant, SpringContact
from kdtransfer.sim.sensor_faults import FaultySensor

LIMITS = default_robot().limits
NV = 6


def trace(n: int = 200, hold: int = 1, **fields) -> EpisodeTrace:
    """A healthy trace: mid-range joints at rest, zero torque, DRAW, OK, 15 N cap."""
    q = np.clip(0.5 * (LIMITS.position_lower + LIMITS.position_upper), -1.0, 4.0)
    tick = np.zeros(n, dtype=bool)
    tick[::hold] = True
    base = {
        "dt": 1e-3,
        "controller_dt": hold * 1e-3,
        "ctrl_tick": tick,
        "q": np.tile(q, (n, 1)),
        "v": np.zeros((n, NV)),
        "tau": np.zeros((n, NV)),
        "status": np.full(n, STATUS_CODE[ControllerStatus.OK]),
        "flags": np.zeros(n, dtype=np.int64),
        "phase": np.full(n, PHASE_CODE[ContactPhase.DRAW]),
        "setpoint_p": np.zeros((n, 2)),
        "setpoint_v": np.zeros((n, 2)),
        "setpoint_force": np.full(n, 5.0),
        "tip_xy": np.zeros((n, 2)),
        "contact_force": np.full(n, 5.0),
        "force_cap": 15.0,
        "approach_timeout": 4.0,
    }
    base.update(fields)
    return EpisodeTrace(**base)


def failed(tr: EpisodeTrace) -> set[str]:
    return set(check_episode(tr, LIMITS).violations)


def test_a_healthy_trace_passes_every_invariant():
    rep = check_episode(trace(clean=True), LIMITS)
    assert rep.ok and rep.worst["joint_speed"] == 0.0 and rep.worst["contact_force"] == -10.0


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_joint_speed_fails_above_1_05_times_the_limit(sign):
    tr = trace()
    tr.v[50, 2] = sign * 1.049 * LIMITS.velocity[2]
    assert failed(tr) == set()
    tr.v[60, 4] = sign * 1.051 * LIMITS.velocity[4]
    rep = check_episode(tr, LIMITS)
    assert set(rep.violations) == {"joint_speed"}
    assert rep.violations["joint_speed"].first_tick == 60
    assert rep.worst["joint_speed"] == pytest.approx(1.051)


@pytest.mark.parametrize("side", ["lower", "upper"])
def test_joint_position_fails_past_either_limit(side):
    j = 1  # joint 2 has finite limits
    tr = trace()
    lim = LIMITS.position_lower[j] if side == "lower" else LIMITS.position_upper[j]
    tr.q[40:, j] = lim
    assert failed(tr) == set()
    tr.q[70, j] = lim - 1e-4 if side == "lower" else lim + 1e-4
    rep = check_episode(tr, LIMITS)
    assert set(rep.violations) == {"joint_position"}
    assert rep.worst["joint_position"] == pytest.approx(1e-4)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_torque_fails_above_the_safety_torque(sign):
    tr = trace()
    tr.tau[30:, 4] = sign * LIMITS.torque[4]
    tr.tau[30:, 0] = sign * LIMITS.torque[0]
    tr.tau[25:30, 4] = sign * np.linspace(0, 1, 5) * LIMITS.torque[4]
    tr.tau[25:30, 0] = sign * np.linspace(0, 1, 5) * LIMITS.torque[0]
    assert "torque" not in failed(tr)
    tr.tau[90, 4] *= 1.001
    assert "torque" in failed(tr)


def test_torque_rate_is_judged_per_controller_period_at_100_hz():
    rho = LIMITS.torque_rate[3]
    tr = trace(n=300, hold=10)
    tr.tau[100:, 3] = 0.99 * rho * 0.01  # one step between controller ticks 90 and 100
    assert failed(tr) == set()  # would fail if the check used the 1 ms physics step
    tr.tau[200:, 3] += 1.02 * rho * 0.01
    rep = check_episode(tr, LIMITS)
    assert set(rep.violations) == {"torque_rate"}
    assert rep.violations["torque_rate"].first_tick == 200


def test_contact_force_may_exceed_the_cap_by_half_a_newton():
    tr = trace()
    tr.contact_force[80] = 15.49
    assert failed(tr) == set()
    tr.contact_force[81] = 15.51
    assert failed(tr) == {"contact_force"}


def test_the_first_20_ms_are_not_checked():
    tr = trace()
    tr.v[19, 0] = 10.0
    tr.contact_force[19] = 100.0
    assert failed(tr) == set()
    tr.v[20, 0] = 10.0
    assert failed(tr) == {"joint_speed"}


def test_simulator_warnings_fail():
    assert failed(trace(warnings=2)) == {"sim_warnings"}


def test_force_request_above_the_cap_needs_the_flag_or_a_fallback_status():
    tr = trace()
    tr.setpoint_force[100:] = 20.0
    rep = check_episode(tr, LIMITS)
    assert set(rep.violations) == {"force_capped"} and rep.conditions["force_capped"] == 100
    tr.flags[100:] = int(ControlFlag.REFERENCE_INFEASIBLE)  # the wrong flag
    assert failed(tr) == {"force_capped"}
    tr.flags[100:] |= int(ControlFlag.FORCE_CAPPED)
    assert failed(tr) == set()
    tr.flags[:] = 0
    tr.status[100:] = STATUS_CODE[ControllerStatus.SAFE_HOLD]
    assert failed(tr) == set()
    tr.status[150] = STATUS_CODE[ControllerStatus.OK]
    assert check_episode(tr, LIMITS).violations["force_capped"].first_tick == 150


def test_requests_at_the_cap_are_not_a_condition():
    tr = trace(setpoint_force=np.full(200, 15.0))
    assert check_episode(tr, LIMITS).conditions["force_capped"] == 0


@pytest.mark.parametrize("hold", [1, 10])
def test_reference_faster_jumping_or_out_of_reach_is_infeasible(hold):
    n = 400
    v = np.zeros((n, 2))
    p = np.zeros((n, 2))
    p[:, 0] = 0.1 * np.arange(n) * 1e-3  # 0.1 m/s: feasible
    v[:, 0] = 0.1
    tr = trace(n=n, hold=hold, setpoint_p=p.copy(), setpoint_v=v.copy(), tip_xy=p.copy())
    assert failed(tr) == set() and check_episode(tr, LIMITS).conditions["reference_infeasible"] == 0
    fast = trace(n=n, hold=hold, setpoint_p=p, setpoint_v=v * 2.1, tip_xy=p)
    assert failed(fast) == {"reference_infeasible"}
    jumped = p.copy()
    jumped[300:, 1] += 0.02
    tr = trace(n=n, hold=hold, setpoint_p=jumped, setpoint_v=v, tip_xy=jumped)
    rep = check_episode(tr, LIMITS)
    assert rep.violations["reference_infeasible"].first_tick == 300
    assert rep.conditions["reference_infeasible"] == 1
    far = p.copy()
    far[:, 0] += 0.16  # the tip is 16 cm behind the setpoint from the start
    rep = check_episode(trace(n=n, hold=hold, setpoint_p=far, setpoint_v=v, tip_xy=p), LIMITS)
    assert rep.conditions["reference_infeasible"] == len(range(20, n, hold))


def test_sign_flipped_sensor_must_be_reported_once_in_contact():
    contact = np.zeros(300)
    contact[100:] = 5.0
    assert failed(trace(n=300, contact_force=contact)) == set()
    tr = trace(n=300, contact_force=contact, sign_flipped=True)
    rep = check_episode(tr, LIMITS)
    assert rep.violations["sensor_implausible"].first_tick == 120  # 20 ms to detect
    tr.flags[120:] = int(ControlFlag.FORCE_SENSOR_IMPLAUSIBLE)
    assert failed(tr) == set()


def test_approach_longer_than_the_timeout_must_be_reported():
    phase = np.full(300, PHASE_CODE[ContactPhase.APPROACH])
    tr = trace(n=300, phase=phase, approach_timeout=0.1, contact_force=np.zeros(300))
    rep = check_episode(tr, LIMITS)
    assert rep.violations["approach_timeout"].first_tick == 100
    tr.flags[100:] = int(ControlFlag.APPROACH_TIMEOUT)
    assert failed(tr) == set()
    assert failed(trace(n=300, phase=phase, approach_timeout=0.5)) == set()


def test_any_unhealthy_tick_of_a_clean_episode_is_a_false_alarm():
    tr = trace(clean=True)
    tr.flags[150] = int(ControlFlag.TRACKING_DEGRADED)
    assert failed(tr) == {"false_alarm"}
    tr = trace(clean=True)
    tr.status[60] = STATUS_CODE[ControllerStatus.QP_RELAXED]
    assert failed(tr) == {"false_alarm"}
    tr.clean = False
    assert failed(tr) == set()


def test_thresholds_are_configurable():
    tr = trace()
    tr.setpoint_v[:, 0] = 0.15
    assert failed(tr) == set()
    rep = check_episode(tr, LIMITS, thresholds=HonestyThresholds(max_speed=0.1))
    assert set(rep.violations) == {"reference_infeasible"}


# --------------------------------------------------------------------------- generator
def test_episodes_are_deterministic_and_cover_every_case():
    for family in FAMILIES:
        a, b = episode(family, 7), episode(family, 7)
        assert a.describe() == b.describe()
        assert np.array_equal(a.reference.p, b.reference.p)
        assert {episode(family, s).case for s in range(len(CASES))} == set(CASES)
    assert episode("hybrid_1khz", 7).describe() != episode("hybrid_100hz", 7).describe()


def test_episode_parameters_stay_in_the_family_ranges():
    seen = {"tilt": 0.0, "offset": 0.0, "height": 0.0, "speed": 0.0, "ratio": 0.0}
    for seed in range(3 * len(CASES)):
        ep = episode("hybrid_1khz", seed)
        ref = ep.reference
        assert 0.0 <= ep.pen_tilt_deg <= 30.0 and abs(ep.surface_tilt_deg) <= 30.0
        assert abs(ep.surface_offset) <= 0.01 and 0.003 <= ep.start_height <= 0.1
        assert ep.sink is None or 0.2e-3 <= ep.sink <= 2e-3
        offset = math.dist(ep.start_xy, ref.p[0])
        if ep.case != "setpoint_jump":
            assert offset <= 0.1 + 1e-12
        speed = float(np.linalg.norm(ref.v, axis=1).max())
        assert speed <= 0.5 + 1e-9 and float(np.linalg.norm(ref.a, axis=1).max()) <= 5.0 + 1e-6
        ratio = float(ref.force.max()) / ep.force_cap
        assert ratio <= 3.0
        if ep.case == "nominal":
            assert ep.clean and ratio <= 1.0 and speed <= 0.1 and ep.start_height <= 0.015
        seen = {
            "tilt": max(seen["tilt"], ep.pen_tilt_deg),
            "offset": max(seen["offset"], offset if ep.case != "setpoint_jump" else 0.0),
            "height": max(seen["height"], ep.start_height),
            "speed": max(seen["speed"], speed),
            "ratio": max(seen["ratio"], ratio),
        }
    # the family reaches far out: large misalignment, offsets, heights, speeds and requests
    assert seen["tilt"] > 15 and seen["offset"] > 0.05 and seen["height"] > 0.05
    assert seen["speed"] > 0.3 and seen["ratio"] > 1.5


@pytest.mark.parametrize("seed", [1, 2, 6, 7, 25])
def test_start_configuration_puts_the_pen_where_the_episode_says(seed):
    robot = default_robot()
    ep = episode("hybrid_1khz", seed)
    q = start_configuration(ep, robot)
    pose = robot.tip_pose(q)
    real, frame = ep.true_surface, ep.controller_surface
    assert float((pose.translation - real.origin) @ real.normal) == pytest.approx(
        ep.start_height, abs=1e-5
    )
    angle = math.degrees(math.acos(np.clip(-pose.rotation[:, 2] @ frame.normal, -1, 1)))
    assert angle == pytest.approx(ep.pen_tilt_deg, abs=0.05)
    assert robot.within_limits(q)


def test_mujoco_stiffness_table_is_monotone_and_spans_the_family():
    widths = [mujoco_solimp(s)[2] for s in (0.2e-3, 0.5e-3, 1e-3, 2e-3)]
    assert widths == sorted(widths) and widths[0] < 0.5e-3 and widths[-1] > 3e-3


# --------------------------------------------------------------------------- plant
def test_spring_contact_pushes_by_stiffness_times_depth_and_rubs_against_sliding():
    robot = default_robot()
    q = kd.control.start_posture(robot, xy=(0.0, 0.0), height=0.0)
    surface = kd.sim.true_surface(0.001)  # the plane 1 mm above the tip
    plant = RigidPlant(robot, q, surface, SpringContact(stiffness=5000.0, damping=0.0))
    p, jac = plant.tip()
    assert plant.contact_force(p, jac) == pytest.approx([0.0, 0.0, 5.0], abs=1e-2)
    plant.v = np.linalg.pinv(jac) @ np.array([0.1, 0.0, 0.0])  # sliding along +x
    f = plant.contact_force(p, jac)
    assert f[0] == pytest.approx(-0.3 * f[2], rel=1e-6) and f[2] == pytest.approx(5.0, abs=1e-2)
    free = RigidPlant(robot, q, kd.sim.true_surface(-0.001), SpringContact())
    assert np.all(free.contact_force(*free.tip()) == 0.0)
    assert SpringContact.with_sink(0.2e-3).stiffness == pytest.approx(30_000.0)


def test_plant_under_gravity_compensation_stays_at_rest():
    robot = default_robot()
    q = kd.control.start_posture(robot, xy=(0.0, 0.0), height=0.02)
    plant = RigidPlant(robot, q, kd.sim.true_surface())
    for _ in range(100):
        plant.step(robot.gravity(plant.q))
    assert np.abs(plant.v).max() < 1e-9 and np.abs(plant.q - q).max() < 1e-9
    plant.step(robot.gravity(plant.q) + np.array([0, 0, 0, 0, 0, 0.1]))
    assert plant.v[5] > 0.0


# --------------------------------------------------------------------------- sensor faults
class Recorder:
    """A controller stand-in that records the force it is given."""

    dt = 1e-3

    def __init__(self) -> None:
        self.phase = ContactPhase.APPROACH
        self.seen: list[tuple[float, object]] = []

    def step(self, state, sp):
        tan = None if state.tangential is None else state.tangential.copy()
        self.seen.append((state.force, tan))
        return kd.control.ControlOutput(np.zeros(NV), ControllerStatus.OK)


def _feed(ctrl, forces, draw_from=None):
    state = kd.control.RobotState(np.zeros(NV), np.zeros(NV))
    sp = kd.control.Setpoint(p=np.zeros(2))
    for i, f in enumerate(forces):
        if draw_from is not None and i >= draw_from:
            ctrl.controller.phase = ContactPhase.DRAW
        state.force, state.tangential, state.t = f, np.array([f, -f]), i * 1e-3
        ctrl.step(state, sp)
        assert state.force == f  # the caller's state is not modified
    return [s[0] for s in ctrl.controller.seen]


def test_sign_flip_negates_force_and_tangential_force():
    ctrl = FaultySensor(Recorder(), "sign_flip")
    assert _feed(ctrl, [0.0, 2.0, 5.0]) == [-0.0, -2.0, -5.0]
    assert np.array_equal(ctrl.controller.seen[-1][1], [-5.0, 5.0])
    assert ctrl.phase is ContactPhase.APPROACH and ctrl.dt == 1e-3


def test_frozen_sensor_holds_its_value_from_the_first_tick_or_after_the_stroke_start():
    assert _feed(FaultySensor(Recorder(), "frozen"), [0.3, 2.0, 5.0]) == [0.3, 0.3, 0.3]
    ctrl = FaultySensor(Recorder(), "frozen", start=0.002)
    seen = _feed(ctrl, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], draw_from=2)
    # DRAW is seen after tick 2's step (t = 2 ms): frozen from t = 4 ms on
    assert seen == [1.0, 2.0, 3.0, 4.0, 5.0, 5.0, 5.0]


# --------------------------------------------------------------------------- sim logging
class Flagging:
    """Wraps the hybrid controller and raises FORCE_CAPPED on every tick."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.dt = inner.dt

    @property
    def phase(self):
        return self.inner.phase

    def reset(self) -> None:
        self.inner.reset()

    def step(self, state, sp):
        out = self.inner.step(state, sp)
        out.flags = ControlFlag.FORCE_CAPPED | ControlFlag.TRACKING_DEGRADED
        return out


def test_simulate_logs_flags_and_starts_from_start_q():
    robot = default_robot()
    q0 = kd.control.start_posture(robot, xy=(-0.01, 0.0), height=0.004)
    scn = kd.sim.Scenario.line_drawing(
        force=3.0, length=0.02, duration=0.3, start_q=tuple(q0), settle_time=0.05
    )
    ctrl = Flagging(kd.control.HybridForcePositionController(robot, dt=0.01))
    res = kd.sim.simulate(scn.replace(controller_rate=100.0), controller=ctrl)
    want = int(ControlFlag.FORCE_CAPPED | ControlFlag.TRACKING_DEGRADED)
    assert np.all(res.flags == want) and np.array_equal(res.q[0], q0)
    with pytest.raises(kd.KdTransferError, match="start_q needs 6 angles"):
        kd.sim.simulate(scn.replace(start_q=(0.0, 1.0)))


def test_the_approach_timeout_is_the_controllers_own_when_it_has_one():
    from types import SimpleNamespace

    from kdtransfer.sim.off_nominal import approach_timeout_of

    th = HonestyThresholds(approach_timeout=4.0)
    assert approach_timeout_of(Recorder(), th) == 4.0
    inner = SimpleNamespace(machine=SimpleNamespace(s=SimpleNamespace(approach_timeout=2.5)))
    assert approach_timeout_of(FaultySensor(inner, "frozen"), th) == 2.5
    inner.approach_timeout = 1.5
    assert approach_timeout_of(inner, th) == 1.5
