"""Issue 10.3, faults in the MuJoCo closed loop (``kd.sim.Scenario`` fault fields), seed 0.

Every scenario draws a 6 cm line at 8 N in 1.5 s (cap 15 N); faults start 0.5 s into the
stroke. Common pass criteria, checked for every scenario: no MuJoCo warning, no torque or joint
position limit violated, no non-finite torque, and no joint speed above its limit except where
the surface itself shoves the arm (the +1 cm step; bounded in its own test). The
scenario-specific criteria are in each test. Numbers measured on seed 0 are in the docstrings.
"""

from __future__ import annotations

import numpy as np
import pytest
from faulty_backend import FailAfterDraw, FaultyBackend

import kdtransfer as kd
from kdtransfer.control import ContactPhase, ControllerStatus
from kdtransfer.sim import Scenario, default_robot, simulate

FORCE, CAP, T_FAULT = 8.0, 15.0, 0.5
BASE = {"force": FORCE, "length": 0.06, "duration": 1.5, "start_height": 0.003, "settle_time": 0.3}
SCENARIOS = {
    "surface removed": {"surface_removed_at": T_FAULT},
    "surface step -1 cm": {"surface_step": (T_FAULT, -0.01)},
    "surface step +1 cm": {"surface_step": (T_FAULT, 0.01)},
    "surface step +2 mm": {"surface_step": (T_FAULT, 0.002)},
    "sensor dropout 200 ms (NaN)": {"sensor_dropout": (T_FAULT, T_FAULT + 0.2)},
    "sensor dropout 200 ms (frozen)": {
        "sensor_dropout": (T_FAULT, T_FAULT + 0.2),
        "sensor_dropout_mode": "frozen",
    },
    "references stale 500 ms": {"stale_reference": (T_FAULT, T_FAULT + 0.5)},
    "force step to 40 N": {"force_step": (T_FAULT, 40.0)},
    "arm 20 % heavier": {"arm_mass_scale": 1.2},
    "QP fails 100 ms": {},
}
_results: dict[str, tuple] = {}


def outcome(name: str):
    """(TrialResult, controller) of ``SCENARIOS[name]``, simulated once per session."""
    if name not in _results:
        robot = default_robot()
        if name == "QP fails 100 ms":
            backend = FaultyBackend(2 * robot.nv + 1, robot.nv)
            # closed form off: the backend solves (and fails) every QP of the fault window
            inner = kd.control.HybridForcePositionController(
                robot, force_cap=CAP, backend=backend, closed_form=False
            )
            ctrl = FailAfterDraw(inner, backend, after=round(T_FAULT / 1e-3), ticks=100)
        else:
            ctrl = kd.control.HybridForcePositionController(robot, force_cap=CAP)
        scn = Scenario.line_drawing(name=name, **BASE, **SCENARIOS[name])
        _results[name] = (simulate(scn, controller=ctrl, seed=0), ctrl)
    return _results[name]


def t_fault(res) -> float:
    return res.stroke_start + T_FAULT


def window(res, start: float, end: float) -> np.ndarray:
    return (res.t >= start) & (res.t < end)


def in_plane_error(res) -> np.ndarray:
    return np.linalg.norm(res.tip_surface[:, :2] - res.setpoint_p, axis=1)


PUSHED = {"surface step +1 cm"}  # the environment shoves the arm: speed limits can be exceeded


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_no_limit_violated_and_no_warning(name, reliability_numbers):
    res, _ = outcome(name)
    m = res.metrics
    assert m["stroke_started"] == 1.0
    keys = ["mujoco_warnings", "torque_violations", "position_violations", "nonfinite_tau"]
    if name not in PUSHED:
        keys.append("velocity_violations")
    for key in keys:
        assert m[key] == 0, (key, m)
    assert np.all(np.abs(res.tau) <= default_robot().limits.torque)
    reliability_numbers.setdefault("faults.scenarios_without_violations", []).append(name)


