"""The closed loop's own machinery: the tabulated reference and the read-only state views."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_standin import PressStandin

from kdtransfer.interface.messages import Setpoint
from kdtransfer.sim import Scenario, line_reference, simulate
from kdtransfer.sim.loop import NAN_ROW
from kdtransfer.sim.runner import reference_grid
from kdtransfer.tracking.reference import Reference

DT = 1e-3


def _sampled(ref: Reference, clock: float) -> tuple[list[float], float]:
    sp = Setpoint(p=np.empty(2), v=np.empty(2), a=np.empty(2))
    ref.sample_into(clock, sp)
    return [*sp.p.tolist(), *sp.v.tolist(), *sp.a.tolist()], sp.force


def _assert_grid_is_sample_into(ref: Reference, t_hold: float) -> int:
    p, v, a, force, k_end = reference_grid(ref, t_hold, DT)
    clocks = [t_hold] + [t_hold + k * DT for k in range(1, k_end + 3)]  # as the runner's clock
    assert clocks[k_end] >= ref.t1 and (k_end == 0 or clocks[k_end - 1] < ref.t1)
    for k, clock in enumerate(clocks):
        row = min(k, k_end)
        want, want_f = _sampled(ref, clock)
        got = [*p[row].tolist(), *v[row].tolist(), *a[row].tolist()]
        assert got == want, (k, clock)  # bit for bit, not approximately
        assert force[row] == want_f, (k, clock)
    assert np.all(np.isnan(p[NAN_ROW])) and np.all(np.isnan(v[NAN_ROW]))
    assert not p.flags.writeable and not v.flags.writeable and not a.flags.writeable
    return k_end


def test_reference_grid_is_bit_identical_to_sample_into_on_a_uniform_grid():
    ref = line_reference(lambda t: 2.0 + 6.0 * np.sin(3.0 * t) ** 2, duration=0.4)
    assert ref.dt is not None
    for t_hold in (0.0, 0.05, 0.0123456789, 0.3999999, 0.4):
        _assert_grid_is_sample_into(ref, t_hold)
    # a reference grid coarser than the physics step: most clocks fall between samples
    coarse = line_reference(8.0, duration=0.3, sample_rate=70.0)
    assert _assert_grid_is_sample_into(coarse, 0.0301) == math.ceil((0.3 - 0.0301) / DT)


def test_reference_grid_is_bit_identical_to_sample_into_on_an_irregular_grid():
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.0004, 0.006, 60))
    p = rng.normal(0.0, 0.02, (60, 2))
    ref = Reference(
        t, p, rng.normal(0, 0.1, (60, 2)), rng.normal(0, 1, (60, 2)), rng.uniform(0, 9, 60)
    )
    assert ref.dt is None
    for t_hold in (0.0, float(t[0]), float(t[7]) + 1e-4):
        _assert_grid_is_sample_into(ref, t_hold)


def test_reference_grid_of_a_single_sample_is_that_sample():
    ref = Reference([0.2], [[0.01, -0.02]], [[0.0, 0.0]], [[0.0, 0.0]], [5.0])
    assert _assert_grid_is_sample_into(ref, 0.2) == 0
    assert _assert_grid_is_sample_into(ref, 0.0) == 200


def test_the_state_handed_to_a_controller_is_read_only(robot):
    """A controller writing into its inputs must fail loudly, not move the simulated arm."""

    class Scribbler(PressStandin):
        def step(self, state, setpoint):
            state.q[0] = 0.0
            return super().step(state, setpoint)

    scn = Scenario.line_drawing(duration=0.1, start_height=0.002, settle_time=0.0)
    with pytest.raises(ValueError, match="read-only"):
        simulate(scn, controller=Scribbler(robot))

    class SetpointScribbler(PressStandin):
        def step(self, state, setpoint):
            setpoint.p[0] = 1.0
            return super().step(state, setpoint)

    with pytest.raises(ValueError, match="read-only"):
        simulate(scn, controller=SetpointScribbler(robot))


def test_logged_setpoints_and_clock_follow_the_reference_table(robot):
    scn = Scenario.line_drawing(
        duration=0.2, start_height=0.002, settle_time=0.05, stale_reference=(0.05, 0.08)
    )
    res = simulate(scn, controller=PressStandin(robot, force=5.0))
    ref = scn.resolved_reference()
    for i in range(res.n_ticks):
        s = res.ref_clock[i]
        stale = 0.05 - 1e-9 <= res.t[i] - res.stroke_start < 0.08 - 1e-9
        if stale:  # the setpoint of the last tick before the window is held
            assert res.setpoint_t[i] == pytest.approx(0.05 - DT + res.stroke_start, abs=1e-12)
            continue
        want, want_f = _sampled(ref, s)
        assert [*res.setpoint_p[i], *res.setpoint_v[i]] == want[:4]
        assert res.setpoint_force[i] == (0.0 if s >= ref.t1 else want_f)
        assert res.setpoint_t[i] == res.t[i]


def test_one_mj_step_per_tick_gives_the_numbers_of_the_split_step(robot, monkeypatch):
    """The runner's fused ``mj_step`` and the split ``mj_step1``/``mj_step2`` agree bit for bit."""
    from kdtransfer.sim.sensors import WristForceSource

    scn = Scenario.line_drawing(duration=0.2, start_height=0.002, settle_time=0.05)
    fused = simulate(scn, controller=PressStandin(robot, force=5.0, feedback=0.3), seed=2)
    monkeypatch.setattr(WristForceSource, "reads_kinematics", True)  # forces the split step
    split = simulate(scn, controller=PressStandin(robot, force=5.0, feedback=0.3), seed=2)
    for name in ("q", "v", "tau", "tip_pos", "contact_world", "measured_force", "mat_force"):
        np.testing.assert_array_equal(getattr(fused, name), getattr(split, name), err_msg=name)
    assert fused.metrics["peak_force"] > 4.0  # in contact: the constraint forces are compared


def test_an_inner_loop_mode_reading_kinematics_sees_the_current_step(robot, monkeypatch):
    """A command mode without ``reads_kinematics = False`` gets the engine's kinematics of q_i."""
    from kdtransfer.sim import COMMAND_MODES, TorqueCommand

    seen = []

    class TipReader(TorqueCommand):
        name = "tip_reader"
        inner_loop = True
        reads_kinematics = True

        def actuate(self, d):
            seen.append((d.qpos.copy(), d.tip_pos.copy()))  # d: the engine

    monkeypatch.setitem(COMMAND_MODES, "tip_reader", TipReader)
    scn = Scenario.line_drawing(duration=0.1, start_height=0.002, settle_time=0.0)
    res = simulate(scn, controller=PressStandin(robot, force=5.0), command="tip_reader")
    assert len(seen) == res.n_ticks
    for i in (1, 40, res.n_ticks - 1):
        q, tip = seen[i]
        np.testing.assert_array_equal(q, res.q[i])
        np.testing.assert_array_equal(tip, res.tip_pos[i])  # q_i's, not q_(i-1)'s
    assert not np.array_equal(res.tip_pos[1], res.tip_pos[0])  # the arm moves: a stale one differs
