"""AdmittanceController: kinematic closed loop, faults, fuzzing, limits and construction."""

from __future__ import annotations

import math

import mink
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import kdtransfer as kd
from kdtransfer.control import (
    AdmittanceController,
    ContactPhase,
    ControllerStatus,
    RobotState,
    Setpoint,
)
from kdtransfer.control.admittance.law import AdmittanceGains, dead_band, normal_velocity
from kdtransfer.sim import min_jerk

DT = 0.01  # the Gen2's 100 Hz velocity interface
K_SPRING = 5e3  # N/m, stiffness of the kinematic contact model
LINE = 0.12  # m
DURATION = 3.0  # s


class KinematicContact:
    """Perfect velocity tracking, q ← q + q̇ dt, on a spring surface: f = k·max(0, −h) with h
    the Pinocchio tip height above ``surface`` (independent of the controller's mink model)."""

    def __init__(self, robot, q0, k: float = K_SPRING) -> None:
        self.robot, self.q, self.k = robot, np.array(q0, dtype=float), k
        self.surface = kd.control.SurfaceFrame()

    def tip(self) -> np.ndarray:
        return self.surface.to_surface(self.robot.tip_pose(self.q).translation)

    @property
    def force(self) -> float:
        return self.k * max(0.0, -float(self.tip()[2]))

    def step(self, qdot: np.ndarray) -> None:
        self.q = self.q + qdot * DT


def run_line(robot, force, t_end=7.0, remove_at=None, ctrl=None):
    """Approach from 1 cm, press, draw a 12 cm min-jerk line along x (the reference clock runs
    from DRAW, as in the simulator), release and lift. ``remove_at``: s after the stroke starts
    at which the surface disappears."""
    x0 = -LINE / 2
    q0 = kd.control.start_posture(robot, xy=(x0, 0.0), height=0.01)
    ctrl = ctrl or AdmittanceController(robot, dt=DT)
    sim = KinematicContact(robot, q0)
    log = {k: [] for k in ("t", "phase", "status", "force", "f_des", "p_ref", "tip", "q", "qdot")}
    s_draw = None
    for k in range(round(t_end / DT)):
        t = k * DT
        if s_draw is None and ctrl.phase is ContactPhase.DRAW:
            s_draw = t
        s = 0.0 if s_draw is None else t - s_draw
        if remove_at is not None and s_draw is not None and s >= remove_at:
            sim.k = 0.0
        pos, vel, acc = min_jerk(s / DURATION)
        sp = Setpoint(
            p=np.array([x0 + LINE * pos, 0.0]),
            v=np.array([LINE * vel / DURATION, 0.0]),
            a=np.array([LINE * acc / DURATION**2, 0.0]),
            force=force if s <= DURATION else 0.0,
            t=t,
        )
        f = sim.force
        out = ctrl.step(RobotState(sim.q.copy(), np.zeros(6), f, None, t), sp)
        for key, val in (
            ("t", t),
            ("phase", ctrl.phase),
            ("status", out.status),
            ("force", f),
            ("f_des", sp.force),
            ("p_ref", sp.p),
            ("tip", sim.tip()),
            ("q", sim.q.copy()),
            ("qdot", out.qdot),
        ):
            log[key].append(val)
        sim.step(out.qdot)
    arrays = {k: np.array(v) for k, v in log.items() if k not in ("phase", "status")}
    return log | arrays | {"s_draw": s_draw}


def assert_within_limits(robot, q, qdot) -> None:
    lim = robot.limits
    assert np.all(np.isfinite(qdot))
    assert np.all(np.abs(qdot) <= lim.velocity + 1e-12)
    assert np.all(q >= lim.position_lower - 1e-12) and np.all(q <= lim.position_upper + 1e-12)


