"""Record every output of the default hybrid controller, to compare two versions bit for bit.

Usage:
    python -m benchmarks.tick_bitcheck record OUT.npz   # with the version's src on PYTHONPATH
    python -m benchmarks.tick_bitcheck compare A.npz B.npz

``record`` runs the default ``HybridForcePositionController`` on

* the nominal line drawings (8 N, 2 N, 8 N at 100 Hz, 8 N on a surface tilted 10°) and four
  faulted ones (surface removed, sensor dropout, stale and NaN references) in closed loop
  (``kd.sim.simulate``),
* 1,000 random ticks around the start posture (seed 7),
* a scripted sequence of bad inputs (NaN, out of range, wrong shapes and types, lists instead
  of arrays, time stamps going back, repeated setpoint stamps up to the latched fault, reset),

and stores per tick the torque, the status, the flags and ``info`` written out as text (every
key in order with its value's type and ``repr``; the wall-clock timers ``dynamics_us``,
``build_us``, ``solve_us``, ``tick_us`` and ``safety_us`` are left out; ``qp_force``, the
unrounded force, and ``iterations`` are stored apart: on backend ticks ProxSuite's last bits
and its iteration count differ between two processes of the same code).
``compare`` reports ``np.array_equal`` for every array of the two files (``qp_force``: NaN in
the same places and within 1e-9 N; ``iterations``: the ticks that differ, reported only, see
:data:`UNROUNDED`) and exits 1 on any other difference: a change meant to leave the
controller's behaviour alone must pass.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

import kdtransfer as kd
from kdtransfer.control import HybridForcePositionController, RobotState, Setpoint

TIMERS = frozenset({"dynamics_us", "build_us", "solve_us", "tick_us", "safety_us"})
# ProxSuite's solution differs between processes of the same code in its last bits (the torque
# is rounded to 1e-9 N·m for this reason), and its iteration count on some ticks (on the random
# ticks, several hundred differ by up to ~30 iterations between two runs of one version):
# info["qp_force"] is stored apart and compared within a tolerance, info["iterations"] is
# stored apart and only reported (None: no tolerance, never a failure)
UNROUNDED: dict[str, float | None] = {"qp_force": 1e-9, "iterations": None}  # N, –


def describe(value: Any) -> str:
    """A value as exact text: its type and repr, containers element by element."""
    if isinstance(value, dict):
        inner = ", ".join(f"{k!r}: {describe(v)}" for k, v in value.items())
        return f"dict{{{inner}}}"
    if isinstance(value, (list, tuple)):
        return f"{type(value).__name__}[{', '.join(describe(v) for v in value)}]"
    if isinstance(value, np.ndarray):
        return f"ndarray{value.dtype}{value.shape}{value.tolist()!r}"
    return f"{type(value).__name__}:{value!r}"


def info_text(info: dict[str, Any]) -> str:
    return describe({k: v for k, v in info.items() if k not in TIMERS and k not in UNROUNDED})


class Recorder(HybridForcePositionController):
    """The default controller, keeping every output it returns."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.log: list[Any] = []

    def step(self, state: Any, setpoint: Any) -> Any:
        out = super().step(state, setpoint)
        self.log.append(out)
        return out


def _store(out: dict[str, np.ndarray], name: str, log: Sequence[Any]) -> None:
    out[name] = np.array([o.tau for o in log])
    out[name + "_status"] = np.array([o.status.name for o in log])
    out[name + "_flags"] = np.array([int(o.flags) for o in log])
    out[name + "_info"] = np.array([info_text(o.info) for o in log])
    out[name + "_qdot"] = np.array([describe(o.qdot) for o in log])
    for key in UNROUNDED:
        out[f"{name}_{key}"] = np.array([o.info[key] for o in log], dtype=float)


def closed_loop(out: dict[str, np.ndarray]) -> None:
    base = kd.sim.Scenario.line_drawing
    runs = {
        "8N": base(force=8.0),
        "2N": base(force=2.0),
        "8N100": base(force=8.0, controller_rate=100.0),
        "tilt10": base(force=8.0, surface_tilt_deg=10.0),
        "removed": base(force=8.0).replace(surface_removed_at=1.2),
        "dropout": base(force=8.0).replace(sensor_dropout=(1.0, 1.05)),
        "stale": base(force=8.0).replace(stale_reference=(1.0, 1.3)),
        "nanref": base(force=8.0).replace(nan_reference=(1.0, 1.02)),
    }
    for name, sc in runs.items():
        robot = kd.robot.kinova_gen2()
        ctl = Recorder(robot, 1.0 / sc.controller_rate, robot.default_surface())
        kd.sim.simulate(sc, controller=ctl, raise_on_warning=False)
        _store(out, name, ctl.log)


def random_ticks(out: dict[str, np.ndarray]) -> None:
    robot = kd.robot.kinova_gen2()
    rng = np.random.default_rng(7)
    ctl = Recorder(robot, 1e-3)
    q0 = np.asarray(kd.control.start_posture(robot, ctl.surface), float)
    t = 0.0
    for _ in range(1000):
        q = q0 + rng.normal(0, 0.05, robot.nv)
        v = rng.normal(0, 0.3, robot.nv)
        f = float(abs(rng.normal(3.0, 3.0)))
        sp = Setpoint(
            p=rng.normal(0, 0.02, 2),
            v=rng.normal(0, 0.05, 2),
            a=rng.normal(0, 0.5, 2),
            force=float(abs(rng.normal(5, 3))),
            t=t,
        )
        ctl.step(RobotState(q=q, v=v, force=f, t=t), sp)
        t += 1e-3
    _store(out, "random", ctl.log)


