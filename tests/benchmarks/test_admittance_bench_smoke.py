"""Smoke test: benchmarks/admittance_step.py runs end to end with --quick and prints its table."""

from __future__ import annotations

import importlib
import re

ROWS = (
    "admittance step (mink + daqp)",
    "torque controller step (closed-form QP, else ProxSuite)",
    "plain mink IK step (daqp)",
    "plain mink IK step (proxqp)",
    "QP solve only (daqp)",
)


def test_admittance_benchmark_quick_run(capsys) -> None:
    module = importlib.import_module("benchmarks.admittance_step")
    assert module.main(["--quick"]) == 0
    out = capsys.readouterr().out
    cells = {}
    for row in ROWS:
        line = next(s for s in out.splitlines() if s.startswith(f"| {row} |"))
        cells[row] = [float(c) for c in line.strip("|").split("|")[1:]]
    base = cells["plain mink IK step (daqp)"][0]
    torque = cells["torque controller step (closed-form QP, else ProxSuite)"][0]
    for row, (med, p90, p99, x_mink, x_torque) in cells.items():
        assert 0 < med <= p90 <= p99, row
        # ratios printed with 2 decimals from medians printed with 1
        assert abs(x_mink - med / base) <= 0.01 + 0.05 * med / base, row
        assert abs(x_torque - med / torque) <= 0.01 + 0.05 * med / torque, row
    assert cells["plain mink IK step (daqp)"][3] == 1.0
    # the solvers agree with daqp on every recorded tick, and on random ticks when tight
    recorded, random = out.split("random ticks")
    for block in (recorded, random):
        diffs = dict(re.findall(r"^  (.+): ([0-9.e+-]+)$", block, flags=re.M))
        assert float(diffs["daqp"]) == 0.0
        assert float(diffs["proxqp tight"]) < 1e-4
    assert re.search(r"admittance step = [0-9.]+× plain mink IK \(daqp\), [0-9.]+× the torque", out)
