"""Smoke test: benchmarks/force_scale.py runs end to end with --quick and prints both tables."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "force_scale.py"


def test_force_scale_benchmark_quick_run(capsys, tmp_path) -> None:
    spec = importlib.util.spec_from_file_location("bench_force_scale", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.main(["--quick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Ten more trials" in out and "emg_reference" in out and "60 Hz vs 30 Hz" in out
    assert (tmp_path / "force_scale-quick.md").is_file()
