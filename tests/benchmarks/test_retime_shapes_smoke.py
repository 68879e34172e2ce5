"""benchmarks/retime_shapes.py runs and prints a well-formed table (so it cannot rot)."""

from __future__ import annotations

from benchmarks import retime_shapes


def test_quick_table_has_two_shapes_within_the_tolerance():
    lines = retime_shapes.main(["--quick"]).splitlines()
    assert lines[0].startswith("| shape |") and len(lines) == 4
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert int(cells[4]) == 5  # both ends and three corners
        assert float(cells[5]) <= 0.1 and float(cells[6]) <= 1.0  # m/s, mm