# ---------------------------------------------------------------------- closed loop
@pytest.mark.parametrize("force", [8.0, 2.0])
def test_kinematic_loop_reaches_and_holds_force_while_tracking_a_line(robot, force):
    log = run_line(robot, force)
    phases = [p for i, p in enumerate(log["phase"]) if i == 0 or p is not log["phase"][i - 1]]
    assert phases == [
        ContactPhase.APPROACH,
        ContactPhase.RAMP_UP,
        ContactPhase.DRAW,
        ContactPhase.RAMP_DOWN,
        ContactPhase.LIFT,
    ]
    assert all(s is ControllerStatus.OK for s in log["status"])
    assert_within_limits(robot, log["q"], log["qdot"])
    t = log["t"]
    drawing = (t >= log["s_draw"]) & (t <= log["s_draw"] + DURATION)
    err = log["force"][drawing] - force
    assert np.sqrt(np.mean(err**2)) <= 0.02 * force
    held = drawing & (t >= log["s_draw"] + 0.3)
    assert np.abs(log["force"][held] - force).max() <= 0.05 * force
    path = np.linalg.norm(log["tip"][drawing, :2] - log["p_ref"][drawing], axis=1)
    assert np.sqrt(np.mean(path**2)) <= 2e-4 and path.max() <= 5e-4
    assert log["tip"][drawing, 0].max() - log["tip"][drawing, 0].min() >= LINE - 1e-3
    assert log["force"][-1] == 0.0 and log["tip"][-1, 2] >= 0.01


def test_pen_stays_perpendicular_while_drawing(robot):
    log = run_line(robot, 8.0, t_end=3.0)
    ctrl_surface = kd.control.SurfaceFrame()
    worst = 0.0
    for q in log["q"]:
        axis = robot.tip_pose(q).rotation[:, 2]
        worst = max(worst, math.degrees(math.acos(min(1.0, -axis @ ctrl_surface.normal))))
    assert worst <= 0.5


def test_contact_loss_is_reported_and_the_pen_lifts(robot):
    log = run_line(robot, 8.0, t_end=4.0, remove_at=1.0)
    t = log["t"]
    removed = log["s_draw"] + 1.0
    lost = [
        ti for ti, s in zip(t, log["status"], strict=True) if s is ControllerStatus.CONTACT_LOST
    ]
    assert lost and removed <= lost[0] <= removed + 0.05
    after = t >= removed
    assert log["tip"][after, 2].min() >= -0.02  # less than 2 cm past the old surface
    assert log["tip"][-1, 2] > 0.0  # back above it
    assert log["phase"][-1] is ContactPhase.LIFT
    assert_within_limits(robot, log["q"], log["qdot"])


def test_stale_references_hold_then_latch_until_reset(robot, q_draw):
    ctrl = AdmittanceController(robot, dt=DT)
    state = RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0)
    statuses = []
    for k in range(60):
        state.t = k * DT
        out = ctrl.step(state, Setpoint(p=np.array([-0.05, 0.0]), t=min(k, 10) * DT))
        statuses.append(out.status)
        assert_within_limits(robot, q_draw, out.qdot)
    assert statuses[10] is ControllerStatus.OK
    assert ControllerStatus.STALE_SETPOINT in statuses[11:30]
    assert statuses[-1] is ControllerStatus.FAULT_LATCHED
    assert np.all(out.qdot == 0.0)  # not pressing: the safe output is no motion
    out = ctrl.step(state, Setpoint(p=np.array([-0.05, 0.0]), t=10.0))
    assert out.status is ControllerStatus.FAULT_LATCHED
    ctrl.reset()
    out = ctrl.step(state, Setpoint(p=np.array([-0.05, 0.0]), t=10.0))
    assert out.status is ControllerStatus.OK


# ---------------------------------------------------------------------- safe output
def pressing_controller(robot):
    """A controller drawing at 8 N in the kinematic loop, and the loop's last state."""
    x0 = -0.05
    q0 = kd.control.start_posture(robot, xy=(x0, 0.0), height=0.002)
    ctrl = AdmittanceController(robot, dt=DT)
    sim = KinematicContact(robot, q0)
    for k in range(200):
        sp = Setpoint(p=np.array([x0, 0.0]), force=8.0, t=k * DT)
        sim.step(ctrl.step(RobotState(sim.q.copy(), np.zeros(6), sim.force, None, k * DT), sp).qdot)
    assert ctrl.phase is ContactPhase.DRAW and abs(sim.force - 8.0) < 0.2
    return ctrl, sim, 200


