"""Real-time factor of the closed-loop MuJoCo simulation (issue 7: target ≥ 10× at 1 kHz).

Usage:
    /work/venv/bin/python benchmarks/sim_rtf.py            # the nominal scenario, best of 3
    /work/venv/bin/python benchmarks/sim_rtf.py --quick    # a short stroke, one repetition

Rows, all measured in this process (best of ``--repeat`` runs; the machine is shared):

1. *physics only*: ``mj_step`` on the drawing scene with a held torque, no
   controller, no logging — the baseline every other row is compared with;
2. *runner + null controller*: ``kd.sim.simulate`` with a controller that returns one constant
   ``ControlOutput`` (the start posture's g(q)), i.e. the runner's own cost per tick: faults,
   the wrist sensor, reference table, command, logging, mat frames;
3. *runner + gravity hold*: the same with the cheapest sensible controller, g(q) + joint PD
   (one Pinocchio call and four in-place NumPy operations per tick);
4. *nominal 1 kHz*: ``Scenario.line_drawing(force=8.0)`` with the hybrid controller at 1 kHz;
5. *nominal 100 Hz*: the same with the controller at 100 Hz (zero-order hold of 10 steps).

The arm of rows 1–3 stays above the surface (no contacts): they time the loop, not contact.
RTF = simulated time / wall time of the loop (scene building and start-posture IK excluded).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
import kdtransfer as kd
from common import load_average, markdown_table
from kdtransfer.control.start_posture import start_posture
from kdtransfer.control.types import ControllerStatus, ControlOutput

TARGET_RTF = 10.0


class GravityHold:
    """g(q) + joint PD to the start posture: the cheapest sensible controller (no phases).

    τ_j = 30 (q_ref,j − q_j) − 3 v_j + g_j(q), N·m, in Python floats (cheaper than NumPy calls
    at size 6; the four lists all have nv entries, so zip needs no ``strict`` check), written
    into a reused buffer of a reused ``ControlOutput`` (the runner copies τ at once). g(q) comes
    straight from Pinocchio, without ``RobotModel.gravity``'s input checks (the runner hands
    over finite (nv,) states).
    """

    def __init__(self, robot: kd.robot.RobotModel, q_ref: np.ndarray, dt: float) -> None:
        self.model, self.data = robot.model, robot.model.createData()
        self.q_ref, self.dt = np.array(q_ref, dtype=float), dt
        self._q_ref = self.q_ref.tolist()
        self.tau = np.zeros(robot.nv)
        self._out = ControlOutput(self.tau, ControllerStatus.OK)

    def step(self, state, setpoint) -> ControlOutput:
        g = pin.computeGeneralizedGravity(self.model, self.data, state.q).tolist()
        self.tau[...] = [
            (r - q) * 30.0 - 3.0 * v + gj
            for r, q, v, gj in zip(self._q_ref, state.q.tolist(), state.v.tolist(), g, strict=False)
        ]
        return self._out


class NullController:
    """A constant torque (``tau``, N·m) every tick: what remains is the runner's own cost."""

    def __init__(self, tau: np.ndarray, dt: float) -> None:
        self.dt = dt
        self._out = ControlOutput(np.array(tau, dtype=float), ControllerStatus.OK)

    def step(self, state, setpoint) -> ControlOutput:
        return self._out


def physics_only(q0: np.ndarray, tau: np.ndarray, ticks: int) -> tuple[float, float]:
    """(simulated s, wall s) of bare MuJoCo stepping of the drawing scene."""
    m = kd.sim.build_scene().model
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    mujoco.mj_forward(m, d)
    start = time.perf_counter()
    d.ctrl[:] = tau
    for _ in range(ticks):
        mujoco.mj_step(m, d)
    return ticks * m.opt.timestep, time.perf_counter() - start


def best(runs: list[tuple[float, float]]) -> tuple[float, float]:
    return min(runs, key=lambda r: r[1] / r[0])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="short stroke, one repetition")
    parser.add_argument("--repeat", type=int, default=None, help="repetitions (best is kept)")
    args = parser.parse_args(argv)
    repeat = args.repeat or (1 if args.quick else 3)
    if args.quick:
        scn = kd.sim.Scenario.line_drawing(
            force=8.0, length=0.02, duration=0.3, start_height=0.003, settle_time=0.1
        )
    else:
        scn = kd.sim.Scenario.line_drawing(force=8.0)
    robot = kd.sim.default_robot()
    ref = scn.resolved_reference()
    q0 = start_posture(robot, xy=ref.p[0], height=scn.start_height)
    print(f"# Simulation real-time factor ({'quick' if args.quick else 'nominal scenario'})")
    print(load_average())

    rows = []
    results: dict[str, tuple[float, float]] = {}
    ticks_hint = 0
    nominal_ticks = []
    for rate in (1000.0, 100.0):
        s = scn.replace(controller_rate=rate)
        runs = []
        for _ in range(repeat):
            res = kd.sim.simulate(s, seed=0)
            runs.append((res.n_ticks * res.dt, res.wall_time))
            nominal_ticks.append(res.n_ticks)
        results[f"nominal {rate:g} Hz (hybrid controller)"] = best(runs)
    ticks_hint = max(nominal_ticks)
    g0 = robot.gravity(q0)
    for name, ctrl in (
        ("runner + null controller", NullController(g0, 1e-3)),
        ("runner + gravity hold", GravityHold(robot, q0, 1e-3)),
    ):
        runs = []
        for _ in range(repeat):
            res = kd.sim.simulate(scn, controller=ctrl, seed=0)
            runs.append((res.n_ticks * res.dt, res.wall_time))
        results[name] = best(runs)
    results["physics only (MuJoCo)"] = best(
        [physics_only(q0, g0, ticks_hint) for _ in range(repeat)]
    )

    base_us = results["physics only (MuJoCo)"][1] / results["physics only (MuJoCo)"][0] * 1e3
    order = [
        "physics only (MuJoCo)",
        "runner + null controller",
        "runner + gravity hold",
        "nominal 1000 Hz (hybrid controller)",
        "nominal 100 Hz (hybrid controller)",
    ]
    for name in order:
        sim_s, wall_s = results[name]
        us = wall_s / sim_s * 1e3  # per 1 ms physics step
        rows.append(
            [
                name,
                f"{sim_s:.3f}",
                f"{wall_s:.4f}",
                f"{sim_s / wall_s:.2f}",
                f"{us:.1f}",
                f"{us / base_us:.2f}",
            ]
        )
    headers = ["configuration", "sim s", "wall s", "RTF ×", "µs / physics step", "× physics only"]
    print()
    print(markdown_table(headers, rows))
    rtf = results["nominal 1000 Hz (hybrid controller)"]
    value = rtf[0] / rtf[1]
    verdict = "met" if value >= TARGET_RTF else "NOT met"
    print(f"\nnominal 1 kHz: RTF = {value:.2f}× (target ≥ {TARGET_RTF:g}×): {verdict}")
    if not math.isfinite(value):
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
