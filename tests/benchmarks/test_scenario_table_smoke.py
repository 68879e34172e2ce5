"""benchmarks/scenario_table.py runs and prints a well-formed table (so it cannot rot)."""

from __future__ import annotations

from benchmarks import scenario_table


def test_quick_table_has_one_clean_nominal_row():
    table = scenario_table.main(["--quick"])
    lines = table.splitlines()
    assert lines[0].startswith("| scenario |") and len(lines) == 3
    cells = [c.strip() for c in lines[2].strip("|").split("|")]
    assert cells[0].startswith("nominal 8 N")
    assert cells[1] == "100.0 %"  # the whole stroke drawn
    assert float(cells[2]) < 0.4  # force RMSE in N on a short 8 N stroke
    assert cells[-2:] == ["0", "0"]  # no torque violation, no MuJoCo warning
