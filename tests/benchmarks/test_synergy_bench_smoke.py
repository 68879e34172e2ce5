"""Smoke test: benchmarks/synergy.py runs end to end with --quick and prints its three tables."""

from __future__ import annotations

import importlib


def test_synergy_benchmark_quick_run(capsys) -> None:
    module = importlib.import_module("benchmarks.synergy")
    assert module.main(["--quick"]) == 0
    out = capsys.readouterr().out
    assert "1. pilot_session generation" in out
    assert "2. rank sweep on M 16 x" in out and "VAF sklearn" in out
    assert "3. online NNLS per sample" in out and "scipy.optimize.nnls (baseline)" in out
    assert "chose n = 3" in out
