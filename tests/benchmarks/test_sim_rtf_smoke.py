"""Smoke test: benchmarks/sim_rtf.py runs end to end with --quick and prints its table."""

from __future__ import annotations

import importlib
import re


def test_sim_rtf_benchmark_quick_run(capsys) -> None:
    module = importlib.import_module("benchmarks.sim_rtf")
    assert module.main(["--quick"]) == 0
    out = capsys.readouterr().out
    for row in (
        "physics only (MuJoCo)",
        "runner + gravity hold",
        "nominal 1000 Hz (hybrid controller)",
        "nominal 100 Hz (hybrid controller)",
    ):
        line = next(s for s in out.splitlines() if s.startswith(f"| {row}"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        sim_s, wall_s, rtf = (float(c) for c in cells[1:4])
        assert sim_s > 0 and wall_s > 0
        # printed with 3 / 4 / 2 decimals: agree up to that rounding
        assert abs(rtf - sim_s / wall_s) <= rtf * (0.0005 / sim_s + 0.00005 / wall_s) + 0.005
    assert re.search(r"nominal 1 kHz: RTF = [0-9.]+× \(target ≥ 10×\)", out)
