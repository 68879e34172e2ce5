"""Issue 6 in MuJoCo: the admittance controller through the 1 kHz velocity servo, at 100 Hz.

Each line scenario is simulated once (seed 0) and its metrics checked against the issue's
criteria; the servo itself is checked on the free arm.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import AdmittanceController, ControllerStatus, ControlOutput
from kdtransfer.exceptions import ParameterError, SimulationError
from kdtransfer.sim import Scenario, simulate
from kdtransfer.sim.velocity_servo import NOMINAL_INERTIA, ServoGains, VelocityServo

FORCES = (8.0, 2.0)
_runs: dict[float, tuple] = {}


class RecordingAdmittance(AdmittanceController):
    """The controller, keeping every velocity command it gave (the log has torques only)."""

    def reset(self) -> None:
        super().reset()
        self.commands: list[np.ndarray] = []
        self.outputs: list[ControlOutput] = []

    def step(self, state, setpoint) -> ControlOutput:
        out = super().step(state, setpoint)
        self.commands.append(out.qdot.copy())
        self.outputs.append(out)
        return out


def run(force: float):
    """(TrialResult, controller) of the 12 cm line at ``force`` N, controller at 100 Hz."""
    if force not in _runs:
        robot = kd.sim.default_robot()
        ctrl = RecordingAdmittance(robot, dt=0.01)
        res = simulate(Scenario.line_drawing(force=force, controller_rate=100), controller=ctrl)
        _runs[force] = (res, ctrl)
    return _runs[force]


@pytest.mark.parametrize("force", FORCES)
def test_line_is_drawn_completely_with_every_tick_ok(force):
    res, ctrl = run(force)
    m = res.metrics
    assert m["stroke_started"] == 1.0
    assert m["draw_time"] >= 0.95 * 3.0, m
    assert m["non_ok_ticks"] == 0, m
    assert all(out.ok for out in ctrl.outputs)  # and no ControlFlag raised on any tick


@pytest.mark.parametrize("force", FORCES)
def test_force_rmse_within_ten_percent(force):
    m = run(force)[0].metrics
    assert m["force_rel_rmse"] <= 0.10, m


@pytest.mark.parametrize("force", FORCES)
def test_path_rmse_within_two_millimetres(force):
    m = run(force)[0].metrics
    assert m["path_rmse"] <= 2e-3, m


@pytest.mark.parametrize("force", FORCES)
def test_no_contact_loss_no_limit_violation_no_mujoco_warning(force):
    res, ctrl = run(force)
    m = res.metrics
    assert m["contact_losses"] == 0, m
    assert m["torque_violations"] == 0 and m["nonfinite_tau"] == 0, m
    assert m["position_violations"] == 0 and m["velocity_violations"] == 0, m
    assert m["mujoco_warnings"] == 0 and res.warnings == []
    # the controller's own output, every tick
    qdot = np.array(ctrl.commands)
    assert len(qdot) == int(res.ctrl_tick.sum())
    assert np.all(np.isfinite(qdot))
    assert np.all(np.abs(qdot) <= kd.sim.default_robot().limits.velocity + 1e-12)


@pytest.mark.parametrize("force", FORCES)
def test_the_arm_was_driven_through_the_velocity_servo(force):
    """The controller's τ is zero: a non-zero logged motor torque means the servo ran."""
    res, _ = run(force)
    ticks = res.ctrl_tick
    assert np.abs(res.tau[ticks]).max() > 1.0  # gravity compensation of joints 2-3 alone
    assert np.all(np.abs(res.tau) <= kd.sim.default_robot().limits.torque + 1e-12)


# ---------------------------------------------------------------------- the servo
def test_gains_follow_the_bandwidth_formula_and_reject_bad_values():
    g = ServoGains.from_bandwidth(omega=50.0, zeta=0.8)
    inertia = np.array(NOMINAL_INERTIA)
    np.testing.assert_allclose(g.kv, 2 * 0.8 * 50.0 * inertia)
    np.testing.assert_allclose(g.ki, 50.0**2 * inertia)
    for bad in ({"omega": 0.0}, {"omega": 1e4}, {"zeta": -1.0}, {"inertia": (1.0, -1.0)}):
        with pytest.raises(ParameterError, match=r"must|\("):
            ServoGains.from_bandwidth(**bad)
    with pytest.raises(ParameterError):
        VelocityServo(kd.sim.default_robot(), dt=1.0)


def free_arm(height: float = 0.05):
    robot = kd.sim.default_robot()
    m = kd.sim.build_scene().model
    d = mujoco.MjData(m)
    d.qpos[:] = kd.control.start_posture(robot, xy=(0.0, 0.0), height=height)
    mujoco.mj_forward(m, d)
    return robot, m, d


def servo_run(m, d, servo, qdot, steps):
    servo.set(ControlOutput(np.zeros(6), ControllerStatus.OK, qdot=np.asarray(qdot)), d.ctrl)
    for _ in range(steps):
        mujoco.mj_step1(m, d)
        servo.actuate(d)
        mujoco.mj_step2(m, d)
    assert not d.warning.number.any()


def test_servo_tracks_a_velocity_step_and_holds_still_at_zero_command():
    robot, m, d = free_arm()
    servo = VelocityServo(robot, dt=m.opt.timestep)
    cmd = np.array([0.1, -0.1, 0.1, 0.2, -0.2, 0.2])
    q0 = d.qpos.copy()
    ratios = []
    for _ in range(30):  # 300 ms in 10 ms pieces
        servo_run(m, d, servo, cmd, 10)
        ratios.append(d.qvel / cmd)
    ratios = np.array(ratios)
    assert np.all(ratios[2] >= 0.85)  # 30 ms: the command is (nearly) reached
    assert np.all(ratios.max(axis=0) <= 1.5)  # the PI's overshoot stays bounded
    assert np.all(np.abs(ratios[-1] - 1.0) <= 0.01)  # settled
    # PI = PD on the integrated command: no position lag once settled
    assert np.abs(d.qpos - (q0 + 0.3 * cmd)).max() < 1e-3
    servo_run(m, d, servo, np.zeros(6), 500)
    q_rest = d.qpos.copy()
    servo_run(m, d, servo, np.zeros(6), 1000)  # 1 s at rest: gravity is compensated
    assert np.abs(d.qvel).max() < 1e-4
    assert np.abs(d.qpos - q_rest).max() < 1e-4


def test_servo_integral_is_clamped_and_torque_clipped():
    robot = kd.sim.default_robot()
    servo = VelocityServo(robot)
    servo.qdot_cmd[:] = 10.0  # far beyond what a blocked arm could follow
    q = np.full(6, 0.5) + np.array([0.0, 2.0, 2.0, 0.0, 2.0, 0.0])
    for _ in range(5000):
        tau = servo.torque(q, np.zeros(6))
    assert np.all(np.abs(servo.integral) <= servo.i_max + 1e-15)
    np.testing.assert_allclose(tau, robot.limits.torque)  # saturated, not beyond


@pytest.mark.parametrize("qdot", [None, np.zeros(5), np.full(6, np.nan)])
def test_servo_rejects_a_missing_or_non_finite_velocity_command(qdot):
    servo = VelocityServo(kd.sim.default_robot())
    out = ControlOutput(np.zeros(6), ControllerStatus.OK, qdot=qdot)
    with pytest.raises(SimulationError, match="velocity command"):
        servo.set(out, np.zeros(6))
