"""The nominal strokes with and without the touch-down law, in both engines (same process).

Rows: README's nominal 12 cm / 3 s lines at 8 N and 2 N, with the controller at 1 kHz and at
100 Hz (zero-order hold), seed 0, in MuJoCo and in Drake (point contact, the default
``DrakeContact``). Each row runs the default hybrid controller ("on") and the same controller
with its touch-down law switched off ("off": ``TouchdownSettings(h_land=0, ramp_end_time=0)``,
the controller before the law) and prints both values of the whole-stroke force RMSE (relative),
onset overshoot, path RMSE and time from the start to DRAW, and the ratio on / off of the two
errors (the brief: no nominal force or path RMSE more than 10 % worse, ratio ≤ 1.10).

    python -m benchmarks.touchdown_nominal      # writes benchmarks/results/touchdown_nominal.md
"""

from __future__ import annotations

import argparse
from typing import Any

import kdtransfer as kd
from benchmarks.common import Report
from kdtransfer.control import HybridForcePositionController, TouchdownSettings

ROWS: list[tuple[str, dict[str, Any]]] = [
    ("nominal 8 N, 1 kHz", {"force": 8.0}),
    ("nominal 2 N, 1 kHz", {"force": 2.0}),
    ("8 N, 100 Hz ZOH", {"force": 8.0, "controller_rate": 100.0}),
    ("2 N, 100 Hz ZOH", {"force": 2.0, "controller_rate": 100.0}),
]
ENGINES = ("mujoco", "drake")
OFF = TouchdownSettings(h_land=0.0, ramp_end_time=0.0)
TABLE = "touch-down law on / off, per engine and stroke"
HEADERS = [
    "engine",
    "row",
    "force RMSE rel. on / off",
    "ratio",
    "onset overshoot on / off",
    "path RMSE (mm) on / off",
    "ratio",
    "time to DRAW (s) on / off",
]


def run(engine: str, fields: dict[str, Any], touchdown: TouchdownSettings) -> kd.sim.TrialResult:
    scn = kd.sim.Scenario.line_drawing(**fields)
    ctrl = HybridForcePositionController(
        kd.sim.default_robot(), dt=1.0 / scn.controller_rate, touchdown=touchdown
    )
    return kd.sim.simulate(scn, controller=ctrl, seed=0, engine=engine, raise_on_warning=False)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-write", action="store_true", help="do not write results/")
    args = parser.parse_args(argv)
    report = Report(
        "touchdown_nominal",
        "Nominal strokes with the touch-down law on and off (12 cm in 3 s, seed 0)",
        argv,
    )
    rows: list[list[str]] = []
    for engine in ENGINES:
        for label, fields in ROWS:
            on, off = run(engine, fields, TouchdownSettings()), run(engine, fields, OFF)
            a, b = on.metrics, off.metrics
            row = [
                engine,
                label,
                f"{100 * a['force_rel_rmse']:.3f} % / {100 * b['force_rel_rmse']:.3f} %",
                f"{a['force_rel_rmse'] / b['force_rel_rmse']:.2f}",
                f"{100 * a['overshoot']:.1f} % / {100 * b['overshoot']:.1f} %",
                f"{1e3 * a['path_rmse']:.4f} / {1e3 * b['path_rmse']:.4f}",
                f"{a['path_rmse'] / b['path_rmse']:.3f}",
                f"{on.stroke_start:.2f} / {off.stroke_start:.2f}",
            ]
            rows.append(row)
            print(" | ".join(row), flush=True)  # progress: the table follows
    report.table(TABLE, HEADERS, rows)
    if not args.no_write:
        report.write()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
