"""Whole-stroke scores on surfaces the controller is not told about (issue 16), with and
without the kernel's online surface estimate (``kdtransfer.control.shared.surface_law``).

Each row is ``kd.sim.simulate(kd.sim.Scenario.line_drawing(force=8, **row), seed=0)`` (12 cm
line at 8 N on the Gen2's mat; tilts about the mat's y axis unless "about x"), run by a
``HybridForcePositionController`` with ``SurfaceEstimateSettings()`` (the default: the first
columns), ``SurfaceEstimateSettings(slope_prior=0.25, max_slope_rate=1.0)`` ("fresh start":
the estimate learns from its first samples), ``SurfaceEstimateSettings(map_reference=True)``
("map_reference": the drawing laid on the estimated plane) and
``SurfaceEstimateSettings(enabled=False)`` ("told plane", the controller before the
estimate), at 1 kHz and at 100 Hz (ZOH). Scores are over the whole planned stroke in the true
surface's coordinates (``kdtransfer.sim.metrics``): drawn = ``draw_completion``, force =
relative RMSE of the true normal force, path = RMSE / max (mm), losses, joint-speed (v) and
torque (τ) limit violations. Deterministic for the seed (no wall-clock quantity).

    python -m benchmarks.untold_surfaces                 # both rates, the four controllers
    python -m benchmarks.untold_surfaces --rate 1000 --only estimate
"""

from __future__ import annotations

import argparse
import warnings
from typing import Any

import kdtransfer as kd
from kdtransfer.control.hybrid import HybridForcePositionController
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings

ROWS: list[tuple[str, dict[str, Any]]] = [
    ("told plane (nominal)", {}),
    ("tilt +5° about y", {"surface_tilt_deg": 5.0}),
    ("tilt −5° about y", {"surface_tilt_deg": -5.0}),
    ("tilt +10° about y", {"surface_tilt_deg": 10.0}),
    ("tilt −10° about y", {"surface_tilt_deg": -10.0}),
    ("tilt +15° about y", {"surface_tilt_deg": 15.0}),
    ("tilt −15° about y", {"surface_tilt_deg": -15.0}),
    ("tilt +15° about x", {"surface_tilt_deg": 15.0, "surface_tilt_axis_deg": 0.0}),
    ("tilt −15° about x", {"surface_tilt_deg": -15.0, "surface_tilt_axis_deg": 0.0}),
    ("offset +1 cm", {"surface_offset": 0.01}),
    ("offset −1 cm", {"surface_offset": -0.01}),
    ("cylinder r = 0.3 m", {"surface_shape": "cylinder", "surface_radius": 0.3}),
    ("sphere r = 0.3 m", {"surface_shape": "sphere", "surface_radius": 0.3}),
]
MODES = {
    "estimate": SurfaceEstimateSettings(),
    "fresh start": SurfaceEstimateSettings(slope_prior=0.25, max_slope_rate=1.0),
    "map_reference": SurfaceEstimateSettings(map_reference=True),
    "told plane": SurfaceEstimateSettings(enabled=False),
}
HEADER = (
    "| surface | rate | drawn | force rel. RMSE | path RMSE / max (mm) | losses "
    "| v / τ violations | fresh start: drawn, force, path RMSE (mm), v viol. "
    "| map_reference: drawn, force, path RMSE (mm), v viol. "
    "| told plane: drawn, force, path RMSE (mm), v viol. |\n"
    "|---|---|---|---|---|---|---|---|---|---|"
)


def run(kwargs: dict[str, Any], rate: float, settings: SurfaceEstimateSettings) -> dict:
    scn = kd.sim.Scenario.line_drawing(force=8.0, controller_rate=rate, **kwargs)
    robot = kd.robot.kinova_gen2()
    ctrl = HybridForcePositionController(
        robot, dt=1.0 / rate, surface=robot.default_surface(), surface_estimate=settings
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kd.sim.StrokeNotStartedWarning)
        return kd.sim.simulate(scn, controller=ctrl, seed=0, raise_on_warning=False).metrics


def row(name: str, kwargs: dict[str, Any], rate: float, modes: list[str]) -> str:
    """One table row: the first mode in full, the others as (drawn, force, path RMSE)."""
    ms = [run(kwargs, rate, MODES[mode]) for mode in modes]
    m = ms[0]
    cells = [
        f"{100 * m['draw_completion']:.1f} %",
        f"{100 * m['force_rel_rmse']:.1f} %",
        f"{1e3 * m['path_rmse']:.2f} / {1e3 * m['path_max']:.2f}",
        f"{m['contact_losses']}",
        f"{m['velocity_violations']} / {m['torque_violations']}",
    ]
    cells += [
        f"{100 * o['draw_completion']:.1f} %, {100 * o['force_rel_rmse']:.1f} %, "
        f"{1e3 * o['path_rmse']:.2f}, {o['velocity_violations']}"
        for o in ms[1:]
    ]
    return f"| {name} | {rate:.0f} Hz | " + " | ".join(cells) + " |"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate", type=float, nargs="*", default=[1000.0, 100.0])
    ap.add_argument("--only", choices=sorted(MODES), default=None)
    ap.add_argument("--rows", nargs="*", default=None, help="row names to run (default: all)")
    a = ap.parse_args(argv)
    modes = [a.only] if a.only else list(MODES)
    print(HEADER if not a.only else f"(only {a.only}: the first five columns)", flush=True)
    for rate in a.rate:
        for name, kwargs in ROWS:
            if a.rows and name not in a.rows:
                continue
            print(row(name, kwargs, rate, modes), flush=True)


if __name__ == "__main__":
    main()
