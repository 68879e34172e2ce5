"""Smoke test: benchmarks/drift_flag.py runs end to end with --quick, and its rows add up."""

from __future__ import annotations

from benchmarks import drift_flag


def test_drift_flag_benchmark_quick_run(capsys, tmp_path) -> None:
    assert drift_flag.main(["--quick", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rows = {line.split("|")[1].strip(): line for line in out.splitlines() if line.count("|") > 6}
    assert "0/2" in rows["clean"].split("|")[3]  # no clean session flagged
    assert "2/2" in rows["30% loss"].split("|")[3]  # every drifted one flagged within 10 s
    assert (tmp_path / "drift_flag-quick.md").is_file()
