"""The compiled tick kernel: same numbers as CasADi's interpreter, correct Pinocchio
kinematics from data views, a working compile cache and a fallback without a compiler."""

from __future__ import annotations

import logging

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

import kdtransfer as kd
from kdtransfer.control import ControllerStatus, RobotState, Setpoint
from kdtransfer.control.contracts.parameters import ParameterLayout
from kdtransfer.control.hybrid.kernel.bound import BoundFunction
from kdtransfer.control.hybrid.kernel.graph import interpreted_functions
from kdtransfer.control.hybrid.kernel.symbols import (
    TickSymbols,
    frame_parameters,
    pinocchio_inputs,
    tick_parameter_spec,
)
from kdtransfer.control.shared import codegen


def test_compiled_kernel_equals_the_interpreted_graph(robot, q_draw):
    """After every tick, the interpreted build function evaluated on the controller's own
    inputs reproduces the QP and the closed-form solution the compiled kernel wrote, bit for
    bit (no FMA contraction)."""
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3)
    _, (tick_fn, _) = interpreted_functions(ctrl.task_set, robot.nv)
    n, nv = ctrl.layout.n, robot.nv
    outs = [
        np.zeros((n, n)),
        np.zeros(n),
        np.zeros((nv, n)),
        np.zeros(nv),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),  # the closed-form solution
    ]
    inputs = [ctrl.params, *pinocchio_inputs(robot.model, robot.data, robot.tip_frame_id)]
    tick_out = np.zeros_like(ctrl._tick_out)
    interp = BoundFunction(tick_fn, inputs, [tick_out, *outs])
    rng = np.random.default_rng(11)
    compared = 0
    for k in range(200):
        q = q_draw + rng.normal(scale=0.1, size=6)
        v = rng.normal(scale=0.2, size=6)
        sp = Setpoint(p=rng.uniform(-0.05, 0.05, 2), force=float(rng.uniform(0, 10)), t=k * 1e-3)
        state_before = ctrl._state.copy()
        out = ctrl.step(RobotState(q, v, float(rng.uniform(0, 10)), None, k * 1e-3), sp)
        if not out.info["qp_status"] or out.info["relaxed"]:
            continue
        # the compiled kernel again on this tick's inputs (the laws' state as it was before)
        state_after = ctrl._state.copy()
        ctrl._state[:] = state_before
        qp = (ctrl.H.copy(), ctrl.g.copy(), ctrl.A_eq.copy(), ctrl.b_eq.copy())
        ctrl._eval_tick()
        interp.call()
        ctrl._state[:] = state_after
        np.testing.assert_array_equal(ctrl._tick_out, tick_out)
        for mine, theirs in zip((ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq), outs, strict=False):
            np.testing.assert_array_equal(mine, theirs)
        for before, after in zip(qp, (ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq), strict=True):
            np.testing.assert_array_equal(before, after)
        np.testing.assert_array_equal(ctrl.lb, outs[4])
        np.testing.assert_array_equal(ctrl.ub, outs[5])
        np.testing.assert_array_equal(ctrl.solution, outs[6])  # re-written by _eval_tick
        compared += 1
    assert compared > 150


def test_tip_kinematics_from_data_views_match_pinocchio(robot, q_draw):
    """Pose, Jacobian and classical acceleration rebuilt from data.oMi/v/a/J equal
    Pinocchio's frame functions."""
    nv = robot.nv
    layout = ParameterLayout()
    layout.add_all("tick", tick_parameter_spec(nv))
    P = ca.SX.sym("P", layout.size)
    s = TickSymbols.create(nv, layout.scoped(layout.symbols(P), "tick"))
    fn = ca.Function("kin", [P, *s.inputs], [ca.densify(e) for e in (s.p, s.R, s.J, s.drift)])
    model, data, fid = robot.model, robot.model.createData(), robot.tip_frame_id
    buf = np.zeros(layout.size)
    tick = layout.scoped(layout.views(buf), "tick")
    tick["R_f"][...], tick["t_f"][...], tick["support"][...] = frame_parameters(model, fid)
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = q_draw + rng.normal(scale=0.5, size=nv)
        v = rng.normal(scale=0.5, size=nv)
        tick["q"][...], tick["v"][...] = q, v
        pin.computeAllTerms(model, data, q, v)
        arrays = [a.T if a.ndim == 2 else a for a in pinocchio_inputs(model, data, fid)]
        p, R, J, drift = (np.asarray(x) for x in fn(buf, *arrays))
        pose = pin.updateFramePlacement(model, data, fid)
        np.testing.assert_allclose(p.ravel(), pose.translation, atol=1e-14)
        np.testing.assert_allclose(R, pose.rotation, atol=1e-14)
        np.testing.assert_allclose(J, pin.getFrameJacobian(model, data, fid, lwa), atol=1e-13)
        ref = pin.getFrameClassicalAcceleration(model, data, fid, lwa).vector
        np.testing.assert_allclose(drift.ravel(), ref, atol=1e-12)


