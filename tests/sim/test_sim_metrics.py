"""Metrics on synthetic logs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kdtransfer.interface.messages import ContactPhase, ControllerStatus
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot import kinova_gen2
from kdtransfer.sim import TickLog, TrialResult, compute_metrics
from kdtransfer.sim.metrics import (
    contact_loss_starts,
    force_errors,
    onset_response,
    path_errors,
    torque_violations,
)
from kdtransfer.sim.result import PHASE_CODE, STATUS_CODE

DT = 1e-3
LIMITS = kinova_gen2().limits


def test_force_errors():
    ref = np.full(100, 8.0)
    force = ref + 0.1
    mask = np.zeros(100, bool)
    mask[10:90] = True
    force[:10] = 100.0  # outside the mask: ignored
    rmse, rel = force_errors(force, ref, mask)
    assert rmse == pytest.approx(0.1) and rel == pytest.approx(0.1 / 8.0)
    assert all(math.isnan(x) for x in force_errors(force, ref, np.zeros(100, bool)))


def test_onset_overshoot_and_settling():
    t = np.arange(2000) * DT
    ref = np.full_like(t, 8.0)
    force = np.zeros_like(t)
    on = t >= 0.2
    # contact at 0.2 s; linear ramp to 8 N at 0.4 s, +1.6 N bump (20 %) decaying exponentially
    force[on] = np.minimum(8.0, 40.0 * (t[on] - 0.2))
    late = t >= 0.4
    force[late] = 8.0 + 1.6 * np.exp(-(t[late] - 0.4) / 0.05)
    overshoot, settling = onset_response(t, force, ref, 0.2, 0.4, 1.5)
    assert overshoot == pytest.approx(0.2, abs=1e-9)
    # leaves the ±0.4 N band (5 % of 8 N) for good when 1.6·exp(−τ/0.05) = 0.4: τ = 0.05·ln 4
    assert settling == pytest.approx(0.2 + 0.05 * np.log(4.0), abs=2 * DT)
    # never settles inside the window
    _, never = onset_response(t, force + 1.0, ref, 0.2, 0.4, 1.5)
    assert math.isnan(never)
    # the absolute floor of the band (0.15 N) applies to small forces
    small = np.where(t >= 0.2, 1.0 + 0.12, 0.0)
    ov, st = onset_response(t, small, np.full_like(t, 1.0), 0.2, 0.2, 1.0)
    assert ov == pytest.approx(0.12) and st == 0.0
    # a rising reference is not an overshoot: only the excess over the reference counts
    rising = np.where(t >= 0.2, 2.0 + 4.0 * (t - 0.2), 0.0)
    ov, _ = onset_response(t, rising + 0.1, rising, 0.2, 0.2, 1.0)
    assert ov == pytest.approx(0.05)


def test_path_errors():
    xy = np.zeros((50, 2))
    ref = np.zeros((50, 2))
    xy[:, 1] = 0.001
    xy[25, 0] = 0.003  # one point √(3² + 1²) mm away
    mask = np.ones(50, bool)
    rmse, emax = path_errors(xy, ref, mask)
    expected = np.sqrt((49 * 1e-6 + 10e-6) / 50)
    assert rmse == pytest.approx(expected) and emax == pytest.approx(np.sqrt(10) * 1e-3)


def test_contact_losses_ignore_short_gaps_and_outside_the_mask():
    c = np.ones(100, bool)
    c[10:12] = False  # 2 ticks: bounce, not counted with min_ticks 3
    c[30:40] = False  # counted
    c[60:70] = False  # counted
    c[90:] = False  # outside the mask
    mask = np.ones(100, bool)
    mask[85:] = False
    starts = contact_loss_starts(c, mask, 3)
    np.testing.assert_array_equal(starts, [30, 60])
    assert contact_loss_starts(np.zeros(100, bool), mask, 3).size == 0


def test_torque_violations_count_ticks_and_nan():
    lim = np.array([1.0, 2.0])
    tau = np.array([[0.5, 1.0], [1.5, 0.0], [0.0, -2.5], [np.nan, 0.0], [5.0, 5.0], [1.0, 2.0]])
    ticks = np.array([True, True, True, True, False, True])
    assert torque_violations(tau, lim, ticks) == 3


def synthetic(n=3000, draw=(500, 2500), stroke_end=None):
    """A 3 s trial: DRAW between two ticks, 8 N ± 0.2 N sine, tip 1 mm off the path in y; the
    reference runs from the first DRAW tick to ``stroke_end`` (default: the last DRAW tick + 1).
    """
    stroke_end = draw[1] if stroke_end is None else stroke_end
    log = TickLog(n, 6)
    t = np.arange(n) * DT
    log.t[:] = t
    log.ctrl_tick[:] = True
    log.status[:] = STATUS_CODE[ControllerStatus.OK]
    log.phase[:] = PHASE_CODE[ContactPhase.APPROACH]
    log.phase[draw[0] : draw[1]] = PHASE_CODE[ContactPhase.DRAW]
    log.phase[draw[1] :] = PHASE_CODE[ContactPhase.LIFT]
    log.setpoint_force[: stroke_end + 10] = 8.0
    log.setpoint_p[:, 0] = np.linspace(-0.06, 0.06, n)
    surface = SurfaceFrame()
    tip = surface.to_world(np.zeros(3)) + np.c_[log.setpoint_p, np.zeros(n)]
    tip[:, 1] += 0.001
    log.tip_pos[:] = tip
    force = np.zeros(n)
    force[400 : draw[1] + 5] = 8.0 + 0.2 * np.sin(2 * np.pi * 5 * t[400 : draw[1] + 5])
    log.contact_world[:, 2] = force
    arrays = log.finish(n)
    return TrialResult(
        scenario=None,
        seed=0,
        dt=DT,
        controller_dt=DT,
        surface=surface,
        true_surface=surface,
        height=np.zeros(n),
        mat_t=np.zeros(0),
        mat_frames=np.zeros((0, 16, 10)),
        mat_sum=np.zeros(0),
        stroke_start=t[draw[0]],
        stroke_end=t[stroke_end],
        **arrays,
    )


def test_compute_metrics_on_a_synthetic_trial():
    res = synthetic()
    m = compute_metrics(res, LIMITS, loop_time=0.3, warning_count=0)
    assert m["draw_force_rmse"] == pytest.approx(0.2 / np.sqrt(2), rel=1e-3)
    assert m["draw_force_rel_rmse"] == pytest.approx(0.2 / np.sqrt(2) / 8.0, rel=1e-3)
    assert m["draw_path_rmse"] == pytest.approx(0.001, rel=1e-9)
    assert m["draw_path_max"] == pytest.approx(0.001, rel=1e-9)
    # whole stroke: ticks 500 … 2500 are planned; 2500 is LIFT (undrawn): its error is F_ref
    e = res.contact_force[500:2500] - 8.0
    whole = np.sqrt((np.sum(e**2) + 8.0**2) / 2001)
    assert m["draw_completion"] == pytest.approx(2000 / 2001)
    assert m["force_rmse"] == pytest.approx(whole, rel=1e-9)
    assert m["force_rel_rmse"] == pytest.approx(whole / 8.0, rel=1e-9)
    assert m["path_rmse"] == pytest.approx(0.001, rel=1e-9)  # on the path, on the surface
    assert m["path_max"] == pytest.approx(0.001, rel=1e-9)
    assert m["stroke_started"] == 1.0 and m["stroke_failure"] == 0.0
    assert m["overshoot"] == pytest.approx(0.2 / 8.0, rel=1e-3)
    assert m["settling_time"] == 0.0  # 0.2 N is inside the ±0.4 N band from the first touch
    assert m["contact_losses"] == 0 and math.isnan(m["contact_loss_time"])
    assert m["peak_force"] == pytest.approx(8.2, abs=1e-3)
    assert m["draw_time"] == pytest.approx(2.0) and m["sim_time"] == pytest.approx(3.0)
    assert m["rtf"] == pytest.approx(10.0)
    assert m["torque_violations"] == 0 and m["mujoco_warnings"] == 0
    assert m["velocity_violations"] == 0
    assert m["position_violations"] == 3000  # q = 0 is below joint 2's lower limit


def test_compute_metrics_counts_a_contact_loss_and_its_report_delay():
    res = synthetic()
    res.contact_world[1500:1600, 2] = 0.0  # the pen leaves the surface for 100 ms
    res.status[1530:1600] = STATUS_CODE[ControllerStatus.CONTACT_LOST]
    res.v[100:110, 4] = 1.0  # above joint 5's 0.84 rad/s
    res.events["surface_removed"] = 1.5
    res.height[1500:] = -np.linspace(0.0, 0.012, 1500)  # sinking below the old surface
    m = compute_metrics(res, LIMITS, loop_time=0.3, warning_count=2)
    assert m["contact_losses"] == 1
    assert m["contact_loss_time"] == pytest.approx(1.5)
    assert m["contact_loss_report_delay"] == pytest.approx(0.03)
    assert m["mujoco_warnings"] == 2
    assert m["non_ok_ticks"] == 70
    assert m["velocity_violations"] == 10
    assert m["removal_report_delay"] == pytest.approx(0.03)
    assert m["overtravel"] == pytest.approx(0.012) and m["max_depth"] == pytest.approx(0.012)


def test_a_stroke_aborted_halfway_scores_half_completion_and_a_large_error():
    # planned 500 … 2500; the controller gives up at 1500 and lifts 5 mm off the surface
    res = synthetic(draw=(500, 1500), stroke_end=2500)
    res.contact_world[1500:, 2] = 0.0
    res.height[1500:] = 0.005
    m = compute_metrics(res, LIMITS, loop_time=0.3, warning_count=0)
    assert m["draw_completion"] == pytest.approx(1000 / 2001)
    # half the planned ticks have error 8 N: RMSE ≈ 8/√2 N, relative ≈ 0.71
    assert m["force_rmse"] == pytest.approx(8.0 * np.sqrt(1001 / 2001), rel=1e-3)
    assert m["force_rel_rmse"] > 0.7
    # undrawn: √(1 mm² + 5 mm²) from the planned point
    assert m["path_max"] == pytest.approx(np.hypot(0.001, 0.005), rel=1e-9)
    assert m["path_rmse"] == pytest.approx(np.sqrt((1000 * 1e-6 + 1001 * 26e-6) / 2001), rel=1e-9)
    # the DRAW-only numbers do not see it
    assert m["draw_force_rmse"] < 0.2 and m["draw_path_rmse"] == pytest.approx(0.001)
    assert m["draw_time"] == pytest.approx(1.0)


def test_a_stroke_in_the_air_is_not_drawn():
    res = synthetic()
    res.contact_world[:, 2] = 0.0  # DRAW reported, but the pen never touches
    m = compute_metrics(res, LIMITS, loop_time=0.3, warning_count=0)
    assert m["draw_completion"] == 0.0 and m["force_rel_rmse"] == pytest.approx(1.0)