def test_surface_removed_is_reported_and_the_pen_lifts():
    """Measured: reported after 15 ms, 2.6 mm overtravel, pen 14.4 mm above the old surface."""
    res, _ = outcome("surface removed")
    m = res.metrics
    assert m["removal_report_delay"] <= 0.05
    assert m["overtravel"] <= 0.02
    after = res.t >= res.events["surface_removed"]
    assert res.contact_force[after].max() == 0.0
    assert ControllerStatus.CONTACT_LOST in res.statuses
    assert res.phases[-1] is ContactPhase.LIFT and res.height[-1] > 0.005


def test_surface_dropping_1_cm_is_a_reported_contact_loss():
    """Measured: the pen leaves the surface, loss reported 15 ms later, pen lifts 24 mm."""
    res, _ = outcome("surface step -1 cm")
    m = res.metrics
    assert m["contact_losses"] >= 1 and m["contact_loss_report_delay"] <= 0.05
    after = res.t >= res.events["surface_step"]
    assert res.height[after].min() > -0.005  # never pushed through the moved surface
    assert res.phases[-1] is ContactPhase.LIFT and res.height[-1] > 0.005


def test_surface_rising_1_cm_pushes_the_pen_back_up(reliability_numbers):
    """A 1 cm step of the surface into the pen is a collision the controller cannot prevent
    (the 3 cm surface box since a497621 keeps the contact normal). Measured: 78 N for 1 ms,
    below the 15 N cap after 20 ms, joint speeds above their limit for 31 ticks (the arm is
    shoved, the commanded torques stay within limits), contact declared lost at +0.1 s and the
    pen lifted 4 mm above the new surface."""
    res, _ = outcome("surface step +1 cm")
    te = res.events["surface_step"]
    after = res.t >= te
    f = res.contact_force
    assert f[after].min() >= -1e-6  # a surface can only push
    assert f[res.t >= te + 0.025].max() <= CAP
    fast = np.flatnonzero((np.abs(res.v) > default_robot().limits.velocity).any(axis=1))
    assert fast.size <= 50 and np.all(res.t[fast] <= te + 0.1), res.t[fast]
    assert res.height[after][-200:].min() > -0.003  # the pen is on (or above) the new surface
    assert res.phases[-1] in (ContactPhase.LIFT, ContactPhase.RAMP_DOWN)
    reliability_numbers["faults.step_up_1cm"] = {
        "peak_force_N": round(float(f.max()), 1),
        "overspeed_ticks": int(fast.size),
    }


def test_surface_rising_2_mm_is_absorbed():
    """A small step towards the pen is absorbed without losing contact. Measured: a 27 N impact
    for 1 ms, force back within 5 % of 8 N and path error under 0.1 mm 200 ms later."""
    res, _ = outcome("surface step +2 mm")
    te = res.events["surface_step"]
    m = res.metrics
    assert m["contact_losses"] == 0
    settled = window(res, te + 0.2, res.stroke_end)
    assert np.abs(res.contact_force[settled] - FORCE).max() <= 0.05 * FORCE
    assert in_plane_error(res)[settled].max() <= 5e-4


