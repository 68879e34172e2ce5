"""Smoke test: benchmarks/rank_sweep.py runs end to end with --quick and prints both tables."""

from __future__ import annotations

import importlib


def test_rank_sweep_benchmark_quick_run(capsys, tmp_path) -> None:
    module = importlib.import_module("benchmarks.rank_sweep")
    assert module.main(["--quick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "plain loop (baseline)" in out and "vs plain loop" in out
    assert "noise_floor" in out and "pilot, n = 3" in out
    assert (tmp_path / "rank_sweep-quick.md").is_file()
