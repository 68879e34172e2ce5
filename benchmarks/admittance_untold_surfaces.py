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

``--nominal`` runs the admittance controller's nominal rows instead (8 N and 2 N lines, the
untold 5° tilt and ±5 mm offsets of README's "before → after" table).
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings
from typing import Any

import kdtransfer as kd
from benchmarks.untold_surfaces import HEADER, ROWS
from kdtransfer.control.admittance.controller import AdmittanceController
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings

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
    a = ap.parse_args(argv)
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
