"""Add a task of your own: hold the elbow swivel of a 7-joint arm (Franka Panda) while drawing.

A :class:`kd.control.JointTask` asks for rows A q̈ = q̈* on the joint accelerations; here one
row on joint j with a PD law

    q̈_j* = Kp (q_ref − q_j) − Kd q̇_j        (rad/s²),   cost  w (q̈_j − q̈_j*)²

added to the default tasks. The tip tasks use 5 of the Panda's 7 degrees of freedom (the
plane 2, the normal 1, the pen axis 2), so a weight w well below the tip tasks' 1.0 moves the
elbow within the remaining two, with the stroke left to the tip tasks (on the 6-joint Gen2 only
the rotation about the pen axis is left, and an elbow task would compete with the stroke). The
script draws the 12 cm line twice in MuJoCo, with the default tasks and with the extra task,
and prints how far the elbow strays from its starting angle.

    python examples/elbow_posture_task.py [--duration 3] [--weight 0.1]
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

import kdtransfer as kd
from kdtransfer.control import JointTask, default_tasks
from kdtransfer.control.contracts.parameters import check_gain

ELBOW = 2  # the Panda's third joint: the upper-arm roll that swivels the elbow


class JointPDTask(JointTask):
    """q̈_j* = Kp (q_ref − q_j) − Kd q̇_j on one joint ``joint`` (index into q̈)."""

    rows = 1

    def __init__(self, joint: int, q_ref: float, kp: float, kd: float, weight: float) -> None:
        super().__init__(weight, {"kp": 1, "kd": 1, "q_ref": 1})
        self.joint = int(joint)  # structural: a different joint is a different kernel
        self.set("kp", check_gain("kp", kp))
        self.set("kd", check_gain("kd", kd))
        self.set("q_ref", q_ref)

    def error_expression(self, s, p: Mapping[str, ca.SX]) -> ca.SX:
        return p["q_ref"] - s.q[self.joint]

    def expressions(self, s, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        A = ca.SX.zeros(1, s.nv)
        A[0, self.joint] = 1.0
        j = self.joint
        return A, p["kp"] * (p["q_ref"] - s.q[j]) - p["kd"] * s.v[j]


def run(duration: float = 3.0, weight: float = 0.1) -> dict[str, dict[str, float]]:
    """Draw the line with the default tasks and with the elbow task; per run the elbow's
    largest deviation from its start (rad), the force and path RMSE over the stroke."""
    robot = kd.robot.panda()
    scenario = kd.sim.Scenario.line_drawing(force=5.0, duration=duration, robot=robot)
    dt = 1.0 / scenario.controller_rate
    out: dict[str, dict[str, float]] = {}
    q_start = 0.0
    for label, extra in (("default tasks", False), ("+ elbow task", True)):
        tasks = default_tasks(robot, dt)
        if extra:  # hold the elbow at the angle the stroke starts from
            tasks.append(JointPDTask(ELBOW, q_start, 25.0, 10.0, weight))
        ctrl = kd.control.HybridForcePositionController(robot, dt, tasks=tasks)
        result = kd.sim.simulate(scenario, controller=ctrl, robot=robot)
        q = np.asarray(result.q)
        q_start = float(q[0, ELBOW])
        out[label] = {
            "elbow_deviation_rad": float(np.max(np.abs(q[:, ELBOW] - q[0, ELBOW]))),
            "force_rel_rmse": float(result.metrics["force_rel_rmse"]),
            "path_rmse_mm": 1e3 * float(result.metrics["path_rmse"]),
        }
    return out


def main(argv: Sequence[str] | None = None) -> dict[str, dict[str, float]]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--weight", type=float, default=0.1)
    args = ap.parse_args(argv)
    res = run(args.duration, args.weight)
    for label, m in res.items():
        print(
            f"{label:14s}  elbow deviation {m['elbow_deviation_rad']:.4f} rad   "
            f"force rel. RMSE {100 * m['force_rel_rmse']:.2f} %   path RMSE "
            f"{m['path_rmse_mm']:.3f} mm"
        )
    return res


if __name__ == "__main__":
    main()
