"""Where the path error on an untold tilt about y comes from (issue 16): the same 12 cm / 8 N
line at 1 kHz (``kd.sim.Scenario.line_drawing(force=8, surface_tilt_deg=θ)``, seed 0) drawn by

* ``estimate``: the default controller (the online slope estimate, the drawing on the told
  plane's coordinates);
* ``estimate + map``: the same with ``SurfaceEstimateSettings(map_reference=True)`` (the
  drawing laid on the estimated plane through the told origin, x → x cos θ);
* ``fresh start + map``: also ``slope_prior=0.25, max_slope_rate=1.0`` (the estimate learns
  from its first samples instead of lagging from 0 over 4 mm of sliding);
* ``true slope from DRAW`` / ``… from contact``: oracles — the controller's slope state is set
  to the true slope (−tan θ, 0) on every tick from the first DRAW (or RAMP_UP) tick on, with
  ``max_slope_rate = 0`` so that the estimator does not move it, and ``map_reference`` on;
  they show what the law could reach if the slope were known at that moment.

Printed: whole-stroke path RMSE / max (mm, in the true surface's coordinates), force relative
RMSE, joint-speed violations, and the along-stroke error e_x (mm) at every 10 % of the stroke.
Deterministic for the seed (no wall-clock quantity).

    python -m benchmarks.untold_path_sources [--tilts 15 -15 10]
"""

from __future__ import annotations

import argparse
import math
import warnings

import numpy as np

import kdtransfer as kd
from kdtransfer.control.hybrid import HybridForcePositionController
from kdtransfer.control.shared.contact_laws import STATE
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.interface.messages import ContactPhase
from kdtransfer.sim.metrics import planned_stroke

GX = STATE.index("gx")


class SlopeOracle(HybridForcePositionController):
    """The default controller whose slope state is overwritten with ``slope`` once the phase
    reaches one of ``from_phases`` (a diagnostic, not a controller)."""

    def __init__(self, *args, slope: float, from_phases: tuple[ContactPhase, ...], **kw) -> None:
        super().__init__(*args, **kw)
        self.slope, self.from_phases, self.on = slope, from_phases, False

    def step(self, state, setpoint):  # type: ignore[no-untyped-def]
        if self.on:
            self._state[GX] = self.slope
        out = super().step(state, setpoint)
        self.on = self.on or out.info.get("phase") in self.from_phases
        return out


def run(tilt: float, mode: str) -> str:
    robot = kd.robot.kinova_gen2()
    common = {"dt": 1e-3, "surface": robot.default_surface()}
    if mode == "estimate":
        ctrl = HybridForcePositionController(robot, **common)
    elif mode == "estimate + map":
        settings = SurfaceEstimateSettings(map_reference=True)
        ctrl = HybridForcePositionController(robot, surface_estimate=settings, **common)
    elif mode == "fresh start + map":
        settings = SurfaceEstimateSettings(map_reference=True, slope_prior=0.25, max_slope_rate=1.0)
        ctrl = HybridForcePositionController(robot, surface_estimate=settings, **common)
    else:
        phases = (ContactPhase.DRAW,)
        if mode.endswith("contact"):
            phases = (ContactPhase.RAMP_UP, ContactPhase.DRAW)
        settings = SurfaceEstimateSettings(map_reference=True, max_slope_rate=0.0)
        ctrl = SlopeOracle(
            robot,
            slope=-math.tan(math.radians(tilt)),
            from_phases=phases,
            surface_estimate=settings,
            **common,
        )
    scn = kd.sim.Scenario.line_drawing(force=8.0, surface_tilt_deg=tilt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", kd.sim.StrokeNotStartedWarning)
        res = kd.sim.simulate(scn, controller=ctrl, seed=0, raise_on_warning=False)
    m = res.metrics
    _, p_ref, idx = planned_stroke(res)
    ok = idx >= 0
    e = res.tip_true_surface[idx[ok], 0] - p_ref[ok, 0]
    marks = [e[min(len(e) - 1, round(f * (len(e) - 1)))] for f in np.linspace(0, 1, 11)]
    return (
        f"| {tilt:+.0f}° | {mode} | {1e3 * m['path_rmse']:.2f} / {1e3 * m['path_max']:.2f} "
        f"| {100 * m['force_rel_rmse']:.1f} % | {m['velocity_violations']} | "
        + " ".join(f"{1e3 * x:+.1f}" for x in marks)
        + " |"
    )


MODES = (
    "estimate",
    "estimate + map",
    "fresh start + map",
    "true slope from DRAW",
    "true slope from contact",
)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tilts", type=float, nargs="*", default=[15.0, -15.0, 10.0, -10.0])
    a = ap.parse_args(argv)
    print(
        "| tilt about y | controller | path RMSE / max (mm) | force rel. RMSE | v violations "
        "| e_x (mm) at 0, 10, …, 100 % of the stroke |\n|---|---|---|---|---|---|",
        flush=True,
    )
    for tilt in a.tilts:
        for mode in MODES:
            print(run(tilt, mode), flush=True)


if __name__ == "__main__":
    main()