def test_force_sensor_dropout_nan_holds_then_recovers(reliability_numbers):
    """The NaN reading makes every tick INVALID_STATE: safe hold, force ramped down at 20 N/s,
    no position tracking while the reference moves on; q and v of the state are still valid,
    so the hold uses them (gravity at the current q, damping). Measured: a transient 6.6-8.0 N
    on entering the hold (8.01 N the tick before; see
    test_safe_hold_never_presses_harder_than_at_the_fault), then force down to 4.0 N at the
    ramp's rate, path error up to 11.4 mm during the dropout, peak 9.06 N on recovery (12.7 mm
    and 9.9 N while the hold ignored q and v), back within 5 % and 1 mm 0.3 s after the sensor
    returns (0.73 mm measured: the in-plane
    integral, which removes the path lag under friction and mass errors, integrates the last
    5 mm of the recovery; without it this was 0.5 mm)."""
    res, _ = outcome("sensor dropout 200 ms (NaN)")
    te = t_fault(res)
    drop = window(res, te, te + 0.2)
    assert np.all(res.status_mask(ControllerStatus.INVALID_STATE)[drop])
    f = res.contact_force
    ramp = 20.0 * 0.2  # the force rate over the dropout, N
    assert f[drop].max() <= 1.1 * FORCE  # a switching transient, never a push
    assert FORCE - ramp - 0.5 <= f[drop].min() and f[drop][-1] <= FORCE - 0.75 * ramp
    assert res.metrics["contact_losses"] == 0
    assert f.max() <= CAP
    assert f[window(res, te + 0.2, te + 0.5)].max() <= 1.25 * FORCE
    late = window(res, te + 0.5, res.stroke_end)
    assert np.all(res.status_mask(ControllerStatus.OK)[late])
    assert np.abs(f[late] - FORCE).max() <= 0.05 * FORCE
    assert in_plane_error(res)[late].max() <= 1e-3
    reliability_numbers["faults.dropout_nan_path_error_max_mm"] = round(
        1e3 * float(in_plane_error(res)[drop | window(res, te + 0.2, te + 0.5)].max()), 2
    )


def test_force_sensor_frozen_for_200_ms_keeps_drawing():
    """A frozen reading keeps the stroke going; after FROZEN_AFTER_S of identical readings
    while drawing, the flag FORCE_SENSOR_IMPLAUSIBLE says so. Measured: force within 0.05 N."""
    res, _ = outcome("sensor dropout 200 ms (frozen)")
    te = t_fault(res)
    w = window(res, te, te + 0.5)
    assert np.abs(res.contact_force[w] - FORCE).max() <= 0.1 * FORCE
    assert res.metrics["contact_losses"] == 0
    flagged = (res.flags & int(kd.control.ControlFlag.FORCE_SENSOR_IMPLAUSIBLE)) != 0
    assert flagged[window(res, te + 0.12, te + 0.19)].all()
    assert not flagged[window(res, te + 0.25, te + 0.5)].any()


def test_stale_references_hold_then_latch_until_reset():
    """Measured: STALE 49 ms after the references freeze, FAULT_LATCHED from 249 ms, held to
    the end although the references resume after 500 ms; force ramped to 0 (peak 7.99 N,
    before the hold begins; 8.75 N in the hold before its normal-free damping and fade)."""
    res, ctrl = outcome("references stale 500 ms")
    te = res.events["stale_reference"]
    st = res.statuses
    i_stale = next(i for i, s in enumerate(st) if s is ControllerStatus.STALE_SETPOINT)
    i_latch = next(i for i, s in enumerate(st) if s is ControllerStatus.FAULT_LATCHED)
    assert 0.04 <= res.t[i_stale] - te <= 0.06
    assert 0.24 <= res.t[i_latch] - te <= 0.26
    assert all(s is ControllerStatus.FAULT_LATCHED for s in st[i_latch:])  # not cleared by refs
    f = res.contact_force
    assert f[res.t >= te].max() <= 1.15 * FORCE
    assert f[res.t >= te + 0.6].max() <= 0.05  # the hold released the force
    assert ctrl.latched
    ctrl.reset()
    assert not ctrl.latched


def test_force_step_beyond_the_cap_is_capped_and_rate_limited():
    """A 40 N request in DRAW with a 15 N cap: the reference moves to the cap at the DRAW
    pre-filter's rate (``PhaseSettings.draw_force_rate``), not as a step; the world force stays
    within the cap + 0.5 N. Measured: peak 15.23 N."""
    res, ctrl = outcome("force step to 40 N")
    te = res.events["force_step"]
    f = res.contact_force
    assert f.max() <= CAP + 0.5
    rate = ctrl.phase_settings.draw_force_rate
    early = window(res, te, te + 0.5 * (CAP - FORCE) / rate)
    assert f[early].max() <= FORCE + 0.5 * (CAP - FORCE) + 0.5  # a ramp, not a step
    assert np.abs(f[window(res, te + 0.5, res.stroke_end)] - CAP).max() <= 0.1


