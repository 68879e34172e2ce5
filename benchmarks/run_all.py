"""The quick run of every benchmark script that exists, with one Markdown summary.

Usage (from the repository root; ``kdtransfer bench ARGS`` does the same):
    python -m benchmarks.run_all            # every script with --quick (~1 min)
    python -m benchmarks.run_all --full     # every script with its full run
    python -m benchmarks.run_all --only qp_solvers scaling

Each script's ``main(argv)`` is called in this process (so a CLI can call :func:`main` too).
The scripts of this folder write their own ``benchmarks/results/<name>.md`` (``<name>-quick.md``
for ``--quick`` runs, so a quick run never replaces a full one's numbers); this one writes
``benchmarks/results/run_all.md`` with the machine, the exit status and time of each script and
everything they printed.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import shlex
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

from benchmarks.common import BENCH_DIR, RESULTS_DIR, machine_description, markdown_table

#: known scripts in run order; (name, accepts --out and the pass-through arguments). Any other
#: ``benchmarks/*.py`` with a ``main`` is run after them, with ``--quick`` only.
SCRIPTS: tuple[tuple[str, bool], ...] = (
    ("qp_solvers", True),
    ("controller_tick", True),
    ("scaling", True),
    ("synergy", False),
    ("sim_rtf", False),
)
NOT_SCRIPTS = {"common", "run_all"}


class _Tee(io.TextIOBase):
    """Writes to the real stdout and keeps a copy."""

    def __init__(self, real) -> None:
        self.real = real
        self.copy = io.StringIO()

    def write(self, s: str) -> int:
        self.real.write(s)
        self.copy.write(s)
        return len(s)

    def flush(self) -> None:
        self.real.flush()

    def fileno(self) -> int:
        return self.real.fileno()


def available() -> list[str]:
    """Benchmark scripts present in ``benchmarks/``: those of :data:`SCRIPTS` in their order,
    then any other module defining ``def main(`` (alphabetically)."""
    known = [name for name, _ in SCRIPTS if (BENCH_DIR / f"{name}.py").is_file()]
    others = sorted(
        p.stem
        for p in BENCH_DIR.glob("*.py")
        if p.stem not in NOT_SCRIPTS
        and p.stem not in dict(SCRIPTS)
        and not p.stem.startswith("_")
        and "def main(" in p.read_text()
    )
    return known + others


def load(name: str) -> ModuleType:
    """The module ``benchmarks.<name>`` (imported once, as the scripts import each other)."""
    return importlib.import_module(f"benchmarks.{name}")


def exit_code(result: object) -> int:
    """A script's ``main`` result as an exit code: ints as they are, None or any other value
    (some scripts return their table) as 0."""
    return result if isinstance(result, int) else 0


def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--full", action="store_true", help="full runs instead of --quick")
    p.add_argument("--only", nargs="*", default=None, help="run only these scripts")
    p.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    p.add_argument(
        "--pass",
        dest="passthrough",
        default="",
        help="extra arguments for this folder's scripts, e.g. --pass='--reps 1 --ticks 300'",
    )
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the scripts; 0 if all returned 0, 1 if any failed, 2 for an unknown ``--only``."""
    args = parse(argv)
    names = available()
    if args.only:
        unknown = [n for n in args.only if n not in names]
        if unknown:
            print(f"unknown or missing benchmark scripts {unknown}; available: {names}")
            return 2
        names = [n for n in names if n in args.only]
    out_dir = Path(args.out) if args.out else RESULTS_DIR
    own = dict(SCRIPTS)  # unknown scripts: not ours, --quick only
    rows, outputs, failed = [], [], False
    for name in names:
        script_argv = [] if args.full else ["--quick"]
        if own.get(name, False):
            script_argv += shlex.split(args.passthrough)
            if args.out:
                script_argv += ["--out", str(out_dir)]
        tee = _Tee(sys.stdout)
        t0 = time.perf_counter()
        try:
            with contextlib.redirect_stdout(tee):
                print(f"\n===== {name} {' '.join(script_argv)}")
                code = load(name).main(script_argv)
        except SystemExit as exc:  # a script that exits instead of returning
            code = exc.code if isinstance(exc.code, int) else 1
        except Exception:  # one broken script must not stop the others
            traceback.print_exc()
            tee.copy.write(traceback.format_exc())
            code = 1
        code = exit_code(code)
        failed |= code != 0
        rows.append([name, " ".join(script_argv), code, f"{time.perf_counter() - t0:.1f}"])
        outputs.append((name, tee.copy.getvalue()))
    machine = machine_description()
    text = [
        "# Benchmarks: run_all\n",
        f"Produced by `python -m benchmarks.run_all {' '.join(argv or [])}`.\n",
        markdown_table(["machine", ""], list(machine.items())) + "\n",
        markdown_table(["script", "arguments", "exit code", "seconds"], rows) + "\n",
    ]
    for name, out in outputs:
        text.append(f"## {name}\n\n```text\n{out.strip()}\n```\n")
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "run_all.md").write_text("\n".join(text))
    print("\n" + markdown_table(["script", "arguments", "exit code", "seconds"], rows))
    print(f"wrote {out_dir / 'run_all.md'}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
