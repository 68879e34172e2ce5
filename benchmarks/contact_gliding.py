"""Does a sliding pen lose contact under a constant push? An engine check with no controller.

The arm starts with its pen tip on the surface (``start_posture`` at height 0) and is driven
open loop by τ = g(q) + Jᵀ F with F = −P n̂ (a constant push P into the surface) + a constant
tangential pull T x̂ from 0.3 s on (T = 0.3 P + 1 N, more than the μ = 0.3 friction) and tip
damping (30 N·s/m in the plane and along n̂). With a rigid pen on a flat surface the tip should
stay pressed at the static sink P / k while it slides; the table prints, for each engine and
contact model, the static sink, the sliding speed, the fraction of sliding steps with no contact
force (≤ 0.01 N) and the highest the tip rises while sliding.

Convex contact solvers (Drake's SAP, MuJoCo's soft constraints) are known to let a sliding
contact *glide*: they push the bodies apart along the normal in proportion to the sliding speed
and the solver's relaxation (SAP's τ_r, MuJoCo's solref time constant). On a stiff surface at a
low force the static sink (P / k = 0.07 mm at 2 N on 3e4 N/m) is smaller than that gap and the
pen leaves the surface at a constant push: the contact chatters whatever a controller does.
This separates that engine behaviour from the controller's touch-down
(``benchmarks/onset_stiffness.py``).

    python -m benchmarks.contact_gliding          # writes benchmarks/results/contact_gliding.md
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from typing import Any

import numpy as np

import kdtransfer as kd
from benchmarks.common import Report
from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.sim.drake import DrakeContact
from kdtransfer.sim.metrics import CONTACT_EPS_N

RUN_S = 1.0  # s
PULL_FROM_S = 0.3  # s
TIP_DAMPING = 30.0  # N·s/m
PUSHES = (2.0, 8.0)  # N
# (label, engine, scenario fields, DrakeContact or None)
STIFF_MJ, PROGRESSIVE_MJ = (0.9, 0.95, 0.001), (0.0, 0.95, 0.0002)
STIFF = DrakeContact.for_sink(2e-4)  # 3e4 N/m
CASES: list[tuple[str, str, dict[str, Any], DrakeContact | None]] = [
    ("MuJoCo stiff, solimp (0.9, 0.95, 0.001)", "mujoco", {"surface_solimp": STIFF_MJ}, None),
    ("MuJoCo stiff, solimp (0, 0.95, 0.0002)", "mujoco", {"surface_solimp": PROGRESSIVE_MJ}, None),
    ("MuJoCo nominal", "mujoco", {}, None),
    ("Drake point 3e4 N/m, SAP τ_r 5 ms", "drake", {}, STIFF),
    ("Drake point 3e4 N/m, SAP τ_r 1 ms", "drake", {}, replace(STIFF, relaxation_time=0.001)),
    ("Drake point 3e4 N/m, TAMSI", "drake", {}, replace(STIFF, approximation="tamsi")),
    ("Drake point 6e3 N/m (default), SAP τ_r 5 ms", "drake", {}, DrakeContact()),
]  # fmt: skip
TABLE = "sink, speed, gap and lift of the pen per engine and push"
HEADERS = [
    "engine, contact",
    "push (N)",
    "static sink (mm)",
    "sliding speed (mm/s)",
    "no contact while sliding",
    "highest tip while sliding (mm)",
]


def slide(
    engine: str, fields: dict[str, Any], contact: Any, push: float
) -> tuple[float, float, float, float]:
    """(static sink m, median sliding speed m/s, no-contact fraction, highest tip height m)."""
    robot = kd.sim.default_robot()
    eng = kd.sim.make_engine(kd.sim.Scenario.line_drawing(**fields), engine, contact)
    eng.reset(start_posture(robot, xy=(-0.03, 0.0), height=0.0))
    n, o = eng.surface.normal, eng.surface.origin
    x_dir = eng.surface.rotation[:, 0]
    pull = 0.3 * push + 1.0
    steps = round(RUN_S / eng.dt)
    k_pull = round(PULL_FROM_S / eng.dt)
    force, height, speed = np.zeros(steps), np.zeros(steps), np.zeros(steps)
    for i in range(steps):
        q, v = eng.qpos, eng.qvel
        jac = robot.tip_jacobian(q)[:3]
        vel = jac @ v
        f = -push * n - TIP_DAMPING * vel + (pull * x_dir if i >= k_pull else 0.0)
        eng.ctrl[:] = robot.gravity(q) + jac.T @ f
        eng.step()
        force[i] = float(np.asarray(eng.pen_force) @ n)
        height[i] = float((eng.tip_pos - o) @ n)
        speed[i] = float(vel @ x_dir)
    static = slice(k_pull - 50, k_pull)
    sliding = slice(k_pull + 100, None)
    return (
        -float(height[static].mean()),
        float(np.median(speed[sliding])),
        float((force[sliding] <= CONTACT_EPS_N).mean()),
        float(height[sliding].max()),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-write", action="store_true", help="do not write results/")
    args = parser.parse_args(argv)
    report = Report(
        "contact_gliding", "A sliding pen under a constant push, no controller (engine check)", argv
    )
    rows: list[list[str]] = []
    for label, engine, fields, contact in CASES:
        for push in PUSHES:
            sink, speed, gap, top = slide(engine, fields, contact, push)
            row = [
                label,
                f"{push:g}",
                f"{1e3 * sink:.3f}",
                f"{1e3 * speed:.0f}",
                f"{100 * gap:.0f} %",
                f"{1e3 * top:+.3f}",
            ]
            rows.append(row)
            print(" | ".join(row), flush=True)  # progress: the table follows
    report.table(TABLE, HEADERS, rows)
    if not args.no_write:
        report.write()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
