"""Closed-loop drawing metrics of the hybrid controller over the standard MuJoCo scenarios.

Prints the Markdown table that README's "The simulation" section shows: for each scenario,
``kd.sim.simulate(kd.sim.Scenario.line_drawing(**kwargs), seed=0)`` and its metrics (the last
rows on other arms, ``robot=kd.robot.ur5()`` / ``panda()``, and other surfaces the controller is
told about, ``surface=`` a whiteboard or a plane tilted 20° about world y). The
metrics are deterministic for a seed (no wall-clock quantity in the table). "drawn" is
``draw_completion``; force and path errors are over the whole planned stroke (an undrawn tick
counts, see ``kdtransfer.sim.metrics``); the DRAW-only column keeps the older scores.

    python -m benchmarks.scenario_table            # every row
    python -m benchmarks.scenario_table --quick    # one short nominal row (smoke test)
    python -m benchmarks.scenario_table --surfaces # untold tilts, offsets, cylinder, sphere
    python -m benchmarks.scenario_table --compare-solver Newton

``--compare-solver`` runs every scenario twice, with the scene's constraint solver (CG, see
``kdtransfer.robot.mjcf``) and with the named MuJoCo solver swapped into the compiled model,
and prints how far apart the two runs are: the largest difference of the pen's contact force
and of the joint angles over the run, and of the table's metrics.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from collections.abc import Iterator
from typing import Any

import mujoco

import kdtransfer as kd
import kdtransfer.sim.runner as sim_runner

SCENARIOS: list[tuple[str, dict[str, Any]]] = [
    ("nominal 8 N, 1 kHz", {"force": 8.0}),
    ("nominal 2 N, 1 kHz", {"force": 2.0}),
    ("8 N, 100 Hz ZOH", {"force": 8.0, "controller_rate": 100.0}),
    ("2 N, 100 Hz ZOH", {"force": 2.0, "controller_rate": 100.0}),
    ("surface offset +5 mm", {"force": 8.0, "surface_offset": 0.005}),
    ("surface offset −5 mm", {"force": 8.0, "surface_offset": -0.005}),
    ("friction 0.2", {"force": 8.0, "friction": 0.2}),
    ("friction 0.6", {"force": 8.0, "friction": 0.6}),
    ("surface tilt 5°", {"force": 8.0, "surface_tilt_deg": 5.0}),
    ("arm 20 % heavier than the model", {"force": 8.0, "arm_mass_scale": 1.2}),
    ("nominal 5 N", {"force": 5.0}),
    ("UR5, 5 N (its default surface)", {"force": 5.0, "robot": "ur5"}),
    ("Franka Panda, 5 N (its default surface)", {"force": 5.0, "robot": "panda"}),
    ("whiteboard (vertical, told), 5 N", {"force": 5.0, "surface": "whiteboard"}),
    ("plane tilted 20° (told), 5 N", {"force": 5.0, "surface": "tilt_20"}),
]
#: Surfaces the controller is told about, by name (``"surface"`` in a row's kwargs).
TOLD_SURFACES = {
    "whiteboard": lambda: kd.control.SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0)),
    "tilt_20": lambda: kd.control.SurfaceFrame.from_normal(
        (0.45, 0.0, 0.0), (math.sin(math.radians(20.0)), 0.0, math.cos(math.radians(20.0)))
    ),
}
# surfaces the controller is not told about (issue 16's "done when" set), relative to the
# nominal surface (the Gen2's mat unless a row names another)
UNTOLD_SURFACES: list[tuple[str, dict[str, Any]]] = [
    ("tilt +15° about y", {"force": 8.0, "surface_tilt_deg": 15.0}),
    ("tilt −15° about y", {"force": 8.0, "surface_tilt_deg": -15.0}),
    ("tilt +15° about x", {"force": 8.0, "surface_tilt_deg": 15.0, "surface_tilt_axis_deg": 0.0}),
    ("offset +1 cm", {"force": 8.0, "surface_offset": 0.01}),
    ("offset −1 cm", {"force": 8.0, "surface_offset": -0.01}),
    ("cylinder r = 0.3 m", {"force": 8.0, "surface_shape": "cylinder", "surface_radius": 0.3}),
    ("sphere r = 0.3 m", {"force": 8.0, "surface_shape": "sphere", "surface_radius": 0.3}),
    (
        "whiteboard (told), offset +1 cm, 5 N",
        {"force": 5.0, "surface": "whiteboard", "surface_offset": 0.01},
    ),
    (
        "UR5 (its default surface), sphere r = 0.3 m, 5 N",
        {"force": 5.0, "robot": "ur5", "surface_shape": "sphere", "surface_radius": 0.3},
    ),
]
HEADER = (
    "| scenario | drawn | force RMSE (N) | rel. | onset overshoot | path RMSE / max (mm) "
    "| DRAW-only force rel. / path RMSE (mm) "
    "| contact losses | peak (N) | τ violations | MuJoCo warnings |\n"
    "|---|---|---|---|---|---|---|---|---|---|---|"
)
COMPARED = ("force_rmse", "overshoot", "path_rmse", "path_max", "peak_force")
SOLVERS = {"Newton": mujoco.mjtSolver.mjSOL_NEWTON, "PGS": mujoco.mjtSolver.mjSOL_PGS}


def simulate(kwargs: dict[str, Any], seed: int = 0) -> kd.sim.TrialResult:
    kwargs = dict(kwargs)
    if "robot" in kwargs:  # a kd.robot constructor's name
        kwargs["robot"] = getattr(kd.robot, kwargs["robot"])()
    if "surface" in kwargs:  # a name of TOLD_SURFACES
        kwargs["surface"] = TOLD_SURFACES[kwargs["surface"]]()
    scn = kd.sim.Scenario.line_drawing(**kwargs)
    return kd.sim.simulate(scn, seed=seed, raise_on_warning=False)


def row(name: str, kwargs: dict[str, Any], seed: int = 0) -> str:
    m = simulate(kwargs, seed).metrics
    return (
        f"| {name} | {100 * m['draw_completion']:.1f} % | {m['force_rmse']:.3f} "
        f"| {100 * m['force_rel_rmse']:.1f} % "
        f"| {100 * m['overshoot']:.1f} % | {1e3 * m['path_rmse']:.2f} / {1e3 * m['path_max']:.2f} "
        f"| {100 * m['draw_force_rel_rmse']:.1f} % / {1e3 * m['draw_path_rmse']:.2f} "
        f"| {m['contact_losses']} | {m['peak_force']:.2f} | {m['torque_violations']} "
        f"| {m['mujoco_warnings']} |"
    )


@contextlib.contextmanager
def solver_swapped(solver: mujoco.mjtSolver) -> Iterator[None]:
    """Inside: every scene ``simulate`` builds runs with ``solver`` (set on the compiled model)."""
    build = sim_runner.build_scene

    def build_with_solver(*args: Any, **kwargs: Any) -> Any:
        scene = build(*args, **kwargs)
        scene.model.opt.solver = solver
        return scene

    sim_runner.build_scene = build_with_solver
    try:
        yield
    finally:
        sim_runner.build_scene = build


def compare_row(name: str, kwargs: dict[str, Any], solver: str, seed: int = 0) -> str:
    a = simulate(kwargs, seed)
    with solver_swapped(SOLVERS[solver]):
        b = simulate(kwargs, seed)
    n = min(a.n_ticks, b.n_ticks)
    d_force = abs(a.contact_force[:n] - b.contact_force[:n]).max()
    d_q = abs(a.q[:n] - b.q[:n]).max()
    d_metric = max(abs(a.metrics[k] - b.metrics[k]) for k in COMPARED)
    losses = f"{a.metrics['contact_losses']} / {b.metrics['contact_losses']}"
    return f"| {name} | {d_force:.1e} | {d_q:.1e} | {d_metric:.1e} | {losses} |"


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one short nominal scenario")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--surfaces", action="store_true", help="the untold tilts, offsets and curved surfaces"
    )
    parser.add_argument(
        "--compare-solver",
        choices=sorted(SOLVERS),
        help="differences between the scene's CG solver and this one, per scenario",
    )
    args = parser.parse_args(argv)
    rows = [("nominal 8 N, 0.6 s line", {"force": 8.0, "duration": 0.6, "length": 0.03})]
    if not args.quick:
        rows = UNTOLD_SURFACES if args.surfaces else SCENARIOS
    if args.compare_solver:
        header = (
            f"| scenario (CG vs {args.compare_solver}) | max ΔF (N) | max Δq (rad) "
            f"| max Δ metric ({', '.join(COMPARED)}) | contact losses |\n|---|---|---|---|---|"
        )
        lines = [header]
        print(header, flush=True)
        for name, kwargs in rows:
            lines.append(compare_row(name, kwargs, args.compare_solver, args.seed))
            print(lines[-1], flush=True)
        return "\n".join(lines)
    lines = [HEADER]
    print(HEADER, flush=True)
    for name, kwargs in rows:
        lines.append(row(name, kwargs, args.seed))
        print(lines[-1], flush=True)
    return "\n".join(lines)


if __name__ == "__main__":
    main()