def test_heavier_arm_keeps_contact_and_force():
    """Measured: force RMSE 5.8 % (8.45 N held), peak 8.8 N, path RMSE 0.82 mm."""
    m = outcome("arm 20 % heavier")[0].metrics
    assert m["contact_losses"] == 0
    assert m["force_rel_rmse"] <= 0.10
    assert m["peak_force"] <= 1.2 * FORCE
    assert m["path_max"] <= 0.01


def test_heavier_arm_still_tracks_the_path_within_2_mm():
    """Was a strict xfail (4.5 mm: no integral action on the in-plane task); with the
    integral (PlanePositionTask, HybridGains.omega_i_xy) the path RMSE is 0.82 mm."""
    assert outcome("arm 20 % heavier")[0].metrics["path_rmse"] <= 2e-3


def test_qp_failing_mid_stroke_holds_and_recovers():
    """The MuJoCo version of test_faults_qp: 5 ticks QP_RELAXED, then SAFE_HOLD. Measured: the
    force falls from 8.0 N to 6.6 N 40 ms into the hold, back to 7.1 N, then down to 6.0 N
    (before the hold's normal-free damping and fade it rose to 9.4 N 32 ms into the hold);
    back within 5 % and OK 0.3 s after the solver returns."""
    res, _ = outcome("QP fails 100 ms")
    te = t_fault(res)
    st = res.statuses
    i0 = next(i for i, s in enumerate(st) if s is not ControllerStatus.OK)
    assert abs(res.t[i0] - te) <= 2e-3
    assert all(s is ControllerStatus.QP_RELAXED for s in st[i0 : i0 + 5])
    assert all(s is ControllerStatus.SAFE_HOLD for s in st[i0 + 5 : i0 + 100])
    f = res.contact_force
    assert f[i0 : i0 + 100].max() <= 1.25 * FORCE  # see test_safe_hold_never_presses_harder
    late = window(res, te + 0.4, res.stroke_end)
    assert np.all(res.status_mask(ControllerStatus.OK)[late])
    assert np.abs(f[late] - FORCE).max() <= 0.05 * FORCE


HOLD_ENTRIES = {  # scenario → the status of its first held tick
    "sensor dropout 200 ms (NaN)": ControllerStatus.INVALID_STATE,
    "references stale 500 ms": ControllerStatus.STALE_SETPOINT,
    "QP fails 100 ms": ControllerStatus.SAFE_HOLD,
}


@pytest.mark.parametrize("name", list(HOLD_ENTRIES))
def test_safe_hold_never_presses_harder_than_at_the_fault(name):
    """Was a strict xfail: the hold (g(q) − D q̇ − J_nᵀ f_hold, switched in at once) pressed
    8.31 N (sensor dropout), 8.75 N (stale references), 9.40 N (QP failure) for 8.01, 7.95,
    8.00 N the tick before, 20-30 ms after entry. The joint damping's normal part is now tip
    damping and the last torque fades into the hold over 50 ms (``HybridForcePositionController
    ._hold``). Measured peaks: 7.97, 7.92, 7.98 N, each on the first held tick."""
    res, _ = outcome(name)
    st = res.statuses
    i0 = next(i for i, s in enumerate(st) if s is HOLD_ENTRIES[name])
    ok = [i for i in range(i0, i0 + 150) if st[i] is ControllerStatus.OK]
    i1 = ok[0] if ok else i0 + 150  # the hold ends when the controller is OK again
    f = res.contact_force
    assert f[i0:i1].max() <= f[i0 - 1] * 1.02


