"""Per-tick cost of per-axis selection: the default controller against the same controller with
an in-plane force axis (one WrenchTask row) and with a torque axis too (two rows).

One MuJoCo run of the 12 cm line at 8 N records the states and setpoints; each controller then
steps through all of them (consecutive ticks, ``reset()`` before each pass), the controllers
interleaved pass by pass. The table gives each one's step() p50/p99 over all passes pooled and
its p50 minus the default's, measured in the same process.

    python -m benchmarks.selection_tick [--passes 3] [--quick]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence

import numpy as np

import kdtransfer as kd
from benchmarks.common import Report, fmt, pct
from kdtransfer.control import (
    AxisSelection,
    HybridForcePositionController,
    RobotState,
    Setpoint,
    default_tasks,
)

DT = 1e-3
VARIANTS = {
    "default": None,
    "force along n̂ and ŷ (1 wrench row)": AxisSelection(force=("n", "y")),
    "+ torque about n̂ (2 wrench rows)": AxisSelection(force=("n", "y"), torque=("rn",)),
}


def recorded_ticks(duration: float) -> tuple[list[RobotState], list[Setpoint]]:
    """The states and setpoints of one closed-loop run of the default controller."""
    res = kd.sim.simulate(kd.sim.Scenario.line_drawing(8.0, duration=duration))
    states, setpoints = [], []
    for k in range(len(res.q)):
        f = float(res.measured_force[k])
        states.append(
            RobotState(
                q=np.array(res.q[k]),
                v=np.array(res.v[k]),
                force=f if np.isfinite(f) else 0.0,
                tangential=np.nan_to_num(np.array(res.measured_tangential[k])),
                t=k * DT,
            )
        )
        setpoints.append(
            Setpoint(
                p=np.nan_to_num(np.array(res.setpoint_p[k])),
                v=np.nan_to_num(np.array(res.setpoint_v[k])),
                a=np.zeros(2),
                force=float(np.nan_to_num(res.setpoint_force[k])),
                t=k * DT,
            )
        )
    return states, setpoints


def run(passes: int, duration: float) -> dict[str, np.ndarray]:
    robot = kd.robot.kinova_gen2()
    states, setpoints = recorded_ticks(duration)
    ctrls = {
        name: HybridForcePositionController(
            robot, DT, tasks=default_tasks(robot, DT, selection=sel)
        )
        for name, sel in VARIANTS.items()
    }
    times: dict[str, list[int]] = {name: [] for name in ctrls}
    clock = time.perf_counter_ns
    for _ in range(passes):
        for name, ctrl in ctrls.items():
            ctrl.reset()
            out = times[name]
            for st, sp in zip(states, setpoints, strict=True):
                t0 = clock()
                ctrl.step(st, sp)
                out.append(clock() - t0)
    return {name: np.asarray(t) / 1e3 for name, t in times.items()}


def main(argv: Sequence[str] | None = None) -> Report:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="a 1 s stroke, one pass")
    args = ap.parse_args(argv)
    passes, duration = (1, 1.0) if args.quick else (args.passes, 3.0)
    report = Report("selection_tick", "Per-axis selection: step() cost per tick", argv)
    times = run(passes, duration)
    base = float(np.median(times["default"]))
    rows = [
        [name, len(t), fmt(np.median(t)), fmt(pct(t, 99)), fmt(float(np.median(t)) - base, 2)]
        for name, t in times.items()
    ]
    report.table(
        f"step() over {passes} interleaved passes of consecutive ticks (µs)",
        ["controller", "ticks", "p50", "p99", "p50 − default p50"],
        rows,
    )
    report.write()
    return report


if __name__ == "__main__":
    main()
