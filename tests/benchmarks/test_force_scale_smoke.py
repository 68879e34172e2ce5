"""Smoke test: benchmarks/force_scale.py runs end to end with --quick and prints its tables."""

from __future__ import annotations

from benchmarks import force_scale


def test_force_scale_benchmark_quick_run(capsys, tmp_path) -> None:
    assert force_scale.main(["--quick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "Ten more trials" in out and "emg_reference" in out and "60 Hz vs 30 Hz" in out
    assert "synergies W (fitted on 20 trials)" in out and "The cause" in out
    assert (tmp_path / "force_scale-quick.md").is_file()
