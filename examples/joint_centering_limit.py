"""Add a limit of your own: keep one joint within a band around where the stroke starts.

A :class:`kd.control.Limit` gives bounds on one block of the QP's decision vector
x = [q̈, τ, f_n]; the kernel intersects them with the built-in ones. This one narrows joint j's
position range to [q_c − δ, q_c + δ] and turns it into joint-acceleration bounds with the same
discrete-time law as the built-in joint limit (:class:`kd.control.JointLimit`: position,
velocity and braking-viability bounds at the control period), so the band holds on every tick.
q̈ bounds of a user limit are soft in the controller's relaxed problem, like the built-in
position bounds; the built-in speed band stays hard there.

On the Gen2 the 12 cm line turns the base joint (joint 1) by a few mrad. With a band of
±2 mrad the base stays inside it and the arm's one redundant degree of freedom (the rotation
about the pen axis) takes over; the script prints both runs, the ticks the controller flagged
``TRACKING_DEGRADED`` and the largest joint speed over its limit. A band the stroke cannot be
drawn within (e.g. the elbow held to less than its swing) makes the QP infeasible where the
torque box cannot hold it; the relaxed problem then lets the band yield and keeps the joint
speed limits (the kernel also moves a user limit into the speed band), but stopping a joint
mid-stroke can press the pen harder than asked: keep a user limit within what the task set
can satisfy.

    python examples/joint_centering_limit.py [--duration 3] [--band 0.002]
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence

import casadi as ca
import numpy as np

import kdtransfer as kd
from kdtransfer.control import ControlFlag, JointLimit, Limit, default_limits

JOINT = 0  # the Gen2's base joint


class JointBandLimit(Limit):
    """Joint ``joint`` within [centre − band, centre + band] (rad); the other joints free."""

    block = "qdd"

    def __init__(
        self, robot: kd.robot.RobotModel, joint: int, centre: float, band: float, dt: float
    ) -> None:
        nv = robot.nv
        super().__init__({"q_lo": nv, "q_hi": nv, "v_max": nv, "braking": 1, "dt": 1})
        lo = np.full(nv, -1e3)  # far outside any reach: no bound on the other joints
        hi = np.full(nv, 1e3)
        lo[joint], hi[joint] = centre - band, centre + band
        self.set("q_lo", lo)
        self.set("q_hi", hi)
        self.set("v_max", robot.limits.velocity)
        self.set("braking", 8.0)  # rad/s², the built-in joint limit's ā
        self.set("dt", dt)

    def bounds(self, s, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return JointLimit.expressions(s.q, s.v, p)  # the built-in discrete-time law


def run(duration: float = 3.0, band: float = 0.002) -> dict[str, dict[str, float]]:
    """Per run: the joint's largest excursion beyond the band (rad, 0 inside), the ticks
    flagged TRACKING_DEGRADED, the draw completion and the path RMSE (mm)."""
    robot = kd.robot.kinova_gen2()
    scenario = kd.sim.Scenario.line_drawing(force=8.0, duration=duration)
    dt = 1.0 / scenario.controller_rate
    out: dict[str, dict[str, float]] = {}
    centre = None
    for label in ("default limits", "+ band limit"):
        limits = default_limits(robot, dt)
        if centre is not None:
            limits.append(JointBandLimit(robot, JOINT, centre, band, dt))
        ctrl = kd.control.HybridForcePositionController(robot, dt, limits=limits)
        result = kd.sim.simulate(scenario, controller=ctrl)
        q = np.asarray(result.q)[:, JOINT]
        if centre is None:
            centre = float(q[0])
        beyond = np.maximum(np.abs(q - centre) - band, 0.0)
        degraded = sum(bool(int(f) & int(ControlFlag.TRACKING_DEGRADED)) for f in result.flags)
        out[label] = {
            "beyond_band_rad": float(beyond.max()),
            "degraded_ticks": float(degraded),
            "draw_completion": float(result.metrics["draw_completion"]),
            "path_rmse_mm": 1e3 * float(result.metrics["path_rmse"]),
            "speed_over_limit": float(np.max(np.abs(result.v) / robot.limits.velocity)),
        }
    return out


def main(argv: Sequence[str] | None = None) -> dict[str, dict[str, float]]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--band", type=float, default=0.002)
    args = ap.parse_args(argv)
    res = run(args.duration, args.band)
    for label, m in res.items():
        print(
            f"{label:15s}  beyond the band {m['beyond_band_rad']:.4f} rad   TRACKING_DEGRADED "
            f"ticks {m['degraded_ticks']:.0f}   drawn {100 * m['draw_completion']:.0f} %   "
            f"path RMSE {m['path_rmse_mm']:.2f} mm   max |v|/limit {m['speed_over_limit']:.2f}"
        )
    return res


if __name__ == "__main__":
    main()
