"""A tip task of your own: turn the pen about its own axis on a whiteboard, and hold it there.

The default tasks leave the rotation about the pen axis to the posture task (a chisel-tip
marker draws a line whose width depends on it). This :class:`kd.control.TipTask` asks for it:
with z_t the pen axis and x_t the tip frame's x axis (world), d the wanted direction of x_t
(world) and d⊥ = d − (d·z_t) z_t its part across the pen, the yaw error is the rotation about
z_t from x_t to d⊥,

    e = (x_t × d̂⊥) · z_t = sin ψ           (rad, small ψ),
    α_z* = Kp sat(e) − Kd z_tᵀ ω            (rad/s²),   row S = [0ᵀ  z_tᵀ] of the tip's
                                                        spatial acceleration [a; α]

with ω the tip's angular velocity and sat(e) = e · e_max / max(|e|, e_max) (``max_error``, as
the built-in pen-axis task): a far target is turned towards at about Kp e_max / Kd rad/s. A
task of your own should bound its demand like this: the joint speeds stay within their limits
either way (the controller's speed bound knows the torque-rate box), but an unbounded demand
spends the torque box on itself. The script draws a 12 cm line on a vertical whiteboard with
the Gen2 twice: with the default tasks, and with the pen-yaw task asking for x_t turned by
``--turn`` degrees about the pen axis from where it starts; it prints the yaw error at the
end of the stroke and the force and path errors.

    python examples/whiteboard_pen_yaw.py [--duration 3] [--turn 20]
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

import kdtransfer as kd
from kdtransfer.control import TipTask, default_tasks
from kdtransfer.control.contracts.parameters import check_gain

BOARD = ((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))  # a whiteboard: point (m) and outward normal


class PenYawTask(TipTask):
    """Rotation about the pen axis towards the world direction ``direction`` (unit 3-vector)."""

    rows = 1

    def __init__(
        self,
        direction: Sequence[float],
        kp: float,
        kd: float,
        weight: float,
        max_error: float = 0.03,
    ) -> None:
        super().__init__(weight, {"kp": 1, "kd": 1, "direction": 3, "max_error": 1})
        self.set("kp", check_gain("kp_yaw", kp))
        self.set("kd", check_gain("kd_yaw", kd))
        self.set("max_error", check_gain("max_error_yaw", max_error, 1e-4, 1.0))
        self.set("direction", np.asarray(direction, float) / np.linalg.norm(direction))

    def error_expression(self, s, p: Mapping[str, ca.SX]) -> ca.SX:
        x_t, z_t, d = s.R[:, 0], s.R[:, 2], p["direction"]
        d_perp = d - ca.dot(d, z_t) * z_t
        d_perp = d_perp / ca.fmax(ca.norm_2(d_perp), 1e-9)
        return ca.dot(ca.cross(x_t, d_perp), z_t)

    def expressions(self, s, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        z_t = s.R[:, 2]
        e = self.error_expression(s, p)
        e_sat = e * (p["max_error"] / ca.fmax(ca.fabs(e), p["max_error"]))  # bounded demand
        a_star = p["kp"] * e_sat - p["kd"] * ca.dot(z_t, s.omega)
        return ca.horzcat(ca.SX.zeros(1, 3), z_t.T), a_star


def yaw_error_deg(R: np.ndarray, direction: np.ndarray) -> float:
    """ψ (deg) from the tip frame's x axis to ``direction`` about the pen axis."""
    x_t, z_t = R[:, 0], R[:, 2]
    d = direction - (direction @ z_t) * z_t
    d /= np.linalg.norm(d)
    return math.degrees(math.atan2(np.cross(x_t, d) @ z_t, x_t @ d))


def run(duration: float = 3.0, turn_deg: float = 20.0) -> dict[str, dict[str, float]]:
    """Per run: the yaw error at the end (deg), force rel. RMSE, path RMSE (mm)."""
    robot = kd.robot.kinova_gen2()
    board = kd.control.SurfaceFrame.from_normal(*BOARD)
    scenario = kd.sim.Scenario.line_drawing(force=5.0, duration=duration, surface=board)
    dt = 1.0 / scenario.controller_rate
    c, s = math.cos(math.radians(turn_deg)), math.sin(math.radians(turn_deg))
    wanted = np.zeros(3)
    out: dict[str, dict[str, float]] = {}
    for label, extra in (("default tasks", False), ("+ pen-yaw task", True)):
        tasks = default_tasks(robot, dt)
        if extra:  # x_t turned by turn_deg about the pen axis from where the stroke starts
            tasks.append(PenYawTask(wanted, 100.0, 20.0, 0.3))
        ctrl = kd.control.HybridForcePositionController(robot, dt, surface=board, tasks=tasks)
        result = kd.sim.simulate(scenario, controller=ctrl)
        if not extra:
            R0 = np.asarray(result.tip_rot)[0]
            wanted = c * R0[:, 0] + s * R0[:, 1]
        out[label] = {
            "yaw_error_deg": yaw_error_deg(np.asarray(result.tip_rot)[-1], wanted),
            "force_rel_rmse": float(result.metrics["force_rel_rmse"]),
            "path_rmse_mm": 1e3 * float(result.metrics["path_rmse"]),
        }
    return out


def main(argv: Sequence[str] | None = None) -> dict[str, dict[str, float]]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--turn", type=float, default=20.0)
    args = ap.parse_args(argv)
    res = run(args.duration, args.turn)
    for label, m in res.items():
        print(
            f"{label:15s}  yaw error at the end {m['yaw_error_deg']:+.2f}°   force rel. RMSE "
            f"{100 * m['force_rel_rmse']:.2f} %   path RMSE {m['path_rmse_mm']:.3f} mm"
        )
    return res


if __name__ == "__main__":
    main()
