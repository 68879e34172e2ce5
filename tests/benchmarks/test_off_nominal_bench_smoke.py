"""benchmarks/off_nominal.py runs end to end and prints a well-formed table (so it cannot rot)."""

from __future__ import annotations

from benchmarks import off_nominal


def test_quick_run_prints_every_invariant_for_both_families(tmp_path):
    table = off_nominal.main(["--quick", "--out", str(tmp_path)])
    lines = table.splitlines()
    header = next(line for line in lines if line.startswith("| invariant"))
    assert "hybrid_100hz" in header and "rigid_1khz" in header
    rows = {line.split("|")[1].strip(): line for line in lines if line.startswith("| ")}
    for name in off_nominal.INVARIANTS:
        assert name in rows
    # episode 0 is the clean nominal one: every invariant holds in both families
    assert rows["all invariants hold"].count("1/1") == 2
    assert (tmp_path / "off_nominal-quick.md").exists()
