"""Off-nominal closed loops of the admittance controller (issue 15): README's table.

Each row is ``kd.sim.simulate(scenario, controller=AdmittanceController(robot, **kwargs),
seed=0)`` at 100 Hz through the velocity servo, wrapped in ``kd.sim.recording.OutputRecorder``
(every output kept) and, where the row says so, in ``kd.sim.sensor_faults.FaultySensor`` (a
bias on the force reading or its sign flipped). Columns: the largest |q̇_i| / v̄_i of the
simulated arm after the first 20 ms, ticks with q out of range, the peak true contact force,
the cap + 0.5 N bound, whether the stroke was drawn (DRAW for ≥ 95 % of the reference), the
flags raised on any tick and the statuses seen. Deterministic for the seed (no wall-clock quantity).

    python -m benchmarks.admittance_safety_table            # every row
    python -m benchmarks.admittance_safety_table --quick    # the clean row only (smoke test)
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import numpy as np

import kdtransfer as kd
from kdtransfer.control import AdmittanceController, ControlFlag, SurfaceFrame
from kdtransfer.sim.recording import OutputRecorder
from kdtransfer.sim.sensor_faults import FaultySensor


def rows() -> list[tuple[str, kd.sim.Scenario, dict[str, Any]]]:
    line = kd.sim.Scenario.line_drawing
    short: dict[str, Any] = {"length": 0.06, "duration": 1.5, "controller_rate": 100}
    told = kd.sim.true_surface
    return [
        (
            "repro: 20 N request, force_cap 15",
            line(force=20, controller_rate=100),
            {"force_cap": 15},
        ),
        (
            "repro: told 20° plane, start 3 cm above the table",
            line(
                force=5,
                length=0.08,
                surface_tilt_deg=20,
                start_height=0.03,
                approach_timeout=6,
                controller_rate=100,
            ),
            {"surface": told(0, 20)},
        ),
        (
            "told 30° plane, start 10 cm above",
            line(force=5, surface_tilt_deg=30, start_height=0.1, approach_timeout=10, **short),
            {"surface": told(0, 30)},
        ),
        (
            "start 10 cm off the first setpoint in the plane",
            line(force=5, approach_timeout=10, **short),
            {"surface": SurfaceFrame(origin=np.array([0.55, 0.0, 0.0]))},
        ),
        (
            "told −30° plane, start 5 cm above (wrist passes q₅ = π)",
            line(force=5, surface_tilt_deg=-30, start_height=0.05, approach_timeout=10, **short),
            {"surface": told(0, -30)},
        ),
        ("45 N request (3× the cap)", line(force=45, **short), {"force_cap": 15}),
        (
            "reference at 0.3 m/s (16 cm in 1 s)",
            line(force=5, length=0.16, duration=1.0, controller_rate=100),
            {},
        ),
        ("force sensor bias +1 N", line(force=5, **short), {"fault": ("bias", 1.0)}),
        (
            "sign-flipped force sensor",
            line(force=5, approach_timeout=3, **short),
            {"fault": ("sign_flip", 0.0)},
        ),
        (
            "force reading frozen 0.3 s into the stroke",
            line(force=5, sensor_dropout=(0.3, 1.2), sensor_dropout_mode="frozen", **short),
            {},
        ),
        (
            "untold surface offset −1 cm",
            line(force=5, surface_offset=-0.01, approach_timeout=6, **short),
            {},
        ),
        ("untold surface offset +1 cm", line(force=5, surface_offset=0.01, **short), {}),
        (
            "stiff surface (MuJoCo default solimp), 5 N",
            line(force=5, surface_solimp=(0.9, 0.95, 0.001), **short),
            {},
        ),
        (
            "friction 0.6, 15 N request, cap 15",
            line(force=15, friction=0.6, **short),
            {"force_cap": 15},
        ),
        ("clean 5 N, 6 cm", line(force=5, **short), {}),
    ]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the clean row only")
    args = parser.parse_args(argv)
    robot = kd.sim.default_robot()
    table = rows()[-1:] if args.quick else rows()
    print(
        "| scenario | max \\|q̇\\|/limit | q violations | peak force (N) | cap + 0.5 "
        "| stroke drawn | flags raised | statuses |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for name, scn, kwargs in table:
        kw = dict(kwargs)
        fault = kw.pop("fault", None)
        inner: Any = AdmittanceController(robot, **kw)
        if fault is not None:
            inner = FaultySensor(inner, fault[0], bias=fault[1])
        ctrl = OutputRecorder(inner)
        res = kd.sim.simulate(scn, controller=ctrl, raise_on_warning=False)
        m = res.metrics
        raised = ctrl.raised_flags()
        statuses = sorted(s.name for s in ctrl.statuses())
        speed = float((np.abs(res.v[res.t >= 0.02]) / robot.limits.velocity).max())
        drawn = m["draw_time"] >= 0.95 * scn.resolved_reference().t1
        flags = "/".join(f.name for f in ControlFlag if f and f in raised) or "—"
        print(
            f"| {name} | {speed:.2f} | {m['position_violations']} | {m['peak_force']:.2f} "
            f"| {ctrl.force_cap + 0.5:.1f} | {'yes' if drawn else 'no'} | {flags} "
            f"| {', '.join(statuses)} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