def _tiny() -> ca.Function:
    x = ca.SX.sym("x", 2)
    return ca.Function("kd_test_tiny", [x], [ca.vertcat(x[0] * x[1], ca.sqrt(x[1]))])


def test_codegen_compiles_once_and_reuses_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv(codegen.MODE_ENV, raising=False)
    (f,) = codegen.compile_functions("kd_test_tiny", [_tiny()])
    libs = list(tmp_path.glob("kd_test_tiny-*.so"))
    assert len(libs) == 1 and f.class_name() != "SXFunction"
    mtime = libs[0].stat().st_mtime_ns
    (g,) = codegen.compile_functions("kd_test_tiny", [_tiny()])
    assert libs[0].stat().st_mtime_ns == mtime  # loaded, not rebuilt
    np.testing.assert_array_equal(np.asarray(g([3.0, 4.0])).ravel(), [12.0, 2.0])


def test_codegen_falls_back_to_the_interpreter_without_a_compiler(tmp_path, monkeypatch, caplog):
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.delenv(codegen.MODE_ENV, raising=False)
    with caplog.at_level(logging.WARNING, logger="kdtransfer.control.shared.codegen"):
        (f,) = codegen.compile_functions("kd_test_tiny", [_tiny()])
    assert f.class_name() == "SXFunction" and "interpreted" in caplog.text
    assert not list(tmp_path.glob("*.so"))
    np.testing.assert_array_equal(np.asarray(f([3.0, 4.0])).ravel(), [12.0, 2.0])
    monkeypatch.setenv(codegen.MODE_ENV, "interpreted")
    monkeypatch.delenv("CC")
    (f,) = codegen.compile_functions("kd_test_tiny", [_tiny()])
    assert f.class_name() == "SXFunction"


def test_a_broken_compiler_falls_back_too(tmp_path, monkeypatch, caplog):
    script = tmp_path / "cc"
    script.write_text("#!/bin/sh\necho 'cc: broken' >&2\nexit 1\n")
    script.chmod(0o755)
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("CC", str(script))
    monkeypatch.delenv(codegen.MODE_ENV, raising=False)
    with caplog.at_level(logging.WARNING, logger="kdtransfer.control.shared.codegen"):
        (f,) = codegen.compile_functions("kd_test_tiny", [_tiny()])
    assert f.class_name() == "SXFunction" and "broken" in caplog.text
    assert not list((tmp_path / "cache").glob("*"))  # no half-written library left


