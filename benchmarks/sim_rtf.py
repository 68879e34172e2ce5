"""Real-time factor of the closed-loop MuJoCo simulation (issue 7: target ≥ 10× at 1 kHz).

Usage:
    python -m benchmarks.sim_rtf            # the nominal scenario, best of 3
    python -m benchmarks.sim_rtf --quick    # a short stroke, one repetition

Rows, all measured in this process (best of ``--repeat`` runs; the machine is shared):

1. *physics only (MuJoCo)*: ``mj_step`` on the drawing scene with a held torque, no
   controller, no logging, the arm above the surface (no contact) — the baseline every other
   row is compared with;
2. *physics only, nominal trajectory*: ``mj_step`` fed the torques the hybrid controller
   commanded in row 7's first run, from the same start: the same trajectory tick for tick
   (checked), pen on the surface for most of it;
3. the same with MuJoCo's default Newton solver swapped in for the scene's CG solver;
4. *runner + null controller*: ``kd.sim.simulate`` with a controller that returns one constant
   ``ControlOutput`` (the start posture's g(q)), i.e. the runner's own cost per tick: faults,
   the wrist sensor, reference table, command, logging, mat frames (no contact);
5. *runner + gravity hold*: the same with the cheapest sensible controller, g(q) + joint PD
   (one Pinocchio call and four in-place NumPy operations per tick; no contact);
6. *runner + replayed nominal torques*: ``kd.sim.simulate`` of the nominal scenario with a
   controller that hands back row 7's torques and phases, i.e. everything of the nominal run
   but the controller: the simulation side of a tick, in contact for most of the run (the
   trajectory is checked to be row 7's);
7. *nominal 1 kHz*: ``Scenario.line_drawing(force=8.0)`` with the hybrid controller at 1 kHz,
   as shipped (the QP in closed form where no q̈/τ bound is active, ProxSuite elsewhere);
8. the same with ``closed_form=False``: ProxSuite solves every tick's QP (the baseline of the
   closed form);
9. *nominal 100 Hz*: the same with the controller at 100 Hz (zero-order hold of 10 steps).

RTF = simulated time / wall time of the loop (scene building and start-posture IK excluded).
The last column is the median over the ticks with the pen in contact (MuJoCo reports a contact
after the step) of the tick's wall time, from per-tick timestamps taken in a separate run (rows
2, 3: around each ``mj_step``; rows 6, 7: at each controller call). A second table splits the
nominal 1 kHz tick in contact into the controller's ``step`` and the rest (the simulation side:
physics, sensors, mat, logging, and the wrapper that times the controller), from the run with
the cheapest simulation side of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence

import mujoco
import numpy as np
import pinocchio as pin

import kdtransfer as kd
from benchmarks.common import load_average, markdown_table
from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.interface.messages import ControllerStatus, ControlOutput
from kdtransfer.sim.result import PHASES

TARGET_RTF = 10.0
NOMINAL = "nominal 1000 Hz (hybrid controller)"
NOMINAL_QP = "nominal 1000 Hz, ProxSuite on every tick (closed_form=False)"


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


class Replay:
    """Hands back a finished run's torques and phases tick by tick (a prebuilt ``ControlOutput``
    per tick): the run's trajectory again, without the controller's cost. ``stamps`` (if a
    list) gets a ``perf_counter`` value at every call."""

    def __init__(self, res: kd.sim.TrialResult, stamps: list[float] | None = None) -> None:
        self.dt = res.controller_dt
        tau = np.array(res.tau[res.ctrl_tick])
        self._outs = [ControlOutput(row, ControllerStatus.OK) for row in tau]
        codes = res.phase[res.ctrl_tick].tolist()
        self._phases = [None if c < 0 else PHASES[c] for c in codes]
        self.stamps = stamps
        self.reset()

    def reset(self) -> None:
        self._k = 0
        self.phase = self._phases[0]
        if self.stamps is not None:
            self.stamps.clear()

    def step(self, state, setpoint) -> ControlOutput:
        if self.stamps is not None:
            self.stamps.append(time.perf_counter())
        k = self._k
        self._k = k + 1
        self.phase = self._phases[k]
        return self._outs[k]


class Timed:
    """Wraps a controller: ``stamps`` gets (call time, time spent in its ``step``) per call."""

    def __init__(self, inner) -> None:
        self.inner, self.dt = inner, inner.dt
        self.stamps: list[tuple[float, float]] = []

    @property
    def phase(self):
        return self.inner.phase

    def reset(self) -> None:
        self.inner.reset()
        self.stamps.clear()

    def step(self, state, setpoint) -> ControlOutput:
        t0 = time.perf_counter()
        out = self.inner.step(state, setpoint)
        self.stamps.append((t0, time.perf_counter() - t0))
        return out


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


def _replay_data(
    q0: np.ndarray, solver: mujoco.mjtSolver | None
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = kd.sim.build_scene().model
    if solver is not None:
        m.opt.solver = solver
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    mujoco.mj_forward(m, d)
    return m, d


def check_replay(q0: np.ndarray, res: kd.sim.TrialResult) -> None:
    """Raise unless bare ``mj_step`` fed ``res``'s torques from q0 visits ``res``'s states."""
    m, d = _replay_data(q0, None)
    for i, tau in enumerate(np.array(res.tau)):
        if not np.array_equal(d.qpos, res.q[i]):
            raise RuntimeError(f"the replayed torques left the nominal trajectory at tick {i}")
        d.ctrl[:] = tau
        mujoco.mj_step(m, d)


def physics_replay(
    q0: np.ndarray, res: kd.sim.TrialResult, solver: mujoco.mjtSolver | None, per_step: bool
) -> tuple[float, float, float]:
    """(simulated s, wall s, median µs per step in contact) of bare ``mj_step`` fed ``res``'s
    torques from its start (the median only with ``per_step`` timing, else NaN)."""
    m, d = _replay_data(q0, solver)
    rows = list(np.array(res.tau))
    step, ctrl = mujoco.mj_step, d.ctrl
    if not per_step:
        start = time.perf_counter()
        for tau in rows:
            ctrl[:] = tau
            step(m, d)
        return len(rows) * m.opt.timestep, time.perf_counter() - start, math.nan
    clock = time.perf_counter
    times, contact = np.zeros(len(rows)), np.zeros(len(rows), dtype=bool)
    for i, tau in enumerate(rows):
        t0 = clock()
        ctrl[:] = tau
        step(m, d)
        times[i] = clock() - t0
        contact[i] = d.ncon > 0
    return len(rows) * m.opt.timestep, float(times.sum()), 1e6 * float(np.median(times[contact]))


def in_contact_median(stamps: Sequence[float], res: kd.sim.TrialResult) -> float:
    """Median µs of the ticks with the pen in contact, from one call stamp per tick (s)."""
    t = np.asarray(stamps)
    ticks = np.diff(t)
    contact = res.contact_force[: len(ticks)] > 0.0
    return 1e6 * float(np.median(ticks[contact]))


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

    results: dict[str, tuple[float, float]] = {}
    contact_us: dict[str, float] = {}
    nominal_ticks = []
    first = None
    for rate in (1000.0, 100.0):
        s = scn.replace(controller_rate=rate)
        runs = []
        for _ in range(repeat):
            res = kd.sim.simulate(s, seed=0)
            runs.append((res.n_ticks * res.dt, res.wall_time))
            nominal_ticks.append(res.n_ticks)
            if first is None:
                first = res
        results[f"nominal {rate:g} Hz (hybrid controller)"] = best(runs)
    assert first is not None
    # the same with every QP handed to ProxSuite (closed_form=False): what the closed form buys
    every_qp = []
    for _ in range(repeat):
        ctrl_qp = kd.control.HybridForcePositionController(
            robot, dt=1e-3, surface=kd.control.SurfaceFrame(), closed_form=False
        )
        res = kd.sim.simulate(scn, controller=ctrl_qp, seed=0)
        every_qp.append((res.n_ticks * res.dt, res.wall_time))
    results[NOMINAL_QP] = best(every_qp)
    # the nominal 1 kHz tick in contact: whole tick, controller step, the rest
    timed = Timed(kd.sim.runner.default_controller(robot, 1000.0, kd.control.SurfaceFrame()))
    splits = []
    for _ in range(repeat):  # the run with the cheapest simulation side is kept
        res = kd.sim.simulate(scn, controller=timed, seed=0)
        t0, spent = (np.array(x) for x in zip(*timed.stamps, strict=True))
        tick, ctrl = 1e6 * np.diff(t0), 1e6 * spent[:-1]
        contact = res.contact_force[: len(tick)] > 0.0
        splits.append(
            {
                "tick": float(np.median(tick[contact])),
                "controller step": float(np.median(ctrl[contact])),
                "rest (simulation side)": float(np.median((tick - ctrl)[contact])),
            }
        )
    split = min(splits, key=lambda x: x["rest (simulation side)"])
    contact_us[NOMINAL] = split["tick"]

    ticks_hint = max(nominal_ticks)
    g0 = robot.gravity(q0)
    for name, ctrl_obj in (
        ("runner + null controller", NullController(g0, 1e-3)),
        ("runner + gravity hold", GravityHold(robot, q0, 1e-3)),
        ("runner + replayed nominal torques", Replay(first)),
    ):
        runs = []
        for _ in range(repeat):
            res = kd.sim.simulate(scn, controller=ctrl_obj, seed=0)
            runs.append((res.n_ticks * res.dt, res.wall_time))
        results[name] = best(runs)
        if isinstance(ctrl_obj, Replay):
            if not np.array_equal(res.q, first.q):
                raise RuntimeError("the replayed run left the nominal trajectory")
            stamps: list[float] = []
            res = kd.sim.simulate(scn, controller=Replay(first, stamps), seed=0)
            contact_us[name] = in_contact_median(stamps, res)
    results["physics only (MuJoCo)"] = best(
        [physics_only(q0, g0, ticks_hint) for _ in range(repeat)]
    )
    check_replay(q0, first)
    for name, solver in (
        ("physics only, nominal trajectory", None),
        ("physics only, nominal trajectory, Newton solver", mujoco.mjtSolver.mjSOL_NEWTON),
    ):
        results[name] = best([physics_replay(q0, first, solver, False)[:2] for _ in range(repeat)])
        contact_us[name] = min(physics_replay(q0, first, solver, True)[2] for _ in range(repeat))

    base_us = results["physics only (MuJoCo)"][1] / results["physics only (MuJoCo)"][0] * 1e3
    order = [
        "physics only (MuJoCo)",
        "physics only, nominal trajectory",
        "physics only, nominal trajectory, Newton solver",
        "runner + null controller",
        "runner + gravity hold",
        "runner + replayed nominal torques",
        NOMINAL,
        NOMINAL_QP,
        "nominal 100 Hz (hybrid controller)",
    ]
    rows = []
    for name in order:
        sim_s, wall_s = results[name]
        us = wall_s / sim_s * 1e3  # per 1 ms physics step
        c = contact_us.get(name)
        rows.append(
            [
                name,
                f"{sim_s:.3f}",
                f"{wall_s:.4f}",
                f"{sim_s / wall_s:.2f}",
                f"{us:.1f}",
                f"{us / base_us:.2f}",
                "–" if c is None else f"{c:.1f}",
            ]
        )
    headers = [
        "configuration",
        "sim s",
        "wall s",
        "RTF ×",
        "µs / physics step",
        "× physics only",
        "µs / step in contact (median)",
    ]
    print()
    print(markdown_table(headers, rows))
    print("\nnominal 1 kHz, one tick with the pen in contact (medians over those ticks, best run):")
    print(markdown_table(["part", "µs"], [[k, f"{v:.1f}"] for k, v in split.items()]))
    rtf = results[NOMINAL]
    value = rtf[0] / rtf[1]
    verdict = "met" if value >= TARGET_RTF else "NOT met"
    print(f"\nnominal 1 kHz: RTF = {value:.2f}× (target ≥ {TARGET_RTF:g}×): {verdict}")
    if not math.isfinite(value):
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
