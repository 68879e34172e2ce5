"""Record the admittance controller's outputs, to check that a refactor leaves them bit-identical.

Usage:
    python benchmarks/admittance_outputs.py record OUT.npz [--episodes N]
    python benchmarks/admittance_outputs.py compare BEFORE.npz AFTER.npz

``record`` runs, with whatever ``kdtransfer`` is importable (e.g. ``PYTHONPATH=<checkout>/src``):

* the nominal 100 Hz lines at 8 N and 2 N (``kd.sim.simulate`` of
  ``Scenario.line_drawing(force=F, controller_rate=100)`` with an ``AdmittanceController``,
  seed 0, MuJoCo through the velocity servo);
* the first N episodes of the ``admittance_100hz`` off-nominal family
  (``kdtransfer.sim.off_nominal``: misaligned starts, offsets, tilts, jumps, fast references,
  forces over the cap, sign-flipped and frozen sensors, …);
* 1,000 random ticks around the drawing posture from a seeded generator (reset every 200).

and saves, per tick, q̇ (rad/s), the status, the flags, f_ref, v_normal, f_bias, f_hold and the
stage. ``compare`` prints, per run, whether the two recordings are equal bit for bit
(NaN equal to NaN) and the largest |Δq̇|.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import numpy as np

import kdtransfer as kd
from kdtransfer.sim import off_nominal

STATUSES = {s: i for i, s in enumerate(kd.control.ControllerStatus)}
STAGES = {s: i for i, s in enumerate(("pre_contact", "approach", "contact", "lift", "timeout"))}


class Recorder:
    """Wraps a controller; every ``step`` appends one row of the module docstring."""

    command = "velocity"

    def __init__(self, inner: Any, rows: list[list[float]]) -> None:
        object.__setattr__(self, "_inner", inner)
        object.__setattr__(self, "_rows", rows)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._inner, name)

    def reset(self) -> None:
        self._inner.reset()

    def step(self, state: Any, setpoint: Any) -> Any:
        out = self._inner.step(state, setpoint)
        info = out.info
        self._rows.append(
            [
                *out.qdot.tolist(),
                STATUSES[out.status],
                int(out.flags),
                info["f_ref"],
                info["v_normal"],
                info["f_bias"],
                info["f_hold"],
                STAGES.get(info["stage"], -1),
            ]
        )
        return out


def record(path: str, n_episodes: int) -> None:
    robot = kd.robot.kinova_gen2()
    runs: dict[str, list[list[float]]] = {}
    for force in (8.0, 2.0):
        rows = runs[f"line_{force:g}N"] = []
        scn = kd.sim.Scenario.line_drawing(force=force, controller_rate=100)
        ctrl = Recorder(kd.control.AdmittanceController(robot, dt=0.01), rows)
        kd.sim.simulate(scn, controller=ctrl, seed=0)
    make = off_nominal.make_controller

    for seed in range(n_episodes):
        rows = runs[f"episode_{seed}"] = []

        def recorded(ep: Any, rb: Any, rows: list[list[float]] = rows) -> Any:
            return Recorder(make(ep, rb), rows)

        off_nominal.make_controller = recorded
        try:
            off_nominal.run_episode(off_nominal.episode("admittance_100hz", seed), robot)
        finally:
            off_nominal.make_controller = make
    rng = np.random.default_rng(12345)
    rows = runs["random_ticks"] = []
    ctrl = Recorder(kd.control.AdmittanceController(robot, dt=0.01), rows)
    q_draw = kd.control.start_posture(robot, xy=(-0.06, 0.0), height=0.01)
    for k in range(1000):
        if k % 200 == 0:
            ctrl.reset()
        q = q_draw + rng.normal(scale=0.05, size=6)
        v = rng.normal(scale=0.1, size=6)
        state = kd.control.RobotState(q, v, float(rng.uniform(0.0, 12.0)), None, k * 0.01)
        sp = kd.control.Setpoint(
            p=rng.uniform(-0.08, -0.04, size=2),
            v=rng.normal(scale=0.05, size=2),
            a=rng.normal(scale=0.2, size=2),
            force=float(rng.uniform(0.0, 12.0)),
            t=k * 0.01,
        )
        ctrl.step(state, sp)
    np.savez(path, **{k: np.array(v, dtype=float) for k, v in runs.items()})
    print(f"{path}: {len(runs)} runs, {sum(len(v) for v in runs.values())} ticks")


def compare(before: str, after: str) -> bool:
    a, b = np.load(before), np.load(after)
    same_all, worst = set(a.files) == set(b.files), 0.0
    for k in a.files:
        if k not in b.files or a[k].shape != b[k].shape:
            print(f"{k}: missing or of another length")
            same_all = False
            continue
        same = np.array_equal(a[k], b[k], equal_nan=True)
        d = float(np.nanmax(np.abs(a[k][:, :6] - b[k][:, :6]))) if a[k].size else 0.0
        worst = max(worst, d)
        same_all = same_all and same
        if not same:
            print(f"{k}: differs, max |dq̇| = {d:.3g} rad/s")
    ticks = sum(a[k].shape[0] for k in a.files)
    verdict = "bit-identical" if same_all else "NOT identical"
    print(f"{len(a.files)} runs, {ticks} ticks: {verdict}, max |dq̇| = {worst:.3g} rad/s")
    return same_all


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record")
    rec.add_argument("out")
    rec.add_argument("--episodes", type=int, default=50)
    cmp_ = sub.add_parser("compare")
    cmp_.add_argument("before")
    cmp_.add_argument("after")
    args = parser.parse_args(argv)
    if args.cmd == "record":
        record(args.out, args.episodes)
        return 0
    return 0 if compare(args.before, args.after) else 1


if __name__ == "__main__":
    sys.exit(main())
