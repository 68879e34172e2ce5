"""Seeded closed loops whose torque trajectories the determinism tests compare bit for bit.

Run as a script (``python determinism_loops.py rigid|sim SEED OUT.npy``) it writes the torque
trajectory of one loop to OUT.npy, so a fresh interpreter can be compared with the test's own.
"""

from __future__ import annotations

import sys

import numpy as np

import kdtransfer as kd
from kdtransfer.control import RobotState, Setpoint

DT = 1e-3
NOISE_N = 0.05  # std of the force-sensor noise, N


class RigidLoop:
    """Approach, press 6 N and draw 3 cm along x on the pure-Pinocchio rigid-contact integrator,
    with seeded Gaussian noise on the measured force; :meth:`tick` advances one period."""

    def __init__(self, seed: int, ctrl=None, robot=None) -> None:
        from kdtransfer.sim.rigid_contact import RigidContactSim

        self.robot = robot or kd.robot.kinova_gen2()
        q0 = kd.control.start_posture(self.robot, xy=(-0.05, 0.0), height=0.003)
        self.ctrl = ctrl or kd.control.HybridForcePositionController(self.robot, dt=DT)
        self.sim = RigidContactSim(self.robot, q0, dt=DT)
        self.rng = np.random.default_rng(seed)
        self.k = 0
        self.phases: set[str] = set()

    def tick(self) -> np.ndarray:
        t = self.k * DT
        self.k += 1
        s = min(max((t - 0.4) / 0.6, 0.0), 1.0)
        x = -0.05 + 0.03 * (3 * s**2 - 2 * s**3)
        vx = 0.03 * (6 * s - 6 * s**2) / 0.6
        sp = Setpoint(p=np.array([x, 0.0]), v=np.array([vx, 0.0]), force=6.0, t=t)
        sim = self.sim
        f = sim.force + self.rng.normal(0.0, NOISE_N)
        out = self.ctrl.step(RobotState(sim.q.copy(), sim.v.copy(), f, None, t), sp)
        sim.step(out.tau)
        self.phases.add(self.ctrl.phase.value)
        return out.tau


def rigid_loop(seed: int, ticks: int = 1200, ctrl=None, robot=None) -> np.ndarray:
    """τ (ticks, nv) of a :class:`RigidLoop`."""
    loop = RigidLoop(seed, ctrl, robot)
    return np.array([loop.tick() for _ in range(ticks)])


def sim_scenario():
    """A short MuJoCo stroke (wrist sensor noise is seeded by ``simulate``)."""
    from kdtransfer.sim import Scenario

    return Scenario.line_drawing(
        force=5.0, length=0.02, duration=0.4, start_height=0.003, settle_time=0.1
    )


def sim_loop(seed: int) -> np.ndarray:
    from kdtransfer.sim import simulate

    return simulate(sim_scenario(), seed=seed).tau


if __name__ == "__main__":
    kind, seed, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
    np.save(out, rigid_loop(seed) if kind == "rigid" else sim_loop(seed))
