"""benchmarks/engines.py and onset_stiffness.py run and print well-formed tables."""

from __future__ import annotations

import pytest

from benchmarks import engines, onset_stiffness


def _rows(text: str) -> list[list[str]]:
    return [[c.strip() for c in line.strip("|").split("|")] for line in text.splitlines()[2:]]


def test_engines_quick_table_has_a_clean_row_per_engine(capsys):
    assert engines.main(["--quick", "--no-write"]) == 0
    out = capsys.readouterr().out
    table = out[out.index("| scenario |") :]
    rows = _rows(table)
    assert [r[1] for r in rows] == [label for label, _, _ in engines.ENGINES]
    base = float(rows[0][9])
    for r in rows:
        assert float(r[2].rstrip(" %")) < 5.0  # force RMSE rel., %
        assert r[5] == "0" and r[8] == "0"  # no loss, no torque violation
        rtf, ratio = float(r[9]), float(r[10])
        assert abs(ratio - rtf / base) <= 0.01 + 0.01 * rtf / base  # printed with 2 decimals


@pytest.mark.slow
def test_onset_quick_table_measures_the_stiff_sinks(capsys):
    assert onset_stiffness.main(["--quick", "--no-write"]) == 0
    rows = _rows(capsys.readouterr().out)
    assert [(r[0], r[1], r[3]) for r in rows] == [
        ("MuJoCo", "stiff", "2"),
        ("MuJoCo", "stiff", "8"),
        ("Drake point", "stiff", "2"),
        ("Drake point", "stiff", "8"),
    ]
    for r in rows:
        assert 0.1 <= float(r[2]) <= 0.3  # sink at 6 N, mm: the "0.2 mm" surfaces
