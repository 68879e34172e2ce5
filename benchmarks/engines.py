"""The scenario table in both engines: MuJoCo, Drake point contact, Drake hydroelastic contact.

Every row is ``kd.sim.simulate(kd.sim.Scenario.line_drawing(**kwargs), seed=0, engine=...,
contact=...)`` with the hybrid controller unchanged (the admittance row: the velocity-level
``AdmittanceController`` through the 1 kHz joint-velocity servo). The metrics are
deterministic for a seed; the RTF column (simulated time / wall time of the loop) is measured in
this process and printed with its ratio to MuJoCo's on the same row.

    python -m benchmarks.engines             # every row, three engines (≈ 10 min)
    python -m benchmarks.engines --quick     # one short nominal row per engine (smoke test)
    python -m benchmarks.engines --sweep     # Drake contact parameters on the nominal 8 N row

Writes the Markdown to ``benchmarks/results/engines.md`` (``--sweep``: ``engines-sweep.md``,
``--quick``: ``engines-quick.md``) with the machine's description.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import kdtransfer as kd
from benchmarks.common import RESULTS_DIR, machine_description
from kdtransfer.sim.drake import DrakeContact

RESULTS = RESULTS_DIR
HYDRO = DrakeContact(model="hydroelastic", resolution_hint=0.001)
ENGINES: list[tuple[str, str, DrakeContact | None]] = [
    ("MuJoCo", "mujoco", None),
    ("Drake point", "drake", DrakeContact()),
    ("Drake hydroelastic", "drake", HYDRO),
]
ADMITTANCE = "admittance"  # a kwargs key: run the AdmittanceController
SCENARIOS: list[tuple[str, dict[str, Any]]] = [
    ("nominal 8 N, 1 kHz", {"force": 8.0}),
    ("nominal 2 N, 1 kHz", {"force": 2.0}),
    ("8 N, 100 Hz ZOH", {"force": 8.0, "controller_rate": 100.0}),
    ("2 N, 100 Hz ZOH", {"force": 2.0, "controller_rate": 100.0}),
    ("friction 0.2", {"force": 8.0, "friction": 0.2}),
    ("friction 0.6", {"force": 8.0, "friction": 0.6}),
    ("surface offset +5 mm", {"force": 8.0, "surface_offset": 0.005}),
    ("surface tilt 5°", {"force": 8.0, "surface_tilt_deg": 5.0}),
    ("arm 20 % heavier than the model", {"force": 8.0, "arm_mass_scale": 1.2}),
    ("joint-torque force source, 8 N", {"force": 8.0, "force_source": "joint_torque"}),
    ("admittance 8 N, 100 Hz velocity servo", {"force": 8.0, ADMITTANCE: True}),
]
HEADERS = [
    "scenario",
    "engine",
    "force RMSE rel.",
    "onset overshoot",
    "path RMSE / max (mm)",
    "losses",
    "chatter gaps",
    "peak (N)",
    "τ viol.",
    "RTF ×",
    "RTF / MuJoCo",
]
SWEEP: list[tuple[str, DrakeContact]] = [
    ("point k 6e3, τ_r 5 ms (default)", DrakeContact()),
    ("point k 6e3, τ_r 1 ms", DrakeContact(relaxation_time=0.001)),
    ("point k 6e3, τ_r 25 ms", DrakeContact(relaxation_time=0.025)),
    ("point k 6e3, τ_r 100 ms (Drake's default)", DrakeContact(relaxation_time=0.1)),
    ("point k 3e3 (2 mm at 6 N)", DrakeContact(stiffness=3e3)),
    ("point k 3e4 (0.2 mm at 6 N)", DrakeContact(stiffness=3e4)),
    ("point k 6e3, lagged, d 5 s/m", DrakeContact(approximation="lagged")),
    ("hydroelastic E 4 MPa, 1 mm mesh", HYDRO),
    ("hydroelastic E 4 MPa, 0.5 mm mesh", DrakeContact(model="hydroelastic")),
    (
        "hydroelastic E 20 MPa, 1 mm mesh",
        DrakeContact(model="hydroelastic", hydroelastic_modulus=2e7, resolution_hint=0.001),
    ),
]


def run(kwargs: dict[str, Any], engine: str, contact: DrakeContact | None) -> kd.sim.TrialResult:
    kw = dict(kwargs)
    controller = None
    rate = kw.get("controller_rate", 1000.0)
    if kw.pop(ADMITTANCE, False):
        rate = kw["controller_rate"] = 100.0
        controller = kd.control.AdmittanceController(kd.sim.default_robot(), dt=1.0 / rate)
    scn = kd.sim.Scenario.line_drawing(**kw)
    return kd.sim.simulate(
        scn, controller=controller, seed=0, engine=engine, contact=contact, raise_on_warning=False
    )


def cells(m: dict[str, float], rtf_base: float) -> list[str]:
    return [
        f"{100 * m['force_rel_rmse']:.2f} %",
        f"{100 * m['overshoot']:.1f} %",
        f"{1e3 * m['path_rmse']:.3f} / {1e3 * m['path_max']:.3f}",
        f"{m['contact_losses']}",
        f"{m['contact_chatter']}",
        f"{m['peak_force']:.2f}",
        f"{m['torque_violations']}",
        f"{m['rtf']:.2f}",
        f"{m['rtf'] / rtf_base:.2f}",
    ]


def table(rows: list[tuple[str, dict[str, Any]]]) -> str:
    lines = ["| " + " | ".join(HEADERS) + " |", "|" + "---|" * len(HEADERS)]
    print("\n".join(lines), flush=True)
    for name, kwargs in rows:
        base = None
        for label, engine, contact in ENGINES:
            m = run(kwargs, engine, contact).metrics
            base = m["rtf"] if base is None else base
            lines.append("| " + " | ".join([name, label, *cells(m, base)]) + " |")
            print(lines[-1], flush=True)
    return "\n".join(lines)


def sweep(kwargs: dict[str, Any]) -> str:
    heads = ["Drake contact", *HEADERS[2:10], "max depth (mm)"]
    lines = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(heads)]
    print("\n".join(lines), flush=True)
    for label, contact in SWEEP:
        m = run(kwargs, "drake", contact).metrics
        row = [label, *cells(m, m["rtf"])[:-1], f"{1e3 * m['max_depth']:.2f}"]
        lines.append("| " + " | ".join(row) + " |")
        print(lines[-1], flush=True)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one short nominal row")
    parser.add_argument("--sweep", action="store_true", help="Drake contact parameters")
    parser.add_argument("--no-write", action="store_true", help="do not write results/")
    args = parser.parse_args(argv)
    short = {
        "force": 8.0,
        "duration": 0.6,
        "length": 0.03,
        "start_height": 0.004,
        "settle_time": 0.2,
    }
    if args.sweep:
        body, name = sweep(short if args.quick else {"force": 8.0}), "engines-sweep"
        title = "Drake contact parameters, nominal 8 N line (12 cm, 3 s), seed 0"
    else:
        rows = [("nominal 8 N, 0.6 s line", short)] if args.quick else SCENARIOS
        body, name = table(rows), "engines"
        title = "Scenarios in MuJoCo and Drake (12 cm line, 3 s, seed 0)"
    if args.quick:
        name += "-quick"
    if not args.no_write:
        RESULTS.mkdir(exist_ok=True)
        info = "\n".join(f"- {k}: {v}" for k, v in machine_description().items())
        cmd = "python -m benchmarks.engines " + " ".join(argv if argv is not None else sys.argv[1:])
        text = f"# {title}\n\n`{cmd.strip()}`\n\n{info}\n\n{body}\n"
        (RESULTS / f"{name}.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