@pytest.mark.parametrize("fault", ["nan_setpoint", "ik_failure", "nan_force"])
def test_safe_output_ramps_the_force_down_without_sliding(robot, fault):
    ctrl, sim, k0 = pressing_controller(robot)
    if fault == "ik_failure":

        def fail(dt):
            raise mink.NoSolutionFound("daqp")

        ctrl.ik.solve = fail
    forces = []
    for k in range(k0, k0 + 60):
        f = math.nan if fault == "nan_force" else sim.force
        p = np.array([math.nan, 0.0]) if fault == "nan_setpoint" else np.array([-0.05, 0.0])
        tip0 = sim.tip()
        out = ctrl.step(
            RobotState(sim.q.copy(), np.zeros(6), f, None, k * DT), Setpoint(p, force=8.0, t=k * DT)
        )
        assert out.status is not ControllerStatus.OK
        assert np.all(out.tau == 0.0)
        assert_within_limits(robot, sim.q, out.qdot)
        sim.step(out.qdot)
        moved = sim.tip() - tip0
        assert moved[2] >= -1e-9  # never pushes further in
        assert np.hypot(moved[0], moved[1]) <= 1e-5  # no sliding
        forces.append(sim.force)
    rate = ctrl.machine.s.force_rate
    # unloaded (8 N at 20 N/s takes 0.4 s) down to the "no contact" level of the phases
    assert forces[-1] <= ctrl.machine.s.loss_threshold + 0.05
    assert forces[0] >= 8.0 - 3 * rate * DT  # ramped, not dropped at once
    assert ctrl.safe.f_hold == 0.0


def test_output_is_clipped_last_to_velocity_and_joint_limits(robot):
    """Whatever the IK returns, q̇ stays within the speed limits and q + q̇·dt within range."""
    lim = robot.limits
    ctrl = AdmittanceController(robot, dt=DT)
    q = lim.position_upper - np.array([0.004, 0.004, 0.004, 0.001, 0.002, 0.003])
    q[0] = 0.0
    ctrl.ik.solve = lambda dt: np.full(6, 50.0)
    for _ in range(40):  # the joint command's rate limit reaches the bounds in 0.21 s at most
        out = ctrl.step(RobotState(q, np.zeros(6), 0.0), Setpoint(p=np.zeros(2)))
    assert out.info["clipped"]
    assert np.all(np.abs(out.qdot) <= lim.velocity + 1e-12)
    assert np.all(q + out.qdot * DT <= lim.position_upper + 1e-12)
    assert out.qdot[0] == lim.velocity[0]  # far from its limit: only the speed bound acts


def test_daqp_and_proxqp_give_the_same_velocities(robot, q_draw):
    """A dual active-set solver (daqp) against the augmented-Lagrangian ProxQP
    at tight tolerances (at its defaults it is off by up to 0.65 rad/s on these ticks)."""
    a = AdmittanceController(robot, dt=DT, solver="daqp")
    tight = {"eps_abs": 1e-10, "eps_rel": 0.0}
    b = AdmittanceController(robot, dt=DT, solver="proxqp", solver_options=tight)
    rng = np.random.default_rng(1)
    for k in range(30):
        q = q_draw + rng.normal(scale=0.05, size=6)
        sp = Setpoint(
            p=rng.uniform(-0.05, 0.05, 2), v=rng.normal(scale=0.03, size=2), force=4.0, t=k * DT
        )
        state = RobotState(q, np.zeros(6), float(rng.uniform(0, 8)), None, k * DT)
        oa, ob = a.step(state, sp), b.step(state, sp)
        assert oa.status is ob.status
        np.testing.assert_allclose(oa.qdot, ob.qdot, atol=1e-4)


# ---------------------------------------------------------------------- fuzzing
BAD_STATES = [
    {"q": np.full(6, np.nan)},
    {"q": np.zeros(5)},
    {"q": np.zeros((6, 1))},
    {"q": "not an array"},
    {"q": None},
    {"q": np.full(6, 1e6)},
    {"v": np.full(6, np.inf)},
    {"v": np.full(6, 1e6)},
    {"v": np.zeros(7)},
    {"force": np.nan},
    {"force": np.inf},
    {"force": 1e6},
    {"force": "heavy"},
    {"tangential": np.array([np.nan, 0.0])},
]


