"""The kernel's closed-form QP solution: exact where it is taken, never taken where a joint
acceleration or torque bound is active at the optimum."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import RobotState, Setpoint
from kdtransfer.control.hybrid.solvers import ProxSuiteBackend, QpSolversBackend
from kdtransfer.control.hybrid.tick_output import CLOSED_FORM
from kdtransfer.exceptions import ParameterError
from kdtransfer.sim.rigid_contact import RigidContactSim


def _weak_wrist(robot):
    """The Gen2 with joint 5 limited to 1.5 N·m: random ticks then often saturate it."""
    weak = kd.robot.kinova_gen2()
    torque = robot.limits.torque.copy()
    torque[4] = 1.5
    weak.limits = dataclasses.replace(robot.limits, torque=torque)
    return weak


def _ticks(rng, q_draw, n, jump_every=250):
    """Random walks of state and setpoint (so the torque-rate box can be met), restarted at
    a random state every ``jump_every`` ticks (where the bounds become active)."""
    for k in range(n):
        if k % jump_every == 0:
            q = q_draw + rng.normal(scale=0.15, size=6)
            v = rng.normal(scale=0.05, size=6)
            p, vr = rng.uniform(-0.07, 0.07, size=2), rng.normal(scale=0.05, size=2)
            f_meas, f_des = rng.uniform(0.0, 15.0, size=2)
        q = q + 1e-3 * v
        v = v + rng.normal(scale=1e-3, size=6)
        p = p + 1e-3 * vr
        f_meas = float(np.clip(f_meas + rng.normal(scale=0.02), 0.0, 15.0))
        sp = Setpoint(p=p, v=vr, a=np.zeros(2), force=float(f_des), t=k * 1e-3)
        yield RobotState(q, v, f_meas, None, k * 1e-3), sp


def _check_against_daqp(ctrl, out, daqp, counts) -> None:
    """Where the controller took the closed form, it equals DAQP's solution of the same QP
    to 1e-9 (relative); where it did not, DAQP's optimum sits on a q̈ or τ bound."""
    if not out.info["qp_status"] or out.info["relaxed"]:
        return
    nv = ctrl.nv
    ref = daqp.solve(ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub)
    assert ref.success
    if out.info["qp_status"] == CLOSED_FORM:
        counts["taken"] += 1
        x = ctrl.solution
        scale = max(1.0, float(np.abs(ref.x).max()))
        assert float(np.abs(x - ref.x).max()) <= 1e-9 * scale
        assert np.all(x >= ctrl.lb) and np.all(x <= ctrl.ub)
        np.testing.assert_allclose(ctrl.A_eq @ x, ctrl.b_eq, rtol=0, atol=1e-9)
    else:
        counts["handed_over"] += 1
        gap = np.minimum(ref.x - ctrl.lb, ctrl.ub - ref.x)[: 2 * nv]
        assert gap.min() <= 1e-6, "handed to ProxSuite although no q̈/τ bound is active"


def test_closed_form_is_exact_and_taken_only_without_active_bounds(robot, q_draw):
    """Random-walk ticks on an arm whose wrist saturates (bounds often active), then a
    closed loop pressing 8 N on the rigid-contact integrator (bounds rarely active)."""
    weak = _weak_wrist(robot)
    ctrl = kd.control.HybridForcePositionController(weak, dt=1e-3)
    daqp = QpSolversBackend(ctrl.layout.n, weak.nv, solver="daqp")
    counts = {"taken": 0, "handed_over": 0}
    for state, sp in _ticks(np.random.default_rng(5), q_draw, 1000):
        _check_against_daqp(ctrl, ctrl.step(state, sp), daqp, counts)
    assert counts["handed_over"] > 300, counts

    q0 = kd.control.start_posture(robot, xy=(-0.02, 0.01), height=0.005)
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3)
    sim = RigidContactSim(robot, q0)
    counts_loop = {"taken": 0, "handed_over": 0}
    for k in range(1500):
        t = k * 1e-3
        sp = Setpoint(p=np.array([-0.02, 0.01]), force=8.0, t=t)
        out = ctrl.step(RobotState(sim.q.copy(), sim.v.copy(), sim.force, None, t), sp)
        _check_against_daqp(ctrl, out, daqp, counts_loop)
        sim.step(out.tau)
    assert sim.force > 7.0  # it did press
    assert counts_loop["taken"] > 1000, counts_loop


class CountingBackend(ProxSuiteBackend):
    def __init__(self, n: int, nv: int) -> None:
        super().__init__(n, nv)
        self.calls = 0

    def solve(self, H, g, A, b, lb, ub):
        self.calls += 1
        return super().solve(H, g, A, b, lb, ub)


@pytest.mark.parametrize("closed_form", [True, False])
def test_backend_sees_only_the_qps_the_closed_form_leaves(robot, q_draw, closed_form):
    """With the closed form on, the backend is called exactly on the ticks reported as
    solved by it; with it off, on every tick. Torques agree to the backend's tolerance."""
    weak = _weak_wrist(robot)
    runs = {}
    for flag in (closed_form, not closed_form):
        backend = CountingBackend(13, weak.nv)
        ctrl = kd.control.HybridForcePositionController(
            weak, dt=1e-3, backend=backend, closed_form=flag
        )
        outs = [ctrl.step(s, sp) for s, sp in _ticks(np.random.default_rng(9), q_draw, 400)]
        runs[flag] = (backend.calls, outs)
    calls, outs = runs[closed_form]
    solved = [o for o in outs if o.info["qp_status"]]
    by_backend = sum(o.info["qp_status"] != CLOSED_FORM for o in solved)
    relaxed = sum(o.info["relaxed"] for o in solved)
    assert calls == by_backend + relaxed
    if not closed_form:
        assert by_backend == len(solved)
    other = runs[not closed_form][1]
    for a, b in zip(outs, other, strict=True):
        assert a.status is b.status
        np.testing.assert_allclose(a.tau, b.tau, rtol=0, atol=1e-5)


def test_closed_form_flag_must_be_a_bool(robot):
    with pytest.raises(ParameterError, match="closed_form"):
        kd.control.HybridForcePositionController(robot, closed_form="yes")  # type: ignore[arg-type]
