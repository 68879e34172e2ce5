"""What the rate-aware joint-speed bound costs per tick, against the one-tick bound.

Usage:
    python -m benchmarks.speed_bound_cost            # 5 passes of the recorded run
    python -m benchmarks.speed_bound_cost --quick    # 2 passes, shorter run

A nominal drawing run of the Gen2 (``benchmarks.common.drawing_run``: approach, press 8 N,
10 cm line, release) is recorded in closed loop on the rigid-contact plant and replayed, in
order, through two controllers that differ only in the joint limit's speed bound:

* ``one-tick`` (the baseline): q̈ ≤ (v̄ − v)/dt, the bound before the torque-rate box was
  taken into account (a :class:`JointLimit` whose kernel expression omits the reversal rate);
* ``rate-aware`` (as shipped): the bound of ``control/hybrid/limits/speed_bound.py``.

The two are interleaved pass by pass; each statistic pools all ticks of all passes. Two
timings per controller: the compiled tick kernel alone (``kernel.eval_tick`` on the loaded
inputs of each recorded tick) and the whole ``step``. The table gives medians, p99, and the
ratio rate-aware / one-tick in the same process, with the load average.
"""

from __future__ import annotations

import argparse
import gc
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import casadi as ca
import numpy as np
import pinocchio as pin

import kdtransfer as kd
from benchmarks.common import Report, drawing_run, fmt, nominal_length, pct
from kdtransfer.control import HybridForcePositionController, default_limits
from kdtransfer.control.hybrid.limits import JointLimit

NAME = "speed_bound_cost"


class OneTickJointLimit(JointLimit):
    """The joint limit with the one-tick speed bound (no reversal rate in the kernel)."""

    def bounds(self, s, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return self.expressions(s.q, s.v, p)


def controllers(robot: kd.robot.RobotModel, dt: float) -> dict[str, HybridForcePositionController]:
    base = [
        OneTickJointLimit(robot.limits, dt) if isinstance(lim, JointLimit) else lim
        for lim in default_limits(robot, dt)
    ]
    return {
        "one-tick": HybridForcePositionController(robot, dt, limits=base),
        "rate-aware": HybridForcePositionController(robot, dt),
    }


def time_kernel(ctrl: HybridForcePositionController, run) -> np.ndarray:
    """µs of ``kernel.eval_tick`` per recorded tick (the inputs loaded first, not timed)."""
    ctrl.reset()
    out = np.empty(len(run.states))
    clock, ev = time.perf_counter, ctrl.kernel.eval_tick
    for k, (st, sp) in enumerate(zip(run.states, run.setpoints, strict=True)):
        loaded = ctrl.kernel.load(st, sp)
        if isinstance(loaded, str):
            out[k] = np.nan
            continue
        pin.computeAllTerms(ctrl.robot.model, ctrl.robot.data, loaded[0], loaded[1])
        t0 = clock()
        ev()
        out[k] = (clock() - t0) * 1e6
    return out


def time_step(ctrl: HybridForcePositionController, run) -> np.ndarray:
    ctrl.reset()
    out = np.empty(len(run.states))
    clock, step = time.perf_counter, ctrl.step
    for k, (st, sp) in enumerate(zip(run.states, run.setpoints, strict=True)):
        t0 = clock()
        step(st, sp)
        out[k] = (clock() - t0) * 1e6
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--reps", type=int, default=None)
    ap.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    args = ap.parse_args(argv)
    reps = args.reps or (2 if args.quick else 5)
    ticks, _ = nominal_length(args.quick)
    robot = kd.robot.kinova_gen2()
    dt = 1e-3
    recorder = HybridForcePositionController(robot, dt)
    q0 = kd.control.start_posture(robot, recorder.surface)
    run = drawing_run(robot, q0, recorder, ticks=ticks)
    ctrls = controllers(robot, dt)
    kernel: dict[str, list[np.ndarray]] = {k: [] for k in ctrls}
    step: dict[str, list[np.ndarray]] = {k: [] for k in ctrls}
    gc.disable()
    try:
        for _ in range(reps):
            for name, ctrl in ctrls.items():
                kernel[name].append(time_kernel(ctrl, run))
                step[name].append(time_step(ctrl, run))
    finally:
        gc.enable()
    rows = []
    med: dict[tuple[str, str], float] = {}
    for what, table in (("tick kernel", kernel), ("step()", step)):
        for name in ctrls:
            x = np.concatenate(table[name])
            x = x[np.isfinite(x)]
            med[what, name] = float(np.median(x))
            rows.append([what, name, fmt(float(np.median(x)), 2), fmt(pct(x, 99), 2)])
    for what in ("tick kernel", "step()"):
        ratio = med[what, "rate-aware"] / med[what, "one-tick"]
        diff = med[what, "rate-aware"] - med[what, "one-tick"]
        rows.append([what, "rate-aware / one-tick", f"{ratio:.3f}× ({diff:+.2f} µs)", ""])
    rep = Report(NAME, "Rate-aware joint-speed bound: tick cost", argv)
    rep.table(
        f"{reps} interleaved passes of {ticks} consecutive ticks, 1 kHz",
        ["timing", "controller", "median µs", "p99 µs"],
        rows,
    )
    rep.write(None if args.out is None else Path(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
