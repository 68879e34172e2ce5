"""Contact onset against surface stiffness, in both engines, with and without the touch-down law.

For each engine and surface — *stiff* (≈ 0.2 mm sink at 6 N, a hard table), *nominal* (each
engine's default) and *soft* (≈ 2 mm at 6 N, softer than the mat) — the hybrid controller draws
a 4 cm line in 1 s at 2 N and at 8 N (``Scenario.line_drawing``, seed 0; approach from 15 mm at
the controller's approach speed) and the table prints the onset overshoot (peak force between
first contact and 0.3 s after DRAW starts, over the reference) with the default controller and
with its touch-down law switched off (``TouchdownSettings(h_land=0, ramp_end_time=0)``: the
controller before the law, same process), the impact peak (the largest force over the first
50 ms of contact, law on and off), the peak force, contact losses and short gaps (chatter),
the force and path RMSE of the stroke and the time from the start to DRAW (law on / off). The
sink column is
*measured* on the engine alone (:func:`static_sink`): the arm, at rest with the tip touching the
surface, is held by τ = g(q) + Jᵀ(−6 N·n̂ − c·ṗ) (gravity from the controller's model, tip
damping c = 300 N·s/m) for 0.5 s; the sink is the tip's depth below the surface at the end.

Surfaces per engine:

* MuJoCo: stiff = MuJoCo's default ``solimp`` (0.9, 0.95, 0.001) on the pen contact; nominal =
  the MJCF's compliant tip (solimp (0, 0.95, 0.002)); soft = solimp (0, 0.95, 0.004);
* MuJoCo stiff, progressive: solimp (0, 0.95, 0.0002) — the nominal tip's impedance curve over
  a tenth of its width (0.17 mm at 6 N);
* Drake point: ``DrakeContact.for_sink(2e-4)`` / the default (6e3 N/m) / ``for_sink(2e-3)``;
  and the stiff surface with a 1 ms SAP relaxation time (and with ``tamsi``);
* Drake hydroelastic: ``DrakeContact.for_sink(2e-4, model="hydroelastic")`` (E ≈ 48 MPa) /
  E = 4 MPa; no soft row: 2 mm is the whole 2 mm tip radius (the tip would sink through its
  own pressure-field mesh, ``DrakeContact.for_sink`` refuses it).

    python -m benchmarks.onset_stiffness            # the table (≈ 5 min on 2 cores)
    python -m benchmarks.onset_stiffness --quick    # MuJoCo and Drake point, stiff only

Writes ``benchmarks/results/onset_stiffness.md`` (``-quick``) with the machine's description.
The controller is whatever ``kd.sim.simulate`` builds by default, so re-running this after a
change of the approach law shows its effect.
"""

from __future__ import annotations

import argparse
import math
import os
from typing import Any

import numpy as np

import kdtransfer as kd
from benchmarks.common import RESULTS_DIR, machine_description
from kdtransfer.control import HybridForcePositionController, TouchdownSettings
from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.sim.drake import DrakeContact
from kdtransfer.sim.metrics import CONTACT_EPS_N

RESULTS = RESULTS_DIR
LINE = {"length": 0.04, "duration": 1.0}
FORCES = (2.0, 8.0)
SINK_LOAD_N = 6.0
STATIC_PRESS_S = 0.5  # s
STATIC_DAMPING = 300.0  # N·s/m, tip damping of the static press
# (engine label, surface, engine, scenario fields, DrakeContact or None)
SURFACES: list[tuple[str, str, str, dict[str, Any], DrakeContact | None]] = [
    ("MuJoCo", "stiff", "mujoco", {"surface_solimp": (0.9, 0.95, 0.001)}, None),
    ("MuJoCo", "nominal", "mujoco", {}, None),
    ("MuJoCo", "soft", "mujoco", {"surface_solimp": (0.0, 0.95, 0.004)}, None),
    ("MuJoCo", "stiff, progressive", "mujoco", {"surface_solimp": (0.0, 0.95, 0.0002)}, None),
    ("Drake point", "stiff", "drake", {}, DrakeContact.for_sink(2e-4)),
    (
        "Drake point",
        "stiff, τ_r 1 ms",
        "drake",
        {},
        DrakeContact.for_sink(2e-4, relaxation_time=0.001),
    ),
    (
        "Drake point",
        "stiff, tamsi",
        "drake",
        {},
        DrakeContact.for_sink(2e-4, approximation="tamsi"),
    ),
    ("Drake point", "nominal", "drake", {}, DrakeContact()),
    ("Drake point", "soft", "drake", {}, DrakeContact.for_sink(2e-3)),
    (
        "Drake hydroelastic",
        "stiff",
        "drake",
        {},
        DrakeContact.for_sink(2e-4, model="hydroelastic", resolution_hint=0.001),
    ),
    (
        "Drake hydroelastic",
        "nominal",
        "drake",
        {},
        DrakeContact(model="hydroelastic", resolution_hint=0.001),
    ),
]
HEADERS = [
    "engine",
    "surface",
    "sink at 6 N (mm)",
    "F (N)",
    "onset overshoot (law off)",
    "impact peak, first 50 ms (N) (law off)",
    "peak (N)",
    "losses",
    "chatter gaps",
    "force RMSE rel. (law off)",
    "path RMSE (mm)",
    "time to DRAW (s) (law off)",
]
LAW_OFF = TouchdownSettings(h_land=0.0, ramp_end_time=0.0)
IMPACT_WINDOW_S = 0.05  # s


