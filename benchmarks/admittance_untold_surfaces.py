"""Whole-stroke scores of the admittance controller on surfaces it is not told about (issue 16),
with and without its online surface estimate
(:mod:`kdtransfer.control.admittance.surface_estimate`).

The rows are those of ``benchmarks.untold_surfaces`` (12 cm line at 8 N on the Gen2's mat,
``kd.sim.simulate(kd.sim.Scenario.line_drawing(force=8, controller_rate=rate, **row), seed=0)``),
run by an ``AdmittanceController`` with ``SurfaceEstimateSettings()`` ("estimate", the
default: the pen kept perpendicular to the told plane), the same with
``pen_follows_surface=True`` ("estimate + pen axis") or
``SurfaceEstimateSettings(enabled=False)`` ("told plane", the controller before the estimate),
by default at 100 Hz (the Gen2's velocity interface). Scores are over the whole planned stroke
in the true surface's coordinates (``kdtransfer.sim.metrics``). Deterministic for the seed (no
wall-clock quantity).

    python -m benchmarks.admittance_untold_surfaces
    python -m benchmarks.admittance_untold_surfaces --only estimate --rows "tilt +5° about y"
    python -m benchmarks.admittance_untold_surfaces --nominal   # README's nominal admittance rows

    python -m benchmarks.admittance_untold_surfaces --tick      # the estimate's cost per tick
    python -m benchmarks.admittance_untold_surfaces --force-direction --only estimate

The rows add "tilt −10° about y, approach_timeout 6 s" (as for −15°: the surface falling away
below the start needs more than the scenario's 3 s to reach). ``--nominal`` runs the
admittance controller's nominal rows instead (8 N and 2 N lines, the untold 5° tilt and
±5 mm offsets of README's "before → after" table). ``--tick`` replays the states and
setpoints of the 8 N line on a 10° untold tilt through a controller with the estimate and one
without, interleaved tick by tick in one process, and prints the median ``step`` time of each
and their ratio (wall-clock: noisy on shared cores; ``/proc/loadavg`` is printed beside it).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
import warnings
from typing import Any

import numpy as np

import kdtransfer as kd
from benchmarks.untold_surfaces import HEADER
from benchmarks.untold_surfaces import ROWS as HYBRID_ROWS
from kdtransfer.control.admittance.controller import AdmittanceController
from kdtransfer.control.admittance.surface_estimate import EstimatedSurface
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.interface.messages import RobotState, Setpoint

_EXTRA = ("tilt −10° about y, approach_timeout 6 s", {"surface_tilt_deg": -10.0, "_timeout": 6.0})
ROWS = list(HYBRID_ROWS)
ROWS.insert(next(i for i, r in enumerate(ROWS) if "−15° about y" in r[0]), _EXTRA)
NOMINAL_ROWS: list[tuple[str, dict[str, Any]]] = [
    ("8 N", {}),
    ("2 N", {"force": 2.0}),
    ("8 N, tilt 5° (untold)", {"surface_tilt_deg": 5.0}),
    ("8 N, offset +5 mm", {"surface_offset": 0.005}),
    ("8 N, offset −5 mm", {"surface_offset": -0.005}),
]
MODES = {
    "estimate": (SurfaceEstimateSettings(), False),
    "estimate + pen axis": (SurfaceEstimateSettings(), True),
    "told plane": (SurfaceEstimateSettings(enabled=False), False),
}


def run(kwargs: dict[str, Any], rate: float, mode: str) -> dict:
    """The metrics of one row (``kwargs`` of ``Scenario.line_drawing``; ``_timeout``: the
    scenario's and the controller's approach timeout, s) with the controller of ``mode``."""
    settings, pen_follows = MODES[mode]
    kwargs = dict(kwargs)
    timeout = kwargs.pop("_timeout", None)
    force = kwargs.pop("force", 8.0)
    scn = kd.sim.Scenario.line_drawing(force=force, controller_rate=rate, **kwargs)
    extra = {}
    if timeout is not None:
        scn = dataclasses.replace(scn, approach_timeout=timeout)
        extra["approach_timeout"] = timeout
    robot = kd.robot.kinova_gen2()
    ctrl = AdmittanceController(
        robot,
        dt=1.0 / rate,
        surface=robot.default_surface(),
        surface_estimate=settings,
        pen_follows_surface=pen_follows,
        **extra,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kd.sim.StrokeNotStartedWarning)
        return kd.sim.simulate(scn, controller=ctrl, seed=0, raise_on_warning=False).metrics


class _Recorder:
    """The controller, keeping a copy of every (state, setpoint) it was stepped with."""

    command = "velocity"

    def __init__(self, inner: AdmittanceController) -> None:
        self.inner = inner
        self.ticks: list[tuple[RobotState, Setpoint]] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def reset(self) -> None:
        self.inner.reset()

    def step(self, state: RobotState, setpoint: Setpoint) -> Any:
        tan = None if state.tangential is None else state.tangential.copy()
        copy = RobotState(state.q.copy(), state.v.copy(), state.force, tan, state.t)
        sp = Setpoint(
            setpoint.p.copy(), setpoint.v.copy(), setpoint.a.copy(), setpoint.force, setpoint.t
        )
        self.ticks.append((copy, sp))
        return self.inner.step(state, setpoint)


def tick_cost(repeats: int = 3) -> str:
    """Median step time (µs) with and without the estimate on the same recorded ticks."""
    robot = kd.robot.kinova_gen2()
    rec = _Recorder(AdmittanceController(robot, surface=robot.default_surface()))
    scn = kd.sim.Scenario.line_drawing(force=8.0, controller_rate=100.0, surface_tilt_deg=10.0)
    kd.sim.simulate(scn, controller=rec, seed=0, raise_on_warning=False)
    times: dict[str, list[float]] = {"estimate": [], "told plane": []}
    hold, own, eye = 0, [], np.eye(3)
    for _ in range(repeats):
        ctrls = {
            mode: AdmittanceController(
                robot, surface=robot.default_surface(), surface_estimate=MODES[mode][0]
            )
            for mode in times
        }
        est = EstimatedSurface(robot.default_surface(), MODES["estimate"][0], 0.01, 0.5)
        for state, sp in rec.ticks:
            for mode, c in ctrls.items():
                t0 = time.perf_counter()
                out = c.step(state, sp)
                times[mode].append(time.perf_counter() - t0)
                if not out.ok and mode == "estimate":
                    hold += 1
            # the estimate's own calls of a tick, on the IK state the step left (a separate
            # estimate, so the timed controller's own is stepped once per tick)
            c = ctrls["estimate"]
            t0 = time.perf_counter()
            v_s = est.tip_velocity_measured(c.ik, state.v)
            est.measure(v_s, state.force, state.tangential)
            est.step(c.machine.in_contact, c.machine.f_ref, c.machine.f_ref)
            est.pen_goal(eye)
            est.tip_velocity(0.05, 0.0, 0.0, True)
            own.append(time.perf_counter() - t0)
    med = {m: 1e6 * statistics.median(t) for m, t in times.items()}
    own_us = 1e6 * statistics.median(own)
    with open("/proc/loadavg") as f:
        load = f.read().split()[0]
    return (
        "| ticks (not OK) | step, estimate (µs) | step, told plane (µs) | ratio "
        "| the estimate's own calls (µs, share of the step) | load average |\n"
        "|---|---|---|---|---|---|\n"
        f"| {len(times['estimate'])} ({hold}) | {med['estimate']:.0f} "
        f"| {med['told plane']:.0f} | {med['estimate'] / med['told plane']:.3f} "
        f"| {own_us:.1f} ({own_us / med['estimate']:.3f}) | {load} |"
    )


def row(name: str, kwargs: dict[str, Any], rate: float, mode: str) -> str:
    m = run(kwargs, rate, mode)
    return (
        f"| {name} | {rate:.0f} Hz | {mode} | {100 * m['draw_completion']:.1f} % "
        f"| {100 * m['force_rel_rmse']:.2f} % "
        f"| {1e3 * m['path_rmse']:.2f} / {1e3 * m['path_max']:.2f} | {m['contact_losses']} "
        f"| {m['velocity_violations']} / {m['torque_violations']} |"
    )


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, nargs="*", default=[100.0])
    ap.add_argument("--only", choices=sorted(MODES), default=None)
    ap.add_argument("--rows", nargs="*", default=None, help="row names to run (default: all)")
    ap.add_argument("--nominal", action="store_true", help="the nominal rows instead")
    ap.add_argument("--tick", action="store_true", help="the estimate's cost per tick")
    ap.add_argument(
        "--force-direction",
        action="store_true",
        help="the estimate modes with use_force_direction=True (the slope across the stroke)",
    )
    a = ap.parse_args(argv)
    if a.force_direction:
        for mode in ("estimate", "estimate + pen axis"):
            MODES[mode] = (SurfaceEstimateSettings(use_force_direction=True), MODES[mode][1])
    if a.tick:
        print(tick_cost(), flush=True)
        return
    rows = NOMINAL_ROWS if a.nominal else ROWS
    modes = [a.only] if a.only else list(MODES)
    print(HEADER, flush=True)
    for rate in a.rate:
        for name, kwargs in rows:
            if a.rows and name not in a.rows:
                continue
            for mode in modes:
                print(row(name, kwargs, rate, mode), flush=True)


if __name__ == "__main__":
    main()
