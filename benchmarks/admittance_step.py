"""Step time of the admittance (mink) controller against the torque controller and plain mink.

Usage:
    python -m benchmarks.admittance_step            # 3 rounds over a 12 cm line
    python -m benchmarks.admittance_step --quick    # a short stroke, one round

The ticks are recorded once from a kinematic closed loop (q ← q + q̇·dt on a 5e3 N/m spring
surface, 100 Hz) of ``AdmittanceController`` drawing at 8 N. Then, in the same process and
interleaved tick by tick (every configuration times tick k before any times tick k + 1), each
row replays them:

* *admittance step*: ``AdmittanceController.step`` (checks, phases, targets, mink QP, clip);
* *torque controller step*: ``HybridForcePositionController(dt=0.01).step`` on the same states;
* *plain mink IK (daqp)*: the same mink tasks and limits used directly — ``Configuration.update``,
  ``set_target`` of the recorded targets, ``mink.solve_ik`` — the baseline of the ratio column;
* *plain mink IK* through other qpsolvers backends (ProxQP at its defaults and at the tight
  tolerances that make it agree with daqp, quadprog), and the QP solve alone (``build_ik`` done
  beforehand) per backend, which is what the choice of backend can change.

It then prints how far each backend's velocities are from daqp's, on the recorded ticks and on
random ticks around the drawing posture where the joint velocity limits are often active.

Times are per tick in µs (median, p90, p99 over every replay of every round).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable, Sequence

import mink
import mujoco
import numpy as np
import qpsolvers

import kdtransfer as kd
from kdtransfer.control import AdmittanceController, RobotState, Setpoint
from kdtransfer.control.admittance.ik import TIP_SITE
from kdtransfer.robot.mjcf import robot_xml
from kdtransfer.sim import min_jerk

DT = 0.01
K_SPRING = 5e3  # N/m
PROXQP_TIGHT = {"eps_abs": 1e-10, "eps_rel": 0.0}


def record_ticks(robot, length: float, duration: float) -> list[tuple]:
    """(state, setpoint, (position target, orientation target), posture q) of every tick of a
    kinematic drawing loop."""
    x0 = -length / 2
    q = kd.control.start_posture(robot, xy=(x0, 0.0), height=0.003)
    ctrl = AdmittanceController(robot, dt=DT)
    surface = kd.control.SurfaceFrame()
    ticks, s0, qdot = [], None, np.zeros(robot.nv)
    for k in range(round((duration + 1.5) / DT)):
        t = k * DT
        if s0 is None and ctrl.phase is kd.control.ContactPhase.DRAW:
            s0 = t
        s = 0.0 if s0 is None else t - s0
        pos, vel, _ = min_jerk(s / duration)
        sp = Setpoint(
            p=np.array([x0 + length * pos, 0.0]),
            v=np.array([length * vel / duration, 0.0]),
            force=8.0 if s <= duration else 0.0,
            t=t,
        )
        h = surface.to_surface(robot.tip_pose(q).translation)[2]
        state = RobotState(q.copy(), qdot.copy(), K_SPRING * max(0.0, -h), None, t)
        out = ctrl.step(state, sp)
        targets = (
            ctrl.ik.tip.transform_target_to_world.copy(),
            ctrl.ik.pen_axis.transform_target_to_world.copy(),
        )
        ticks.append((state, sp, targets, ctrl.ik.posture.target_q.copy()))
        qdot = out.qdot
        q = q + qdot * DT
    return ticks


class PlainMink:
    """The admittance controller's mink problem built directly from mink (same tasks, costs,
    limits), solving recorded targets."""

    def __init__(self, robot, solver: str, options: dict | None = None) -> None:
        from kdtransfer.control.admittance.ik import (
            CONFIGURATION_LIMIT_GAIN,
            VELOCITY_LIMIT_FRACTION,
        )
        from kdtransfer.control.admittance.law import AdmittanceGains
        from kdtransfer.control.shared.limit_margins import POSITION_MARGIN_RAD

        g = AdmittanceGains.for_period(DT)
        model = mujoco.MjModel.from_xml_string(robot_xml(robot))
        self.cfg = mink.Configuration(model)
        self.tip = mink.FrameTask(TIP_SITE, "site", g.position_cost, 0.0)
        # the controller steps the orientation target itself (rate-limited): mink gain 1
        self.axis = mink.FrameTask(TIP_SITE, "site", 0.0, g.orientation_cost, gain=1.0)
        self.posture = mink.PostureTask(model, cost=g.posture_cost)
        self.tasks = [self.tip, self.axis, self.posture]
        names = robot.joint_names
        self.limits = [
            mink.ConfigurationLimit(
                model, CONFIGURATION_LIMIT_GAIN, min_distance_from_limits=POSITION_MARGIN_RAD
            ),
            mink.VelocityLimit(
                model,
                dict(zip(names, VELOCITY_LIMIT_FRACTION * robot.limits.velocity, strict=True)),
            ),
        ]
        self.damping = g.lm_damping
        self.solver, self.options = solver, dict(options or {})

    def prepare(self, tick) -> None:
        state, _sp, (position, orientation), posture = tick
        self.cfg.update(state.q)
        self.tip.set_target(position)
        self.axis.set_target(orientation)
        self.posture.set_target(posture)

    def step(self, tick) -> np.ndarray:
        self.prepare(tick)
        return mink.solve_ik(
            self.cfg,
            self.tasks,
            DT,
            self.solver,
            damping=self.damping,
            limits=self.limits,
            **self.options,
        )

    def problem(self, tick) -> qpsolvers.Problem:
        self.prepare(tick)
        return mink.build_ik(self.cfg, self.tasks, DT, self.damping, limits=self.limits)


def random_tick_agreement(robot, n: int) -> dict[str, float]:
    """max |q̇ − q̇_daqp| (rad/s) of the admittance controller with each backend on ``n``
    random ticks around the drawing posture (joint velocity limits often active)."""
    q_draw = kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.002)
    configs = {
        "daqp": ("daqp", None),
        "proxqp": ("proxqp", None),
        "proxqp tight": ("proxqp", PROXQP_TIGHT),
        "quadprog": ("quadprog", None),
    }
    configs = {k: v for k, v in configs.items() if v[0] in qpsolvers.available_solvers}
    ctrls = {
        k: AdmittanceController(robot, dt=DT, solver=s, solver_options=o)
        for k, (s, o) in configs.items()
    }
    rng = np.random.default_rng(1)
    worst = dict.fromkeys(configs, 0.0)
    for k in range(n):
        q = q_draw + rng.normal(scale=0.05, size=robot.nv)
        sp = Setpoint(
            p=rng.uniform(-0.05, 0.05, 2), v=rng.normal(scale=0.03, size=2), force=4.0, t=k * DT
        )
        state = RobotState(q, np.zeros(robot.nv), float(rng.uniform(0.0, 8.0)), None, k * DT)
        outs = {name: c.step(state, sp).qdot for name, c in ctrls.items()}
        for name, qdot in outs.items():
            worst[name] = max(worst[name], float(np.abs(qdot - outs["daqp"]).max()))
    return worst


def quantiles(us: list[float]) -> tuple[float, float, float]:
    a = np.asarray(us)
    return float(np.median(a)), float(np.percentile(a, 90)), float(np.percentile(a, 99))


def markdown_table(headers: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="short stroke, one round")
    parser.add_argument("--rounds", type=int, default=None, help="replays of the ticks")
    args = parser.parse_args(argv)
    rounds = args.rounds or (1 if args.quick else 3)
    length, duration = (0.02, 0.3) if args.quick else (0.12, 3.0)
    robot = kd.robot.kinova_gen2()
    ticks = record_ticks(robot, length, duration)
    n_draw = sum(1 for _s, sp, _t, _p in ticks if sp.force > 0.0)
    print(f"# Admittance controller step ({'quick' if args.quick else 'full 12 cm line'})")
    print(
        f"{len(ticks)} recorded ticks at {1 / DT:g} Hz ({n_draw} with force wanted), "
        f"{rounds} round(s); load average {os.getloadavg()[0]:.2f}; {sys.version.split()[0]}"
    )

    adm = AdmittanceController(robot, dt=DT)
    hyb = kd.control.HybridForcePositionController(robot, dt=DT)
    plain = {
        "daqp": PlainMink(robot, "daqp"),
        "proxqp": PlainMink(robot, "proxqp"),
        "proxqp tight": PlainMink(robot, "proxqp", PROXQP_TIGHT),
    }
    if "quadprog" in qpsolvers.available_solvers:  # in the `bench` extra, not in `dev`
        plain["quadprog"] = PlainMink(robot, "quadprog")
    problems = [plain["daqp"].problem(tick) for tick in ticks]
    solve_opts = {"daqp": {}, "proxqp": {}, "proxqp tight": PROXQP_TIGHT, "quadprog": {}}
    solve_opts = {k: v for k, v in solve_opts.items() if k.split()[0] in plain}
    rows: dict[str, Callable[[int], object]] = {
        "admittance step (mink + daqp)": lambda k: adm.step(ticks[k][0], ticks[k][1]),
        "torque controller step (closed-form QP, else ProxSuite)": lambda k: hyb.step(
            ticks[k][0], ticks[k][1]
        ),
    }
    for name, pm in plain.items():
        rows[f"plain mink IK step ({name})"] = lambda k, pm=pm: pm.step(ticks[k])
    for name, opts in solve_opts.items():
        solver = "proxqp" if name.startswith("proxqp") else name
        rows[f"QP solve only ({name})"] = lambda k, s=solver, o=opts: qpsolvers.solve_problem(
            problems[k], solver=s, **o
        )
    times: dict[str, list[float]] = {name: [] for name in rows}
    worst_diff = {name: 0.0 for name in plain}
    clock = time.perf_counter
    for _ in range(rounds):
        adm.reset()
        hyb.reset()
        for k in range(len(ticks)):
            for name, fn in rows.items():
                t0 = clock()
                fn(k)
                times[name].append((clock() - t0) * 1e6)
    ref = [plain["daqp"].step(t) for t in ticks]
    for name, pm in plain.items():
        for tick, v in zip(ticks, ref, strict=True):
            worst_diff[name] = max(worst_diff[name], float(np.abs(pm.step(tick) - v).max()))

    base = quantiles(times["plain mink IK step (daqp)"])[0]
    torque = quantiles(times["torque controller step (closed-form QP, else ProxSuite)"])[0]
    table = []
    for name in rows:
        med, p90, p99 = quantiles(times[name])
        table.append(
            [
                name,
                f"{med:.1f}",
                f"{p90:.1f}",
                f"{p99:.1f}",
                f"{med / base:.2f}",
                f"{med / torque:.2f}",
            ]
        )
    headers = ["configuration", "median µs", "p90 µs", "p99 µs", "× plain mink", "× torque step"]
    print()
    print(markdown_table(headers, table))
    print()
    print("max |q̇ − q̇_daqp| over the ticks, rad/s (plain mink IK):")
    for name, diff in worst_diff.items():
        print(f"  {name}: {diff:.2e}")
    n_random = 30 if args.quick else 200
    print(f"\nmax |q̇ − q̇_daqp| on {n_random} random ticks, rad/s (admittance controller):")
    for name, diff in random_tick_agreement(robot, n_random).items():
        print(f"  {name}: {diff:.2e}")
    adm_med = quantiles(times["admittance step (mink + daqp)"])[0]
    print(
        f"\nadmittance step = {adm_med / base:.2f}× plain mink IK (daqp), "
        f"{adm_med / torque:.2f}× the torque controller's step"
    )
    return 0 if math.isfinite(adm_med) and adm_med > 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
