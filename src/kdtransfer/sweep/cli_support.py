"""The ``kdtransfer sweep`` command and ``kdtransfer report`` on a sweep folder.

Axis specs on the command line:

* ``--grid NAME=LO:HI:N`` — N evenly spaced values from LO to HI (``numpy.linspace``);
  ``--grid NAME=A,B,C`` — these values;
* ``--random NAME=LO:HI`` — uniform on [LO, HI] (with ``--n`` points; ``NAME=log:LO:HI`` for
  log-uniform, ``NAME=A,B,C`` for a choice);
* ``--set NAME=VALUE`` — a fixed value (line parameters such as ``duration``, Scenario fields,
  ``ctrl.`` parameters);
* ``--threshold METRIC=VALUE`` — a map's pass limit (in the metric's own unit: m, fraction).

Values are numbers where they parse as numbers, ``none`` is None, anything else a string.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from kdtransfer.exceptions import ParameterError

DEFAULT_SWEEP_OUT = "kdtransfer-sweep"


def parse_value(text: str) -> Any:
    """A number, None (``none``) or the text."""
    if text.lower() == "none":
        return None
    try:
        return int(text) if text.lstrip("-").isdigit() else float(text)
    except ValueError:
        return text


def _split(spec: str, option: str) -> tuple[str, str]:
    name, sep, rhs = spec.partition("=")
    if not sep or not name or not rhs:
        raise ParameterError(f"{option} expects NAME=VALUES, got {spec!r}")
    return name.strip(), rhs.strip()


def parse_grid(spec: str) -> tuple[str, list[Any]]:
    """``NAME=LO:HI:N`` or ``NAME=A,B,C`` → (name, values)."""
    name, rhs = _split(spec, "--grid")
    if ":" in rhs:
        parts = rhs.split(":")
        if len(parts) != 3:
            raise ParameterError(f"--grid {name}: expected LO:HI:N, got {rhs!r}")
        try:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise ParameterError(f"--grid {name}: LO:HI:N needs numbers, got {rhs!r}") from None
        if n < 1:
            raise ParameterError(f"--grid {name}: N must be >= 1, got {n}")
        return name, [float(v) for v in np.linspace(lo, hi, n)]
    return name, [parse_value(v) for v in rhs.split(",")]


def parse_random(spec: str) -> tuple[str, tuple]:
    """``NAME=LO:HI``, ``NAME=log:LO:HI`` or ``NAME=A,B,C`` → (name, distribution)."""
    name, rhs = _split(spec, "--random")
    parts = rhs.split(":")
    try:
        if len(parts) == 2:
            return name, ("uniform", float(parts[0]), float(parts[1]))
        if len(parts) == 3 and parts[0] == "log":
            return name, ("loguniform", float(parts[1]), float(parts[2]))
    except ValueError:
        raise ParameterError(f"--random {name}: bounds must be numbers, got {rhs!r}") from None
    if len(parts) == 1:
        return name, ("choice", [parse_value(v) for v in rhs.split(",")])
    raise ParameterError(f"--random {name}: expected LO:HI, log:LO:HI or A,B,C, got {rhs!r}")


def parse_thresholds(specs: Sequence[str] | None) -> dict[str, Any]:
    from kdtransfer.sweep.maps import DEFAULT_THRESHOLDS

    out = {}
    for spec in specs or ():
        name, rhs = _split(spec, "--threshold")
        if name not in DEFAULT_THRESHOLDS:
            raise ParameterError(
                f"--threshold {name}: known metrics are {', '.join(DEFAULT_THRESHOLDS)}"
            )
        value = parse_value(rhs)
        if not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ParameterError(f"--threshold {name}: expected a number, got {rhs!r}")
        from dataclasses import replace

        out[name] = replace(DEFAULT_THRESHOLDS[name], limit=float(value))
    return out


def add_threshold_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--threshold",
        action="append",
        metavar="METRIC=VALUE",
        help="pass limit of a robustness map (force_rel_rmse, path_rmse m, draw_completion, "
        "limit_violations)",
    )


def add_sweep_parser(sub: Any, func: Callable[[argparse.Namespace], int]) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a robustness sweep (grid or random design) and map where it breaks",
        description="Simulate every episode of a design (default stroke: 12 cm line, 8 N, 3 s), "
        "write DIR/episodes.csv (resumable: run the same command again to finish it), "
        "robustness maps DIR/maps/*.png and DIR/report.md.",
    )
    p.add_argument("--grid", action="append", metavar="NAME=LO:HI:N", help="a grid axis")
    p.add_argument("--random", action="append", metavar="NAME=LO:HI", help="a random axis")
    p.add_argument("--n", type=int, default=None, help="points of the random design")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a fixed value")
    p.add_argument("--seed", type=int, default=0, help="design and noise seed (default 0)")
    p.add_argument("--repeats", type=int, default=1, help="noise seeds per point (default 1)")
    p.add_argument(
        "--executor", choices=("local", "ray", "inline"), default=None, help="default local"
    )
    p.add_argument("--backend", choices=("local", "ray", "inline"), help=argparse.SUPPRESS)
    p.add_argument("--address", default=None, help="Ray cluster address (auto, ray://host:port)")
    p.add_argument("--workers", type=int, default=None, help="processes / Ray CPUs (default: all)")
    p.add_argument("--chunk-size", type=int, default=None, help="episodes per task")
    p.add_argument("--maps", default=None, metavar="X,Y", help="fields of the maps")
    p.add_argument(
        "--out", default=DEFAULT_SWEEP_OUT, help=f"folder (default ./{DEFAULT_SWEEP_OUT})"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_threshold_option(p)
    p.set_defaults(func=func)


def _design(args: argparse.Namespace) -> tuple[dict[str, Any], int | None]:
    if args.grid and args.random:
        raise ParameterError("give --grid axes or --random axes (with --n), not both")
    if args.random:
        if args.n is None:
            raise ParameterError("--random needs --n (the number of points)")
        return dict(parse_random(s) for s in args.random), args.n
    if not args.grid:
        raise ParameterError("a sweep needs at least one --grid or --random axis")
    if args.n is not None:
        raise ParameterError("--n is for --random designs")
    return dict(parse_grid(s) for s in args.grid), None


def _check_folder(out: Path, meta: dict[str, Any]) -> None:
    from kdtransfer.sweep.report import META_NAME

    path = out / META_NAME
    if path.is_file():
        old = json.loads(path.read_text())
        if old.get("design") != meta["design"] or old.get("base") != meta["base"]:
            raise ParameterError(
                f"{out} holds another sweep (its {META_NAME} has a different design or --set "
                "values); give another --out to start a new one, or the same arguments to resume"
            )


def run_sweep_command(args: argparse.Namespace) -> int:
    from kdtransfer.sweep.report import META_NAME, write_report
    from kdtransfer.sweep.run import TABLE_NAME
    from kdtransfer.sweep.store import EpisodeStore

    executor = args.executor or args.backend or "local"
    if args.backend and not args.executor:
        print("kdtransfer sweep: --backend is deprecated, use --executor", file=sys.stderr)
    design, n = _design(args)
    base = dict(_split(s, "--set") for s in args.set or ())
    base = {k: parse_value(v) for k, v in base.items()}
    thresholds = parse_thresholds(args.threshold)
    fields: list[str] | None = args.maps.split(",") if args.maps else list(design)[:2]
    if args.maps and len(fields or ()) != 2:
        raise ParameterError(f"--maps needs two fields X,Y, got {args.maps!r}")
    if fields is not None and len(fields) != 2:
        fields = None  # a one-axis sweep: a table, no maps
    out = Path(args.out)
    meta = {
        "design": {k: (list(v) if isinstance(v, list) else repr(v)) for k, v in design.items()},
        "n": n,
        "base": base,
        "seed": args.seed,
        "repeats": args.repeats,
        "map_fields": fields,
    }
    _check_folder(out, meta)
    out.mkdir(parents=True, exist_ok=True)
    meta["command"] = "kdtransfer " + " ".join(sys.argv[1:])
    meta["executor"] = executor
    (out / META_NAME).write_text(json.dumps(meta, indent=2))
    start = time.perf_counter()
    try:
        table = _run(args, design, n, base, out, executor)
    except KeyboardInterrupt:
        done = len(EpisodeStore(out / TABLE_NAME))
        print(
            f"kdtransfer sweep: interrupted; {done} episodes kept in {out / TABLE_NAME}, run the "
            "same command again to resume",
            file=sys.stderr,
        )
        raise
    wall = time.perf_counter() - start
    print(
        f"sweep: {len(table)} episodes in {out / TABLE_NAME} ({len(table.errors)} raised); "
        f"this run {wall:.1f} s on executor {executor}"
    )
    report = write_report(out, thresholds=thresholds)
    print("\n".join(report.lines))
    print(f"\nmaps: {', '.join(str(p) for p in report.figures.values())}")
    print(f"report: {report.markdown}")
    return 0


def _run(args: argparse.Namespace, design, n, base, out: Path, executor: str):
    from kdtransfer.sweep import sweep

    return sweep(
        design,
        n=n,
        base=base,
        seed=args.seed,
        repeats=args.repeats,
        out=out,
        executor=executor,
        workers=args.workers,
        address=args.address,
        chunk_size=args.chunk_size,
        progress=not args.no_progress,
    )


def print_sweep_report(folder: Path, threshold_specs: Sequence[str] | None) -> int:
    from kdtransfer.sweep.report import write_report

    report = write_report(folder, thresholds=parse_thresholds(threshold_specs))
    print("\n".join(report.lines))
    print(f"\nmaps: {', '.join(str(p) for p in report.figures.values())}")
    print(f"report: {report.markdown}")
    return 0