@pytest.mark.parametrize("bad", BAD_STATES)
def test_bad_state_gives_a_finite_in_limit_output_and_a_non_ok_status(robot, q_draw, bad):
    ctrl = AdmittanceController(robot, dt=DT)
    ctrl.step(
        RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0),
        Setpoint(np.array([-0.05, 0.0]), t=0.0),
    )
    kwargs = {"q": q_draw.copy(), "v": np.zeros(6), "force": 0.0, "t": DT} | bad
    out = ctrl.step(RobotState(**kwargs), Setpoint(p=np.array([-0.05, 0.0]), t=DT))
    assert out.status is ControllerStatus.INVALID_STATE
    assert out.qdot.shape == (6,) and out.tau.shape == (6,)
    assert_within_limits(robot, q_draw, out.qdot)
    assert np.all(out.qdot == 0.0)  # not in contact: no motion


BAD_SETPOINTS = [
    {"p": np.array([np.nan, 0.0])},
    {"p": np.array([np.inf, 0.0])},
    {"p": np.zeros(3)},
    {"p": np.array([1e6, 0.0])},
    {"v": np.array([1e6, 0.0])},
    {"a": np.array([0.0, np.nan])},
    {"force": -1.0},
    {"force": np.inf},
    {"force": np.nan},
    {"force": 1e6},
    {"t": np.nan},
    {"p": None},
]


@pytest.mark.parametrize("bad", BAD_SETPOINTS)
def test_bad_setpoint_gives_a_finite_in_limit_output_and_a_non_ok_status(robot, q_draw, bad):
    ctrl = AdmittanceController(robot, dt=DT)
    state = RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0)
    kwargs = {"p": np.array([-0.05, 0.0]), "t": 0.0} | bad
    out = ctrl.step(state, Setpoint(**kwargs))
    assert out.status is ControllerStatus.INVALID_SETPOINT
    assert_within_limits(robot, q_draw, out.qdot)


def test_non_state_and_non_setpoint_objects_do_not_raise(robot, q_draw):
    ctrl = AdmittanceController(robot, dt=DT)
    for state, sp in [(None, None), (42, "x"), (RobotState(q_draw, np.zeros(6)), object())]:
        out = ctrl.step(state, sp)
        assert not out.status.ok
        assert np.all(np.isfinite(out.qdot)) and np.all(np.abs(out.qdot) <= robot.limits.velocity)


finite_or_not = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1e6, -1e6, np.nan, np.inf]),
)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@settings(max_examples=150, deadline=None)
@given(
    dq=st.lists(finite_or_not, min_size=6, max_size=6),
    v=st.lists(finite_or_not, min_size=6, max_size=6),
    force=finite_or_not,
    p=st.lists(finite_or_not, min_size=2, max_size=2),
    f_des=finite_or_not,
    scale=st.sampled_from([0.0, 1e-3, 1.0]),
)
def test_fuzzed_ticks_never_raise_and_stay_in_limits(robot, q_draw, dq, v, force, p, f_des, scale):
    ctrl = fuzz_controller(robot)
    with np.errstate(all="ignore"):
        q = q_draw + scale * np.array(dq)
    state = RobotState(q, np.array(v), force, None, 0.0)
    out = ctrl.step(state, Setpoint(np.array(p), force=f_des, t=0.0))
    assert out.qdot.shape == (6,)
    assert np.all(np.isfinite(out.qdot))
    assert np.all(np.abs(out.qdot) <= robot.limits.velocity + 1e-12)
    lim = robot.limits
    if np.all(np.isfinite(q)) and np.all((q >= lim.position_lower) & (q <= lim.position_upper)):
        after = q + out.qdot * DT
        assert np.all((after >= lim.position_lower - 1e-12) & (after <= lim.position_upper + 1e-12))
    inputs = [*q, *v, force, *p, f_des]
    if not all(math.isfinite(x) for x in inputs) or max(abs(x) for x in inputs) >= 1e6:
        assert not out.status.ok


_FUZZ: dict[str, AdmittanceController] = {}


