"""Off-nominal safety and honest-status baseline: failing episodes per family and invariant.

Runs the first N seeded episodes of each family of :mod:`kdtransfer.sim.off_nominal` (the
hybrid controller in MuJoCo at 1 kHz and 100 Hz, the admittance controller in MuJoCo at 100 Hz,
the hybrid controller on the Pinocchio spring-contact plant), checks every invariant of
:mod:`kdtransfer.sim.invariants` on every tick after the first 20 ms, and prints

1. family × invariant: the number of failing episodes out of N and the worst value over all
   N episodes (ratios for speed, torque, torque rate; rad past a joint limit; N over the
   cap; ticks without the required flag for the honesty checks), and the clean-nominal
   false-alarm count;
2. family × case: failing episodes and which invariants failed.

    python -m benchmarks.off_nominal                  # 20 episodes per family
    python -m benchmarks.off_nominal --per-family 60
    python -m benchmarks.off_nominal --quick          # 1 episode of two families (smoke test)

Results go to ``benchmarks/results/off_nominal.md`` (``off_nominal-quick.md`` for --quick).
The table is deterministic for a controller version; the wall time per episode is printed for
information only.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter, defaultdict
from pathlib import Path

from benchmarks import common
from kdtransfer.sim import default_robot
from kdtransfer.sim.invariants import INVARIANTS, EpisodeReport, check_episode
from kdtransfer.sim.off_nominal import CASES, FAMILIES, episode, run_episode

WORST_FORMAT = {
    "joint_speed": "{:.2f}×",
    "joint_position": "{:+.3f} rad",
    "torque": "{:.3f}×",
    "torque_rate": "{:.2f}×",
    "contact_force": "{:+.1f} N",
    "sim_warnings": "{:.0f}",
}


def run_family(family: str, n: int) -> tuple[list[tuple[str, EpisodeReport]], float]:
    """(case, report) of episodes 0 … n−1 of ``family`` and the wall time, s."""
    robot = default_robot()
    out = []
    start = time.perf_counter()
    for seed in range(n):
        ep = episode(family, seed)
        rep = check_episode(run_episode(ep, robot), robot.limits, ep.label)
        out.append((ep.case, rep))
        status = "ok" if rep.ok else "FAIL " + ", ".join(sorted(rep.violations))
        print(f"  {ep.label}: {status}", flush=True)
    return out, time.perf_counter() - start


def _worst(name: str, reports: list[EpisodeReport]) -> str:
    values = [r.worst[name] for r in reports if name in r.worst]
    if not values:
        return "—"
    fmt = WORST_FORMAT.get(name, "{:.0f} ticks")
    return fmt.format(max(values))


def invariant_rows(results: dict[str, list[tuple[str, EpisodeReport]]]) -> list[list[str]]:
    rows = []
    for name in INVARIANTS:
        row = [name]
        for family in results:
            reps = [r for _, r in results[family]]
            failing = sum(name in r.violations for r in reps)
            checked = sum(name in r.worst for r in reps)
            row.append(f"{failing}/{checked} ({_worst(name, reps)})" if checked else "—")
        rows.append(row)
    rows.append(
        ["all invariants hold"]
        + [f"{sum(r.ok for _, r in res)}/{len(res)}" for res in results.values()]
    )
    return rows


def case_rows(results: dict[str, list[tuple[str, EpisodeReport]]]) -> list[list[str]]:
    rows = []
    for case in CASES:
        row = [case]
        for res in results.values():
            reps = [r for c, r in res if c == case]
            if not reps:
                row.append("—")
                continue
            failed = Counter(v for r in reps for v in r.violations)
            what = ", ".join(f"{k} {n}" for k, n in sorted(failed.items()))
            row.append(f"{sum(not r.ok for r in reps)}/{len(reps)}" + (f": {what}" if what else ""))
        rows.append(row)
    return rows


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-family", type=int, default=20, help="episodes per family")
    parser.add_argument("--families", nargs="+", choices=FAMILIES, default=list(FAMILIES))
    parser.add_argument("--quick", action="store_true", help="1 episode of two families")
    parser.add_argument("--out", type=Path, default=None, help="results folder")
    args = parser.parse_args(argv)
    families, n = args.families, args.per_family
    if args.quick:
        families, n = ["hybrid_100hz", "rigid_1khz"], 1
    report = common.Report("off_nominal", "Off-nominal safety and honest status", argv)
    results: dict[str, list[tuple[str, EpisodeReport]]] = {}
    walls: dict[str, float] = {}
    for family in families:
        print(f"{family}: {n} episodes", flush=True)
        results[family], walls[family] = run_family(family, n)
    alarms = defaultdict(int)
    nominal = defaultdict(int)
    for family, res in results.items():
        for case, rep in res:
            if case == "nominal":
                nominal[family] += 1
                alarms[family] += "false_alarm" in rep.violations
    headers = ["invariant: failing episodes (worst)", *families]
    text = report.table(
        f"Failing episodes per invariant, {n} episodes per family", headers, invariant_rows(results)
    )
    report.note(
        "Clean-nominal false alarms (nominal episodes with any unhealthy output): "
        + ", ".join(f"{f} {alarms[f]}/{nominal[f]}" for f in families)
    )
    report.table("Failing episodes per case", ["case", *families], case_rows(results))
    report.note(
        "Wall time per episode (information only): "
        + ", ".join(f"{f} {walls[f] / max(n, 1):.2f} s" for f in families)
    )
    report.write(args.out)
    return text


if __name__ == "__main__":
    main()
