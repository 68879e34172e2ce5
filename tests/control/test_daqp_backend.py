"""DaqpBackend: one persistent daqp.Model, exact solutions, fast infeasibility verdicts."""

from __future__ import annotations

import numpy as np
import pytest
from random_ticks import random_tick

import kdtransfer as kd
from kdtransfer.control import ControllerStatus, RobotState, Setpoint
from kdtransfer.control.hybrid.solvers import DaqpBackend, QpSolversBackend


def test_controller_qps_match_qpsolvers_and_the_model_persists(robot, q_draw):
    """500 random ticks with DAQP solving every QP (closed form off): the solutions equal
    qpsolvers' DAQP (a separate call path and workspace) to 1e-9, satisfy the dynamics to
    1e-9 and the box to DAQP's primal tolerance. Random ticks are often infeasible (the rate
    box); the daqp.Model is still created once."""
    backend = DaqpBackend(13, robot.nv)
    ctrl = kd.control.HybridForcePositionController(
        robot, dt=1e-3, backend=backend, closed_form=False
    )
    other = QpSolversBackend(13, robot.nv, solver="daqp")
    rng = np.random.default_rng(21)
    models, compared, failures = set(), 0, 0
    for k in range(500):
        out = ctrl.step(*random_tick(rng, q_draw, k))
        assert np.all(np.abs(out.tau) <= robot.limits.torque)
        if not out.info["qp_status"] or out.info["relaxed"]:
            failures += out.info.get("relaxed", False)
            continue
        models.add(id(backend._model))
        x = ctrl.solution
        ref = other.solve(ctrl.H, ctrl.g, ctrl.A_eq, ctrl.b_eq, ctrl.lb, ctrl.ub)
        assert ref.success
        assert np.abs(x - ref.x).max() <= 1e-9 * max(1.0, np.abs(ref.x).max())
        np.testing.assert_allclose(ctrl.A_eq @ x, ctrl.b_eq, rtol=0, atol=1e-9)
        assert np.all(x >= ctrl.lb - 1e-9) and np.all(x <= ctrl.ub + 1e-9)
        compared += 1
    assert compared > 150 and failures > 0
    assert len(models) == 1


class StatusLog(DaqpBackend):
    def __init__(self, n: int, n_eq: int) -> None:
        super().__init__(n, n_eq)
        self.statuses: list[str] = []

    def solve(self, H, g, A, b, lb, ub):
        sol = super().solve(H, g, A, b, lb, ub)
        self.statuses.append(sol.status)
        return sol


@pytest.mark.parametrize("joint, room, speed", [(1, 0.02, 0.628), (2, 0.03, 0.628)])
def test_infeasible_qp_is_reported_and_the_relaxed_solve_takes_over(
    robot, q_draw, joint, room, speed
):
    """A joint moving fast towards its limit: stopping it needs more torque than the rate box
    allows. DAQP reports the QP infeasible, the relaxed re-solve succeeds (QP_RELAXED, τ
    within the torque and rate box) with the joint limits as soft bounds."""
    backend = StatusLog(13, robot.nv)
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3, backend=backend)
    sp = Setpoint(p=np.array([-0.05, 0.0]), t=0.0)
    first = ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.0), sp)
    q = q_draw.copy()
    q[joint] = robot.limits.position_upper[joint] - room
    v = np.zeros(6)
    v[joint] = speed
    before = len(backend.statuses)
    out = ctrl.step(RobotState(q, v, 0.0, None, 1e-3), Setpoint(p=np.array([-0.05, 0.0]), t=1e-3))
    assert backend.statuses[before:] == ["infeasible"]  # the relaxed problem is not its job
    assert out.status is ControllerStatus.QP_RELAXED and out.info["relaxed"]
    assert out.info["qp_status"].startswith("relaxed: soft joint limits")
    assert np.all(np.abs(out.tau) <= robot.limits.torque)
    assert np.all(np.abs(out.tau - first.tau) <= robot.limits.torque_rate * 1e-3 * (1 + 1e-12))


def test_infeasible_box_gives_infeasible_status_and_the_same_model_recovers():
    """Directly: x₀ = 1 by the equality but x₀ ≤ 0.5 by the box."""
    backend = DaqpBackend(2, 1)
    H, g = np.eye(2), np.zeros(2)
    A, b = np.array([[1.0, 0.0]]), np.array([1.0])
    sol = backend.solve(H, g, A, b, np.array([-1.0, -1.0]), np.array([0.5, 1.0]))
    assert not sol.success and sol.status == "infeasible"
    model = backend._model
    sol = backend.solve(H, g, A, b, np.array([-1.0, -1.0]), np.array([2.0, 1.0]))
    assert sol.success and sol.status == "solved"
    np.testing.assert_allclose(sol.x, [1.0, 0.0], atol=1e-12)
    assert backend._model is model  # no new setup after the failure