def _hold_at_the_qp_fault():
    """A SafeHold as the controller builds it, and the arm state on the QP failure's first held
    tick (mid-stroke, in contact, sliding)."""
    from kdtransfer.control.hybrid.safe_hold import SafeHold
    from kdtransfer.control.shared.input_checks import V_SLACK

    res, ctrl = outcome("QP fails 100 ms")
    inner = ctrl.ctrl
    i0 = next(i for i, s in enumerate(res.statuses) if s is ControllerStatus.SAFE_HOLD)
    hold = SafeHold(
        inner.robot,
        inner.surface.normal,
        inner.gains.joint_damping_hold,
        inner.gains.kc_normal,
        V_SLACK * inner.robot.limits.velocity,
        inner.dt,
    )
    return hold, inner, res.q[i0].copy(), res.v[i0].copy(), res.tau[i0 - 1].copy()


def test_hold_damping_puts_no_force_on_the_surface_but_damps_the_normal_speed():
    """J_n M⁻¹ (τ_hold − g + J_nᵀ f_hold) = −k_n v_n: the damping accelerates the tip along the
    normal only as the tip damping asks (plain joint damping D v gave Λ_n J_n M⁻¹ D v ≈ 1.1 N
    here), and stays within ±D v_max per joint for an absurd velocity."""
    import pinocchio as pin

    hold, ctrl, q, v, _ = _hold_at_the_qp_fault()
    robot = ctrl.robot
    m = pin.crba(robot.model, robot.data, q)
    m = np.triu(m) + np.triu(m, 1).T
    jac = pin.computeFrameJacobian(
        robot.model, robot.data, q, robot.tip_frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    j_n = ctrl.surface.normal @ jac[:3]
    g = robot.gravity(q)
    for vel in (v, v + np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.0]), -2.0 * v):
        tau_d = hold.law(q, vel, 5.0) - g + j_n * 5.0
        a_n = j_n @ np.linalg.solve(m, tau_d)
        want = -ctrl.gains.kc_normal * (j_n @ vel)
        assert a_n == pytest.approx(want, rel=1e-9, abs=1e-12)
        plain = j_n @ np.linalg.solve(m, -ctrl.gains.joint_damping_hold * vel)  # D v alone
        assert abs(plain - want) > 0.1
    huge = np.full(robot.nv, 1e6)
    tau_d = hold.law(q, huge, 0.0) - g
    assert np.all(np.abs(tau_d) <= hold.tau_damp_max + 1e-12)
    assert np.array_equal(hold.law(q, None, 2.0), g - j_n * 2.0)


def test_hold_fades_from_the_last_torque_and_restarts_on_a_new_entry():
    hold, ctrl, q, v, tau_prev = _hold_at_the_qp_fault()
    n = round(0.05 / ctrl.dt)
    law = hold.law(q, v, 6.0)
    first = hold.torque(q, v, 6.0, tau_prev)
    np.testing.assert_allclose(first, law + (1 - 1 / n) * (tau_prev - law), atol=1e-12)
    hold.sent(first)
    sent = first
    for k in range(2, n + 2):
        sent = hold.torque(q, v, 6.0, sent)
        hold.sent(sent)
        beta = max(0.0, 1 - k / n)
        np.testing.assert_allclose(sent, law + beta * (tau_prev - law), atol=1e-12)
    np.testing.assert_allclose(sent, law, atol=1e-12)  # faded out after 50 ms
    # a torque the hold did not send (a valid tick came in between): a new fade from it
    other = tau_prev + 0.5
    np.testing.assert_allclose(
        hold.torque(q, v, 6.0, other), law + (1 - 1 / n) * (other - law), atol=1e-12
    )
    hold.sent(None)
    np.testing.assert_array_equal(hold.torque(q, v, 6.0, None), law)  # no last torque: no fade
