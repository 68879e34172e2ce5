"""Smoke test: benchmarks/admittance_safety_table.py --quick prints its clean row, unflagged."""

from __future__ import annotations

import importlib


def test_admittance_safety_table_quick_run(capsys) -> None:
    module = importlib.import_module("benchmarks.admittance_safety_table")
    assert module.main(["--quick"]) == 0
    lines = [s for s in capsys.readouterr().out.splitlines() if s.startswith("| clean 5 N")]
    assert len(lines) == 1
    cells = [c.strip() for c in lines[0].strip("|").split("|")]
    speed, q_violations, peak, bound, drawn, flags, statuses = cells[1:]
    assert float(speed) <= 1.0 and q_violations == "0"
    assert float(peak) <= float(bound)
    assert (drawn, flags, statuses) == ("yes", "—", "OK")
