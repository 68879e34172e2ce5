"""Where the force error on an untold tilt comes from (issue 16): one 12 cm stroke at 8 N per
tilt, and over its DRAW ticks the split of the true-normal force error into

* ``meas − true``: the controller's reading (the force along the *told* normal) minus the
  true normal force (the sensor sees N cos θ ± μ N sin θ: projection + friction);
* ``ref − meas``: what the force loop itself leaves (the surface moving along the told normal
  under the sliding pen, ż = slope · v, is a disturbance it has to reject);
* the pen axis' largest angle to the true normal in DRAW (deg), and the tip's mean speed along
  the told normal.

Each tilt is run with the controller's online surface estimate ("estimate") and without it
("told plane", ``SurfaceEstimateSettings(enabled=False)``: the controller before the estimate).
The −15° stroke gets a 6 s approach timeout (its start point is 16 mm below the told plane).

    python benchmarks/surface_error_sources.py [--rate 1000] [--tilts 0 5 10 15 -15]
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

import kdtransfer as kd
from kdtransfer.control import SurfaceEstimateSettings
from kdtransfer.control.hybrid import HybridForcePositionController
from kdtransfer.interface.messages import ContactPhase


def split(tilt: float, rate: float, axis: float, estimate: bool, seed: int = 0) -> str:
    scn = kd.sim.Scenario.line_drawing(
        force=8.0, surface_tilt_deg=tilt, surface_tilt_axis_deg=axis, controller_rate=rate
    )
    scn = dataclasses.replace(scn, approach_timeout=6.0)
    robot = kd.robot.kinova_gen2()
    ctrl = HybridForcePositionController(
        robot,
        dt=1.0 / rate,
        surface=robot.default_surface(),
        surface_estimate=SurfaceEstimateSettings(enabled=estimate),
    )
    res = kd.sim.simulate(scn, controller=ctrl, seed=seed, raise_on_warning=False)
    m = res.metrics
    draw = res.phase_mask(ContactPhase.DRAW)
    ref = res.setpoint_force[draw]
    true = res.contact_force[draw]
    meas = res.measured_force[draw]
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    n_true = res.true_surface.normal
    axis_err = np.degrees(np.arccos(np.clip(-res.tip_rot[draw][:, :, 2] @ n_true, -1, 1)))
    zdot = np.gradient(res.tip_surface[:, 2], res.t)[draw]
    mode = "estimate" if estimate else "told plane"
    return (
        f"| {tilt:+.0f}° | {mode} | {100 * m['draw_completion']:.1f} % "
        f"| {100 * m['force_rel_rmse']:.1f} % | {100 * rms(true - ref) / 8:.1f} % "
        f"| {100 * np.mean(meas - true) / 8:+.1f} % / {100 * rms(meas - true) / 8:.1f} % "
        f"| {100 * np.mean(ref - meas) / 8:+.1f} % / {100 * rms(ref - meas) / 8:.1f} % "
        f"| {np.max(axis_err):.2f} | {1e3 * np.mean(zdot):+.2f} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--axis", type=float, default=90.0)
    ap.add_argument("--tilts", type=float, nargs="*", default=[0.0, 5.0, 10.0, 15.0, -15.0])
    a = ap.parse_args()
    print(
        "| tilt | controller | drawn | whole-stroke rel. | DRAW true−ref RMS "
        "| meas−true mean / RMS | ref−meas mean / RMS | pen axis to true n̂, max (°) "
        "| mean ż told (mm/s) |\n"
        "|---|---|---|---|---|---|---|---|---|"
    )
    for tilt in a.tilts:
        for estimate in (False, True):
            print(split(tilt, a.rate, a.axis, estimate), flush=True)


if __name__ == "__main__":
    main()
