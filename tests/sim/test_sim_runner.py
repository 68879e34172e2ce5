"""The closed-loop runner's mechanics, with a stand-in controller."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_standin import PressStandin

from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.exceptions import ParameterError, SimulationError
from kdtransfer.interface.messages import ContactPhase, ControllerStatus, ControlOutput
from kdtransfer.sim import STATUSES, Scenario, SensorSpec, simulate
from kdtransfer.sim.result import PHASE_CODE


def short(**fields):
    fields.setdefault("duration", 0.3)
    fields.setdefault("start_height", 0.002)
    fields.setdefault("settle_time", 0.0)
    fields.setdefault("plan_joint_speed", False)  # runner mechanics: the stroke as asked
    return Scenario.line_drawing(**fields)


def test_same_seed_gives_bit_identical_torques_and_logs(robot):
    scn = short(duration=0.4)  # default noisy wrist sensor and mat

    def ctrl():
        return PressStandin(robot, force=5.0, feedback=0.3)

    a = simulate(scn, controller=ctrl(), seed=11)
    b = simulate(scn, controller=ctrl(), seed=11)
    np.testing.assert_array_equal(a.tau, b.tau)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.mat_frames, b.mat_frames)
    assert a.metrics["force_rmse"] == b.metrics["force_rmse"]
    c = simulate(scn, controller=ctrl(), seed=12)
    assert not np.array_equal(a.tau, c.tau)


def test_a_given_controller_is_reset_and_reused_deterministically(robot):
    ctrl = PressStandin(robot, force=5.0)
    scn = short()
    a = simulate(scn, controller=ctrl, seed=1)
    b = simulate(scn, controller=ctrl, seed=1)
    assert ctrl.resets == 3  # construction + once per simulate
    np.testing.assert_array_equal(a.tau, b.tau)


def test_logged_tip_pose_and_q_belong_to_the_same_tick(robot):
    res = simulate(short(), controller=PressStandin(robot, force=5.0))
    for i in (0, 57, res.n_ticks - 1):
        pose = robot.tip_pose(res.q[i])
        np.testing.assert_allclose(res.tip_pos[i], pose.translation, atol=1e-12)
        np.testing.assert_allclose(res.tip_rot[i], pose.rotation, atol=1e-12)
    np.testing.assert_allclose(res.t, np.arange(res.n_ticks) * 1e-3, atol=1e-12)
    assert res.tau.shape == (res.n_ticks, 6) and res.mat_frames.shape[1:] == (16, 10)


def test_state_handed_to_the_controller_is_the_logged_one(robot):
    ctrl = PressStandin(robot, force=5.0)
    res = simulate(short(), controller=ctrl)
    q_seen = np.array([c[5] for c in ctrl.calls])
    np.testing.assert_array_equal(q_seen, res.q)
    f_seen = np.array([c[1] for c in ctrl.calls])
    np.testing.assert_array_equal(f_seen, res.measured_force)


def test_reference_clock_is_held_until_draw_then_runs(robot):
    script = [(0.0, ContactPhase.APPROACH), (0.2, ContactPhase.RAMP_UP), (0.3, ContactPhase.DRAW)]
    ctrl = PressStandin(robot, force=5.0, phase_script=script)
    res = simulate(short(duration=0.5), controller=ctrl)
    assert res.stroke_start == pytest.approx(0.3)
    held = res.t <= 0.3 + 1e-9
    assert np.all(res.ref_clock[held] == 0.0)
    run = ~held & (res.ref_clock < 0.5)
    np.testing.assert_allclose(res.ref_clock[run], res.t[run] - 0.3, atol=1e-12)
    # the start posture is above the reference's first point; the held setpoint is that point
    np.testing.assert_allclose(res.setpoint_p[held], [[-0.06, 0.0]] * held.sum(), atol=1e-12)
    np.testing.assert_allclose(res.tip_surface[0], [-0.06, 0.0, 0.002], atol=1e-6)


def test_after_the_reference_the_force_setpoint_is_zero_and_the_run_settles(robot):
    ctrl = PressStandin(robot, force=5.0)
    res = simulate(short(duration=0.2, settle_time=0.15), controller=ctrl)
    assert res.stroke_end == pytest.approx(0.2)
    assert np.all(res.setpoint_force[res.t >= 0.2 - 1e-9] == 0.0)
    assert np.all(res.setpoint_force[res.t < 0.2 - 1e-9] == 8.0)
    assert res.t[-1] == pytest.approx(0.35)  # no LIFT: settle_time after the end


def test_run_ends_early_once_lifted_clear_of_the_surface(robot):
    script = [(0.0, ContactPhase.DRAW), (0.25, ContactPhase.LIFT)]
    on_surface = PressStandin(robot, force=5.0, phase_script=script)  # says LIFT, stays down
    res = simulate(short(duration=0.2, settle_time=0.3), controller=on_surface)
    assert res.t[-1] == pytest.approx(0.5)
    up = PressStandin(robot, phase_script=script)
    up.q_ref = start_posture(robot, xy=(-0.06, 0.0), height=0.03)  # rises from the start
    res_up = simulate(short(duration=0.2, settle_time=0.3), controller=up)
    assert res_up.t[-1] == pytest.approx(0.25)  # first tick in LIFT after the stroke ended
    assert res_up.height[-1] >= 0.005


def test_controller_rate_100hz_holds_the_torque_for_ten_steps(robot):
    ctrl = PressStandin(robot, dt=0.01, force=5.0)
    res = simulate(short(controller_rate=100.0), controller=ctrl)
    ticks = np.flatnonzero(res.ctrl_tick)
    np.testing.assert_array_equal(ticks, np.arange(0, res.n_ticks, 10))
    assert len(ctrl.calls) == len(ticks)
    for k in ticks[:-1]:
        assert np.all(res.tau[k : k + 10] == res.tau[k])
    assert np.all(res.status[ticks[0] : ticks[0] + 10] == res.status[ticks[0]])
    with pytest.raises(ParameterError, match="dt"):
        simulate(short(controller_rate=100.0), controller=PressStandin(robot, dt=1e-3))
    with pytest.raises(ParameterError, match="whole number"):
        Scenario(controller_rate=300.0)


def test_torque_violations_count_the_controllers_own_output(robot):
    limit = robot.limits.torque

    def over(t, q):
        if 0.1 <= t < 0.11 - 1e-9:
            return robot.gravity(q) + np.r_[2.0 * limit[0], np.zeros(5)]
        return None

    res = simulate(short(), controller=PressStandin(robot, force=5.0, tau_override=over))
    assert res.metrics["torque_violations"] == 10
    assert np.abs(res.tau[:, 0]).max() > 1.9 * limit[0]  # logged unclamped


def test_mujoco_warnings_fail_loudly_or_are_recorded(robot, in_tmp):
    def bad(t, q):
        return np.full(6, np.nan) if t >= 0.05 else None

    with pytest.raises(SimulationError, match="BADCTRL"):
        simulate(short(), controller=PressStandin(robot, tau_override=bad))
    res = simulate(
        short(), controller=PressStandin(robot, tau_override=bad), raise_on_warning=False
    )
    assert res.metrics["mujoco_warnings"] >= 1
    assert "BADCTRL" in res.warnings[0]
    assert res.metrics["nonfinite_tau"] == res.metrics["torque_violations"] > 200


def test_a_clean_run_has_no_warnings(robot):
    res = simulate(short(), controller=PressStandin(robot, force=5.0))
    assert res.metrics["mujoco_warnings"] == 0 and res.warnings == []


def test_statuses_and_phases_are_logged(robot):
    class Holding(PressStandin):
        def step(self, state, setpoint):
            out = super().step(state, setpoint)
            status = ControllerStatus.SAFE_HOLD if state.t >= 0.2 else ControllerStatus.OK
            return ControlOutput(out.tau, status, out.info)

    res = simulate(short(), controller=Holding(robot, force=5.0))
    assert res.statuses[0] is ControllerStatus.OK and res.statuses[-1] is ControllerStatus.SAFE_HOLD
    assert res.metrics["non_ok_ticks"] == int((res.t >= 0.2 - 1e-9).sum())
    assert set(res.phase) == {PHASE_CODE[ContactPhase.DRAW]}
    assert len(STATUSES) == len(ControllerStatus)


def test_controller_without_phase_starts_the_stroke_at_once(robot):
    class NoPhase:
        dt = 1e-3

        def __init__(self):
            self.inner = PressStandin(robot, force=5.0)

        def step(self, state, setpoint):
            return self.inner.step(state, setpoint)

    res = simulate(short(), controller=NoPhase())
    assert res.stroke_start == 0.0
    assert np.all(res.phase == -1) and res.phases[0] is None


def test_bad_arguments_are_rejected(robot):
    with pytest.raises(ParameterError, match="Scenario"):
        simulate("line")
    with pytest.raises(ParameterError, match="seed"):
        simulate(short(), controller=PressStandin(robot), seed=-1)
    with pytest.raises(ParameterError, match="command"):
        simulate(short(), controller=PressStandin(robot), command="warp")
    # a torque controller driven through the velocity servo: a loud, clear failure
    with pytest.raises(SimulationError, match="qdot"):
        simulate(short(), controller=PressStandin(robot), command="velocity")

    def wrong(t, q):
        return np.zeros(5)

    with pytest.raises(SimulationError, match="shape"):
        simulate(short(), controller=PressStandin(robot, tau_override=wrong))


def test_progress_bar_option_runs(robot, capsys):
    res = simulate(short(duration=0.1), controller=PressStandin(robot), progress=True)
    assert res.n_ticks > 0 and math.isfinite(res.metrics["rtf"])


def test_sensor_spec_and_seed_do_not_change_the_physics_without_feedback_use(robot):
    # the stand-in ignores the measured force: the noise level must not leak into the torques
    a = simulate(short(sensor=SensorSpec(noise_std=0.0)), controller=PressStandin(robot))
    b = simulate(short(sensor=SensorSpec(noise_std=1.0)), controller=PressStandin(robot))
    np.testing.assert_array_equal(a.tau, b.tau)
    assert not np.array_equal(a.measured_force, b.measured_force)


def test_a_registered_inner_loop_command_mode_runs_every_physics_step(robot, monkeypatch):
    from kdtransfer.sim import COMMAND_MODES, TorqueCommand

    made = []

    class Counting(TorqueCommand):
        name = "counting"
        inner_loop = True

        def __init__(self, robot, dt):
            super().__init__(robot, dt)
            self.sets = self.actuations = 0
            self.dt = dt
            made.append(self)

        def set(self, out, ctrl):
            self.sets += 1
            return super().set(out, ctrl)

        def actuate(self, d):
            self.actuations += 1

    monkeypatch.setitem(COMMAND_MODES, "counting", Counting)
    ctrl = PressStandin(robot, dt=0.01, force=5.0)
    res = simulate(short(controller_rate=100.0), controller=ctrl, command="counting")
    cmd = made[-1]
    assert cmd.dt == 1e-3
    assert cmd.sets == len(ctrl.calls) == res.ctrl_tick.sum()
    assert cmd.actuations == res.n_ticks