def fuzz_controller(robot) -> AdmittanceController:
    """One controller for every fuzz example (construction costs a MuJoCo compile), reset."""
    if "c" not in _FUZZ:
        _FUZZ["c"] = AdmittanceController(robot, dt=DT)
    _FUZZ["c"].reset()
    return _FUZZ["c"]


# ---------------------------------------------------------------------- law and contract
def test_admittance_law_dead_band_sign_and_bound():
    g = AdmittanceGains()
    assert dead_band(0.5 * g.dead_band, g.dead_band) == 0.0
    assert dead_band(1.0, 0.1) == pytest.approx(0.9) and dead_band(-1.0, 0.1) == pytest.approx(-0.9)
    assert normal_velocity(2.0, 2.0 + 0.5 * g.dead_band, g) == 0.0
    # too little force: move into the surface (v_n < 0), proportionally
    v1, v2 = normal_velocity(2.0, 1.5, g), normal_velocity(2.0, 1.0, g)
    assert v1 < 0 and v2 == pytest.approx(2 * v1 - g.admittance * g.dead_band)
    assert normal_velocity(2.0, 3.0, g) > 0  # too much: back off
    assert normal_velocity(100.0, 0.0, g) == -g.max_normal_speed
    assert normal_velocity(0.0, 100.0, g) == g.max_normal_speed
    # feed-forward of a rising reference pushes in at ḟ/k̂
    assert normal_velocity(2.0, 2.0, g, 20.0) == pytest.approx(-20.0 / g.contact_stiffness)


def test_output_contract(robot, q_draw):
    ctrl = AdmittanceController(robot)
    assert ctrl.dt == 0.01 and ctrl.command == "velocity"
    out = ctrl.step(
        RobotState(q_draw, np.zeros(6), 0.0, None, 0.0),
        Setpoint(np.array([-0.05, 0.0]), force=2.0, t=0.0),
    )
    assert out.status is ControllerStatus.OK
    assert isinstance(out, kd.control.ControlOutput)
    assert np.all(out.tau == 0.0) and out.qdot.shape == (6,)
    assert out.info["phase"] is ContactPhase.APPROACH
    assert out.info["v_normal"] == pytest.approx(-ctrl.gains.approach_speed)
    # approaching: the tip moves straight down along −n̂ at the approach speed
    twist = robot.tip_jacobian(q_draw) @ out.qdot
    np.testing.assert_allclose(twist[:3], [0.0, 0.0, -ctrl.gains.approach_speed], atol=2e-4)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"dt": 0.0},
        {"dt": 1.0},
        {"dt": math.nan},
        {"force_cap": -1.0},
        {"force_cap": 1e4},
        {"solver": "no_such_solver"},
        {"stale_timeout": 1.0, "latch_timeout": 0.5},
        {"posture": np.zeros(5)},
        {"gains": "stiff"},
        {"surface": (0.0, 0.0, 0.0)},
        {"solver_options": "fast"},
    ],
)
def test_bad_construction_raises_with_valid_range(robot, kwargs):
    with pytest.raises(kd.KdTransferError, match=r"\[|must|one of"):
        AdmittanceController(robot, **kwargs)


def test_bad_robot_and_gains_raise(robot):
    with pytest.raises(kd.KdTransferError, match="RobotModel"):
        AdmittanceController("gen2")
    with pytest.raises(kd.KdTransferError, match=r"admittance must be in \["):
        AdmittanceGains(admittance=-1.0)
    with pytest.raises(kd.KdTransferError, match=r"k_xy must be in \["):
        AdmittanceGains(k_xy=math.inf)


def test_admittance_controller_satisfies_the_controller_protocol(robot):
    import typing

    from kdtransfer.interface import Controller
    from kdtransfer.interface.controller import command_kind

    ctrl = AdmittanceController(robot, dt=DT)
    assert isinstance(ctrl, Controller)
    assert command_kind(ctrl) == "velocity" and ctrl.dt == DT
    hints = typing.get_type_hints(AdmittanceController.step)
    assert hints["state"] is RobotState and hints["setpoint"] is Setpoint
    assert hints["return"] is kd.control.ControlOutput
