"""Smoke test: benchmarks/admittance_untold_surfaces.py prints its table rows for one surface, the
estimate beating the told plane on an untold tilt (the tick-cost mode is not run: wall-clock)."""

from __future__ import annotations

import importlib


def cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def test_admittance_untold_benchmark_one_row(capsys) -> None:
    module = importlib.import_module("benchmarks.admittance_untold_surfaces")
    module.main(["--rows", "tilt +5° about y", "--nominal"])  # a nominal-rows name: no row
    out = capsys.readouterr().out
    assert out.count("\n") == 2  # the header only
    rows = []
    for mode in ("estimate", "told plane"):
        module.main(["--nominal", "--rows", "8 N, tilt 5° (untold)", "--only", mode])
        rows += [cells(s) for s in capsys.readouterr().out.splitlines()[2:]]
    assert [r[2] for r in rows] == ["estimate", "told plane"]
    force = {r[2]: float(r[4].rstrip(" %")) for r in rows}
    assert all(r[3] == "100.0 %" and r[6] == "0" and r[7] == "0 / 0" for r in rows)
    assert force["estimate"] < 5.0 < 10.0 < force["told plane"]