def test_active_limits_in_info_count_the_bounds_the_solution_sits_on(q_draw):
    """info["active_limits"] recounted from the QP solution and its box; over random ticks
    with a weak wrist, states near the joint limits and forces above the cap, every kind of
    limit becomes active at least once."""
    import dataclasses

    weak = kd.robot.kinova_gen2()
    torque = weak.limits.torque.copy()
    torque[4] = 1.0
    weak.limits = dataclasses.replace(weak.limits, torque=torque)
    # a heavy force task, so that a saturated PI puts the force variable on its cap
    gains = dataclasses.replace(kd.control.HybridGains.for_period(1e-3), w_force=10.0)
    ctrl = kd.control.HybridForcePositionController(weak, dt=1e-3, force_cap=5.0, gains=gains)
    nv, tol = weak.nv, 1e-7
    hi_q = weak.limits.position_upper
    rng = np.random.default_rng(8)
    totals = dict.fromkeys(("joint", "torque", "torque_rate", "force_cap"), 0.0)
    for k in range(400):
        q = q_draw + rng.normal(scale=0.15, size=6)
        if k % 4 == 0:  # close to a joint limit, moving towards it
            j = int(rng.integers(nv))
            q[j] = hi_q[j] - 0.03 if np.isfinite(hi_q[j]) and hi_q[j] < 4 else q[j]
        v = rng.normal(scale=0.3, size=6)
        v[np.isclose(q, hi_q - 0.03)] = 0.8
        f = float(rng.uniform(0.0, 12.0))
        sp = Setpoint(
            p=rng.uniform(-0.07, 0.07, 2), a=rng.normal(scale=2.0, size=2), force=f, t=k * 1e-3
        )
        out = ctrl.step(RobotState(q, v, float(rng.uniform(0, 12)), None, k * 1e-3), sp)
        if not out.info["qp_status"]:
            continue
        x, lb, ub = ctrl._x, ctrl.lb, ctrl.ub
        on = (x <= lb + tol) | (x >= ub - tol)
        peak = np.abs(x[nv : 2 * nv]) >= weak.limits.torque - tol
        expected = {
            "joint": float(on[:nv].sum()),
            "torque": float((on[nv : 2 * nv] & peak).sum()),
            "torque_rate": float((on[nv : 2 * nv] & ~peak).sum()),
            "force_cap": float(x[2 * nv] >= ub[2 * nv] - tol and ub[2 * nv] > 0),
        }
        assert out.info["active_limits"] == expected
        for key, n in expected.items():
            totals[key] += n
    # pressing at rest with 20 N asked and 5 N allowed: the PI saturates, the force sits on
    # its cap
    ctrl.reset()
    for k in range(600):
        t = 1.0 + k * 1e-3
        sp = Setpoint(p=np.zeros(2), force=20.0, t=t)
        out = ctrl.step(RobotState(q_draw.copy(), np.zeros(6), 2.0, None, t), sp)
    assert out.info["phase"] is kd.control.ContactPhase.DRAW
    totals["force_cap"] += out.info["active_limits"]["force_cap"]
    assert ctrl._x[2 * nv] == pytest.approx(5.0, abs=1e-6)
    assert all(n > 0 for n in totals.values()), totals


def test_codegen_rebuilds_an_unloadable_cached_library(tmp_path, monkeypatch):
    """A truncated or foreign file where the library should be is replaced by a fresh build.
    (The garbage goes into a second cache directory, under the same name: a path this process
    never loaded, so the dynamic loader cannot hand back a cached handle.)"""
    monkeypatch.delenv(codegen.MODE_ENV, raising=False)
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path / "a"))
    codegen.compile_functions("kd_test_tiny", [_tiny()])
    (lib,) = (tmp_path / "a").glob("kd_test_tiny-*.so")
    bad = tmp_path / "b" / lib.name
    bad.parent.mkdir()
    bad.write_bytes(b"not a shared library")
    monkeypatch.setenv("KDTRANSFER_CACHE_DIR", str(tmp_path / "b"))
    (f,) = codegen.compile_functions("kd_test_tiny", [_tiny()])
    assert f.class_name() != "SXFunction"
    assert bad.read_bytes()[:4] == b"\x7fELF"  # rebuilt
    np.testing.assert_array_equal(np.asarray(f([3.0, 4.0])).ravel(), [12.0, 2.0])


def test_in_plane_integral_band_bound_and_hold_reset(robot, q_draw):
    """The path integral grows with a small error (within 5 mm), not with a large one, stays
    within ±a_I/Ki, and a safe hold clears it."""
    from kdtransfer.control.shared.contact_laws import STATE

    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3)
    ix = STATE.index("ix")
    p_tip = ctrl.surface.rotation.T @ (robot.tip_pose(q_draw).translation - ctrl.surface.origin)
    ki = float(ctrl.plane.values["ki"][0])
    bound = float(ctrl.plane.values["i_limit"][0]) / ki
    state = RobotState(q_draw.copy(), np.zeros(6), 0.0, None, 0.0)

    def run(offset: float, ticks: int, t0: float) -> float:
        for k in range(ticks):
            t = t0 + k * 1e-3
            state.t = t
            sp = Setpoint(p=p_tip[:2] + np.array([offset, 0.0]), force=0.0, t=t)
            ctrl.step(state, sp)
        return float(ctrl._state[ix])

    small = run(0.003, 50, 0.0)
    assert small == pytest.approx(50 * 1e-3 * 0.003, rel=1e-9)  # ∫ e dt, the state held still
    assert run(0.01, 50, 0.05) == small  # outside the band: frozen
    assert run(0.003, 5000, 0.1) == pytest.approx(bound, rel=1e-12)  # clipped at a_I / Ki
    bad = RobotState(np.full(6, np.nan), np.zeros(6), 0.0, None, 6.0)
    assert ctrl.step(bad, Setpoint(p=np.zeros(2), t=6.0)).status is ControllerStatus.INVALID_STATE
    assert ctrl._state[ix] == 0.0