def bad_inputs(out: dict[str, np.ndarray]) -> None:
    robot = kd.robot.kinova_gen2()
    ctl = Recorder(robot, 1e-3)
    nv = robot.nv
    q0 = np.asarray(kd.control.start_posture(robot, ctl.surface), float)
    z = np.zeros(2)

    def st(t_s: float, **kw: Any) -> RobotState:
        return RobotState(**{"q": q0.copy(), "v": np.zeros(nv), "force": 0.0, "t": t_s, **kw})

    def sp(t_s: Any, **kw: Any) -> Setpoint:
        fields = {"p": z.copy(), "v": z.copy(), "a": z.copy(), "force": 5.0, "t": t_s, **kw}
        return Setpoint(**fields)

    nan_q = q0.copy()
    nan_q[2] = np.nan
    far_q = q0 + 10.0
    fast_v = np.full(nv, 100.0)
    over_v = 1.2 * robot.limits.velocity
    script: list[tuple[Any, Any]] = []
    t = 0.0
    for _ in range(40):  # a few good ticks first (no posture yet, then the tare)
        t += 1e-3
        script.append((st(t), sp(t)))
    for s_kw, p_kw in [
        ({"q": nan_q}, {}),
        ({"q": far_q}, {}),
        ({"v": fast_v}, {}),
        ({"v": over_v}, {}),
        ({"q": q0[:3]}, {}),
        ({"q": list(q0)}, {}),
        ({"q": q0.astype(np.float32)}, {}),
        ({"force": np.nan}, {}),
        ({"force": 5e3}, {}),
        ({"force": np.zeros(3)}, {}),
        ({"force": 1}, {}),
        ({"wrench": np.zeros(6)}, {}),
        ({"wrench": np.full(6, np.inf)}, {}),
        ({"tangential": np.array([0.1, -0.2])}, {}),
        ({"tangential": np.array([np.nan, 0.0])}, {}),
        ({"tangential": [0.1, 0.2]}, {}),
        ({"t": np.nan}, {}),
        ({"t": True}, {}),
        ({}, {"p": np.array([np.nan, 0.0])}),
        ({}, {"p": np.array([1.0, 0.0])}),
        ({}, {"v": np.array([2.0, 0.0])}),
        ({}, {"a": np.array([30.0, 0.0])}),
        ({}, {"force": -1.0}),
        ({}, {"force": 2e3}),
        ({}, {"force": 100.0}),
        ({}, {"force": 3}),
        ({}, {"p": [0.0, 0.0]}),
        ({}, {"p": np.zeros(3)}),
        ({}, {"t": np.inf}),
        ({}, {"t": None}),
    ]:
        t += 1e-3
        script.append((st(t, **s_kw), sp(t, **p_kw)))
        t += 1e-3
        script.append((st(t), sp(t)))
    script.append((st(t - 0.5), sp(t)))  # state time going back
    script.append(("not a state", sp(t)))
    script.append((st(t + 1e-3), "not a setpoint"))
    script.append((st(t + 2e-3), sp(t - 1.0)))  # setpoint time going back
    for k in range(300):  # the same setpoint stamp: stale, then latched
        script.append((st(t + (k + 3) * 1e-3), sp(t)))
    for s, p in script:
        ctl.step(s, p)
    ctl.reset()
    t = 0.0
    for k in range(60):
        t += 1e-3
        ctl.step(st(t, v=np.full(nv, 0.01 * k), force=0.3 * k), sp(t, force=float(k % 9)))
    _store(out, "bad", ctl.log)


def record(path: str) -> None:
    out: dict[str, np.ndarray] = {}
    closed_loop(out)
    random_ticks(out)
    bad_inputs(out)
    np.savez(path, **out)
    print({k: v.shape for k, v in out.items() if not k.endswith(("_status", "_flags", "_qdot"))})


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    bad = sorted(set(a.files) ^ set(b.files))
    for key in sorted(set(a.files) & set(b.files)):
        x, y = a[key], b[key]
        kind = next((k for k in UNROUNDED if key.endswith("_" + k)), None)
        if kind is not None and x.shape == y.shape:
            tol = UNROUNDED[kind]
            same = bool(np.array_equal(np.isnan(x), np.isnan(y)))
            diff = np.abs(x - y)[~np.isnan(x)] if same else np.array([math.inf])
            err, n = float(diff.max(initial=0.0)), int(np.count_nonzero(diff))
            verdict = "reported only" if tol is None else str(err <= tol)
            same = same and (tol is None or err <= tol)
            print(f"{key:18s} {x.shape!s:12s} {n} ticks differ, at most {err:.1e}: {verdict}")
        else:
            same = x.shape == y.shape and np.array_equal(x, y)
            print(f"{key:18s} {x.shape!s:12s} {'equal' if same else 'DIFFERENT'}")
        if not same:
            bad.append(key)
    print("all equal" if not bad else f"differences: {bad}")
    return 1 if bad else 0


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) == 2 and args[0] == "record":
        record(args[1])
        return 0
    if len(args) == 3 and args[0] == "compare":
        return compare(args[1], args[2])
    print(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main())
