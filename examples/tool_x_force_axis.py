"""A force axis along the tool's x: press with the tip frame's x axis, and push sideways too.

Many tool and sensor frames point x, not z, out of the tool. Here the Gen2's pen gets such a
frame (``kd.robot.PenTool(tool_axis="x")``: the same pen, its tip frame relabelled so that x runs
along it). The robot carries the axis (``robot.tool_axis``): the start posture, the simulated
pen and the controller's tool-axis task press with the tip's x axis, and
:class:`kd.control.AxisSelection` makes it explicit (``tool_axis="x"``) — a configuration, not
new code. The script draws the 12 cm line at 5 N and prints how closely the tip x axis followed
−n̂ (the angle between them), with the force and path errors.

The second run selects force per axis: the normal and the surface's y axis are
force-controlled, x follows the path (``AxisSelection(force=("n", "y"))``), and the tool pushes
along +ŷ with ``--side-force`` N on the wrist F/T's tangential reading
(:class:`kd.control.WrenchTask`), while the stroke is a short one (``--side-length``, m) so that
the pen rests on the paper: sliding friction would cap the sideways force at μ f_n along the
direction of slip. It prints the mean sideways force measured in DRAW and how far the pen crept
sideways (the in-plane task takes a force axis back beyond ``release_band``, 2 cm).

    python examples/tool_x_force_axis.py [--duration 3] [--side-force 1.5] [--side-length 0.002]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

import kdtransfer as kd
from kdtransfer.control import AxisSelection, HybridForcePositionController, default_tasks
from kdtransfer.sim.result import PHASE_CODE


def _draw_ticks(result: kd.sim.TrialResult) -> np.ndarray:
    """A boolean mask of the ticks in the DRAW phase."""
    return np.asarray(result.phase) == PHASE_CODE[kd.control.ContactPhase.DRAW]


def _axis_angle_deg(result: kd.sim.TrialResult, axis: int) -> float:
    """Largest angle (deg) in DRAW between the tip's ``axis`` and −n̂ of the surface."""
    rot = np.asarray(result.tip_rot)
    draw = _draw_ticks(result)
    n = result.surface.normal
    cos = np.clip(-(rot[:, :, axis] @ n), -1.0, 1.0)
    return float(np.degrees(np.arccos(cos[draw])).max()) if draw.any() else float("nan")


def run(duration: float = 3.0, side_force: float = 1.5, side_length: float = 0.002) -> dict:
    """{"tool x presses": {...}, "+ sideways force": {...}} metrics of the two runs."""
    robot = kd.robot.kinova_gen2(kd.robot.PenTool(tool_axis="x"))
    dt = 1e-3
    out: dict[str, dict[str, float]] = {}
    selection = AxisSelection(tool_axis="x")
    ctrl = HybridForcePositionController(
        robot, dt, tasks=default_tasks(robot, dt, selection=selection)
    )
    # the scene simulates this robot (its pen frame is recorded in TrialResult.tip_rot)
    scenario = kd.sim.Scenario.line_drawing(5.0, duration=duration, robot=robot)
    res = kd.sim.simulate(scenario, controller=ctrl)
    out["tool x presses"] = {
        "axis_angle_deg": _axis_angle_deg(res, 0),
        "draw_completion": float(res.metrics["draw_completion"]),
        "force_rel_rmse": float(res.metrics["force_rel_rmse"]),
        "path_rmse_mm": 1e3 * float(res.metrics["path_rmse"]),
    }
    # the sideways push: environment's force on the tool along ŷ is −side_force
    side = AxisSelection(force=("n", "y"), tool_axis="x", wrench_ref=(0, -side_force, 0, 0, 0, 0))
    ctrl = HybridForcePositionController(robot, dt, tasks=default_tasks(robot, dt, selection=side))
    scenario = kd.sim.Scenario.line_drawing(8.0, length=side_length, duration=duration, robot=robot)
    res = kd.sim.simulate(scenario, controller=ctrl)
    draw = _draw_ticks(res)
    tangential = np.asarray(res.measured_tangential)[draw]
    side_y = [res.surface.to_surface(p)[1] for p in np.asarray(res.tip_pos)[draw]]
    out["+ sideways force"] = {
        "side_force_n": float(-np.mean(tangential[:, 1])) if draw.any() else float("nan"),
        "side_travel_mm": 1e3 * float(np.ptp(side_y)) if draw.any() else float("nan"),
        "draw_completion": float(res.metrics["draw_completion"]),
        "force_rel_rmse": float(res.metrics["force_rel_rmse"]),
        "axis_angle_deg": _axis_angle_deg(res, 0),
    }
    return out


def main(argv: Sequence[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--side-force", type=float, default=1.5)
    ap.add_argument("--side-length", type=float, default=0.002)
    args = ap.parse_args(argv)
    res = run(args.duration, args.side_force, args.side_length)
    for label, m in res.items():
        print(f"{label:17s}  " + "   ".join(f"{k} {v:.3g}" for k, v in m.items()))
    return res


if __name__ == "__main__":
    main()
