"""Smoke test (opt-in, ``pytest -m soak``): benchmarks/sweep_throughput.py end to end on a tiny
sweep without Ray; every executor gives the inline table."""

from __future__ import annotations

import importlib

import pytest


@pytest.mark.soak
def test_sweep_throughput_tiny_run(capsys, tmp_path) -> None:
    module = importlib.import_module("benchmarks.sweep_throughput")
    out = tmp_path / "r.md"
    assert module.main(["--quick", "--episodes", "6", "--no-ray", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    for row in ("| inline", "| local × 1", "| local × 2", "| 320 × 240"):
        assert row in text
    assert "| NO" not in text and out.is_file()
