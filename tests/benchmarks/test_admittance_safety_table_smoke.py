"""Smoke test: benchmarks/admittance_safety_table.py --quick prints its clean row, unflagged."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "admittance_safety_table.py"


def test_admittance_safety_table_quick_run(capsys) -> None:
    spec = importlib.util.spec_from_file_location("bench_admittance_safety_table", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--quick"]) == 0
    lines = [s for s in capsys.readouterr().out.splitlines() if s.startswith("| clean 5 N")]
    assert len(lines) == 1
    cells = [c.strip() for c in lines[0].strip("|").split("|")]
    speed, q_violations, peak, bound, drawn, flags, statuses = cells[1:]
    assert float(speed) <= 1.0 and q_violations == "0"
    assert float(peak) <= float(bound)
    assert (drawn, flags, statuses) == ("yes", "—", "OK")