def run(
    force: float,
    engine: str,
    fields: dict[str, Any],
    contact: Any,
    touchdown: TouchdownSettings | None = None,
) -> kd.sim.TrialResult:
    scn = kd.sim.Scenario.line_drawing(force=force, **LINE, **fields)
    ctrl = None
    if touchdown is not None:
        ctrl = HybridForcePositionController(
            kd.sim.default_robot(), dt=1.0 / scn.controller_rate, touchdown=touchdown
        )
    return kd.sim.simulate(
        scn, controller=ctrl, seed=0, engine=engine, contact=contact, raise_on_warning=False
    )


def impact_peak(res: kd.sim.TrialResult) -> float:
    """Largest true contact force (N) over the first ``IMPACT_WINDOW_S`` of contact (the
    impact peaks a quarter period after first contact, 14 ms on the stiff surfaces)."""
    f = res.contact_force
    touching = np.flatnonzero(f > CONTACT_EPS_N)
    if not touching.size:
        return math.nan
    t0 = res.t[touching[0]]
    win = (res.t >= t0) & (res.t <= t0 + IMPACT_WINDOW_S)
    return float(f[win].max())


def static_sink(
    engine: str, fields: dict[str, Any], contact: Any, load: float = SINK_LOAD_N
) -> float:
    """Depth (m) of the tip below the surface after 0.5 s of a static press of ``load`` N (see
    the module docstring), stepped through the engine interface."""
    robot = kd.sim.default_robot()
    scn = kd.sim.Scenario.line_drawing(**fields)
    eng = kd.sim.make_engine(scn, engine, contact)
    eng.reset(start_posture(robot, xy=(0.0, 0.0), height=0.0))
    n = eng.surface.normal
    for _ in range(round(STATIC_PRESS_S / eng.dt)):
        q, v = eng.qpos, eng.qvel
        jac = robot.tip_jacobian(q)[:3]
        f = -load * n - STATIC_DAMPING * (jac @ v)
        eng.ctrl[:] = robot.gravity(q) + jac.T @ f
        eng.step()
    return float(-(eng.tip_pos - eng.surface.origin) @ n)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="stiff surfaces, two engines")
    parser.add_argument("--no-write", action="store_true", help="do not write results/")
    args = parser.parse_args(argv)
    surfaces = SURFACES
    if args.quick:
        surfaces = [s for s in SURFACES if s[1] == "stiff" and s[0] != "Drake hydroelastic"]
    loads = [os.getloadavg()[0]]
    lines = ["| " + " | ".join(HEADERS) + " |", "|" + "---|" * len(HEADERS)]
    print("\n".join(lines), flush=True)
    for label, surface, engine, fields, contact in surfaces:
        depth = static_sink(engine, fields, contact)
        for force in FORCES:
            res = run(force, engine, fields, contact)
            off = run(force, engine, fields, contact, LAW_OFF)
            m, m0 = res.metrics, off.metrics
            row = [
                label,
                surface,
                f"{1e3 * depth:.2f}",
                f"{force:g}",
                f"{100 * m['overshoot']:.1f} % ({100 * m0['overshoot']:.1f} %)",
                f"{impact_peak(res):.2f} ({impact_peak(off):.2f})",
                f"{m['peak_force']:.2f}",
                f"{m['contact_losses']}",
                f"{m['contact_chatter']}",
                f"{100 * m['force_rel_rmse']:.2f} % ({100 * m0['force_rel_rmse']:.2f} %)",
                f"{1e3 * m['path_rmse']:.3f}",
                f"{res.stroke_start:.2f} ({off.stroke_start:.2f})",
            ]
            lines.append("| " + " | ".join(row) + " |")
            print(lines[-1], flush=True)
    loads.append(os.getloadavg()[0])
    if not args.no_write:
        RESULTS.mkdir(exist_ok=True)
        name = "onset_stiffness" + ("-quick" if args.quick else "")
        info = "\n".join(f"- {k}: {v}" for k, v in machine_description().items())
        cmd = "python -m benchmarks.onset_stiffness" + (" --quick" if args.quick else "")
        text = (
            f"# Contact onset against surface stiffness (4 cm line in 1 s, seed 0)\n\n"
            f"`{cmd}`\n\n{info}\n- 1-min load average at start / end: {loads[0]:.1f} / "
            f"{loads[1]:.1f}\n\n" + "\n".join(lines) + "\n"
        )
        (RESULTS / f"{name}.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
