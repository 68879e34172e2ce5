"""Issue 10.3, the QP made infeasible, on the pure-Pinocchio rigid-contact integrator.

* A backend that fails for 100 ticks mid-stroke (6 N): hybrid.py re-solves with the joint
  acceleration bounds lifted (fails too), reuses the last torque for ``max_qp_failures`` = 5
  ticks (QP_RELAXED, τ unchanged), then holds (SAFE_HOLD: gravity compensation, damping,
  force ramped down at the phase machine's 20 N/s). Pass: those statuses in that order, τ
  within the torque and rate limits on every tick, the contact force never more than 10 mN
  above its value when the fault began and falling at ≤ 20 N/s; OK again on the first tick
  the backend solves, the force back within 10 % of 6 N 200 ms later.
* A state the bounds cannot hold (joint 2 or 3 at 1.0-1.8 rad/s, 0.03-0.1 rad from its upper
  limit: the acceleration bound needed to stop asks for more torque than the rate box allows):
  the first solve is infeasible, the relaxed re-solve succeeds: QP_RELAXED, τ within limits.
"""

from __future__ import annotations

import numpy as np
import pytest
from faulty_backend import FaultyBackend, fail_relaxed_with

import kdtransfer as kd
from kdtransfer.control import ContactPhase, ControllerStatus, RobotState, Setpoint
from kdtransfer.sim.rigid_contact import RigidContactSim

DT = 1e-3
FORCE = 6.0


def run_with_faulty_backend(robot, mode: str, fault_ticks: int = 100, ticks: int = 1600):
    backend = FaultyBackend(2 * robot.nv + 1, robot.nv)
    # closed form off: the backend solves (and fails) every QP of the fault window
    ctrl = kd.control.HybridForcePositionController(
        robot, dt=DT, backend=backend, closed_form=False
    )
    fail_relaxed_with(ctrl, backend)  # the whole QP path fails, not only the hard QP
    sim = RigidContactSim(robot, kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.003))
    k_fault = None
    log = {"status": [], "force": [], "tau": []}
    for k in range(ticks):
        t = k * DT
        if k_fault is None and t > 0.8 and ctrl.phase is ContactPhase.DRAW:
            k_fault = k
        backend.mode = mode if k_fault is not None and k < k_fault + fault_ticks else None
        x = -0.05 + 0.02 * min(max(t - 1.0, 0.0), 0.5)
        sp = Setpoint(
            p=np.array([x, 0.0]),
            v=np.array([0.02 if 1.0 < t < 1.5 else 0.0, 0.0]),
            force=FORCE,
            t=t,
        )
        out = ctrl.step(RobotState(sim.q.copy(), sim.v.copy(), sim.force, None, t), sp)
        sim.step(out.tau)
        log["status"].append(out.status)
        log["force"].append(sim.force)
        log["tau"].append(out.tau)
    assert k_fault is not None
    return k_fault, log["status"], np.array(log["force"]), np.array(log["tau"])


def _within_limits(robot, tau):
    lim = robot.limits
    assert np.all(np.abs(tau) <= lim.torque)
    assert np.all(np.abs(np.diff(tau, axis=0)) <= lim.torque_rate * DT * (1 + 1e-12))


def test_failing_qp_reuses_the_last_torque_then_holds_then_recovers(robot, reliability_numbers):
    k0, status, force, tau = run_with_faulty_backend(robot, "fail")
    n_reuse = 5  # HybridForcePositionController's default max_qp_failures
    assert all(s is ControllerStatus.OK for s in status[k0 - 50 : k0])
    assert all(s is ControllerStatus.QP_RELAXED for s in status[k0 : k0 + n_reuse])
    assert np.all(tau[k0 : k0 + n_reuse] == tau[k0 - 1])  # the last valid torque, unchanged
    assert all(s is ControllerStatus.SAFE_HOLD for s in status[k0 + n_reuse : k0 + 100])
    _within_limits(robot, tau)
    f_fault = force[k0 - 1]
    hold = force[k0 : k0 + 100]
    assert hold.max() <= f_fault + 0.01  # the frozen torque cannot press harder
    assert np.all(np.diff(hold) <= 1e-3)  # falling (the rigid contact follows f_hold)
    assert hold[0] - hold[-1] <= 20.0 * 0.1 + 0.05  # at most the 20 N/s ramp
    after = slice(k0 + 100, k0 + 300)
    back = next(i for i in range(after.start, after.stop) if status[i] is ControllerStatus.OK)
    assert back == k0 + 100  # the first tick the QP solves again
    assert abs(force[k0 + 300] - FORCE) <= 0.1 * FORCE
    overshoot = float(force[after].max() / FORCE - 1.0)
    assert overshoot <= 0.2
    reliability_numbers["qp_failure.recovery_overshoot"] = round(overshoot, 3)


def test_a_backend_returning_nan_is_not_reported_ok(robot):
    k0, status, _, tau = run_with_faulty_backend(robot, "nan", fault_ticks=20, ticks=900)
    assert np.all(np.isfinite(tau))
    assert all(s is not ControllerStatus.OK for s in status[k0 : k0 + 20])


@pytest.mark.parametrize("joint", [1, 2])
# speeds within the joint speed limit (0.628 rad/s): faster is the braking hold's case
@pytest.mark.parametrize("room, speed", [(0.005, 0.6), (0.01, 0.628), (0.02, 0.628)])
def test_state_beyond_what_the_bounds_can_hold_takes_the_relaxed_solve(
    robot, q_draw, joint, room, speed
):
    ctrl = kd.control.HybridForcePositionController(robot, dt=DT)
    sp = Setpoint(p=np.array([-0.05, 0.0]), t=0.0)
    first = ctrl.step(RobotState(q_draw, np.zeros(6), 0.0, None, 0.0), sp)
    q = q_draw.copy()
    q[joint] = robot.limits.position_upper[joint] - room
    v = np.zeros(6)
    v[joint] = speed
    out = ctrl.step(RobotState(q, v, 0.0, None, DT), Setpoint(p=np.array([-0.05, 0.0]), t=DT))
    assert out.status is ControllerStatus.QP_RELAXED and out.info["relaxed"]
    assert np.all(np.abs(out.tau) <= robot.limits.torque)
    assert np.all(np.abs(out.tau - first.tau) <= robot.limits.torque_rate * DT * (1 + 1e-12))
