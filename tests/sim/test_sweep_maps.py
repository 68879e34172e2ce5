"""Robustness maps, the sweep report and the `kdtransfer sweep` / `report` commands."""

from __future__ import annotations

import json

import numpy as np
import pytest

from kdtransfer.cli import main
from kdtransfer.exceptions import ParameterError
from kdtransfer.sweep import SweepTable
from kdtransfer.sweep.cli_support import parse_grid, parse_random
from kdtransfer.sweep.maps import DEFAULT_THRESHOLDS, Threshold, robustness_map, robustness_maps


def _table(values, errors=()):
    """friction × tilt grid (3 × 4), path_rmse = values[i_tilt][j_friction]; two seeds each,
    the second 10 % better (the map shows the worst)."""
    rows = []
    for i, tilt in enumerate([-10.0, -5.0, 0.0, 5.0]):
        for j, mu in enumerate([0.2, 0.5, 0.8]):
            for seed in (0, 1):
                k = len(rows)
                rows.append(
                    {
                        "episode_id": f"e{k}",
                        "index": k,
                        "seed": seed,
                        "friction": mu,
                        "surface_tilt_deg": tilt,
                        "path_rmse": values[i][j] * (1.0 if seed == 0 else 0.9),
                        "error": "Boom: x" if (i, j, seed) in errors else None,
                    }
                )
    return SweepTable(rows, list(rows[0]))


def test_a_map_takes_the_worst_episode_and_its_boundary_lists_the_passing_runs():
    mm = 1e-3
    values = [
        [2 * mm, 0.5 * mm, 3 * mm],
        [0.9 * mm, 0.4 * mm, 3 * mm],
        [0.5 * mm, 0.2 * mm, 2 * mm],
        [3 * mm, 0.3 * mm, 0.1 * mm],
    ]
    m = robustness_map(
        _table(values, errors={(3, 1, 1)}),
        "path_rmse",
        "friction",
        "surface_tilt_deg",
        DEFAULT_THRESHOLDS["path_rmse"],
    )
    assert m.values.shape == (4, 3) and m.values[0, 0] == pytest.approx(2 * mm)  # the worse seed
    expected = np.array([[0, 1, 0], [1, 1, 0], [1, 1, 0], [0, 0, 1]], dtype=bool)
    np.testing.assert_array_equal(m.passed, expected)  # (3, 1) fails: one of its episodes raised
    assert m.failed[3, 1] == 1 and m.episodes.sum() == 24
    assert m.boundary() == [
        "friction = 0.2: passes for surface_tilt_deg in [-5, 0]",
        "friction = 0.5: passes for surface_tilt_deg in [-10, 0]",
        "friction = 0.8: passes for surface_tilt_deg in 5",
    ]
    assert m.pass_fraction == pytest.approx(6 / 12)
    higher = robustness_map(
        _table(values), "path_rmse", "friction", "surface_tilt_deg", Threshold(1e-3, "higher")
    )
    assert higher.values[0, 0] == pytest.approx(1.8 * mm)  # "higher is better": the smallest
    np.testing.assert_array_equal(higher.passed[:, 2], [1, 1, 1, 0])


def test_maps_skip_metrics_the_table_lacks_and_name_unknown_ones():
    t = _table([[1e-3] * 3] * 4)
    maps = robustness_maps(t)
    assert [m.metric for m in maps] == ["path_rmse"] and (maps[0].x, maps[0].y) == (
        "friction",
        "surface_tilt_deg",
    )
    with pytest.raises(ParameterError, match="no threshold for metric 'nope'"):
        robustness_maps(t, metrics=["nope"])


def test_axis_specs():
    assert parse_grid("friction=0.1:0.8:8") == ("friction", list(np.linspace(0.1, 0.8, 8)))
    assert parse_grid("force_source=wrist,mat") == ("force_source", ["wrist", "mat"])
    assert parse_random("friction=0.1:1") == ("friction", ("uniform", 0.1, 1.0))
    assert parse_random("tool_mass=log:0.01:0.5") == ("tool_mass", ("loguniform", 0.01, 0.5))
    with pytest.raises(ParameterError, match="LO:HI:N"):
        parse_grid("friction=0.1:0.8")


SET = [
    "--set",
    "force=2",
    "--set",
    "length=0.04",
    "--set",
    "duration=0.5",
    "--set",
    "start_height=0.003",
    "--set",
    "settle_time=0.2",
]


def test_sweep_command_writes_table_maps_and_report_and_report_remakes_them(tmp_path, capsys):
    out = tmp_path / "sw"
    args = [
        "sweep",
        "--grid",
        "friction=0.2:0.8:2",
        "--grid",
        "surface_tilt_deg=-25:0:2",
        *SET,
        "--executor",
        "inline",
        "--no-progress",
        "--out",
        str(out),
    ]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "4 episodes" in text and "friction = 0.2: passes for surface_tilt_deg in" in text
    maps = sorted(p.name for p in (out / "maps").glob("*.png"))
    assert {"force_rel_rmse.png", "path_rmse.png", "limit_violations.png"} <= set(maps)
    assert len(SweepTable.read(out / "episodes.csv")) == 4
    meta = json.loads((out / "sweep.json").read_text())
    assert meta["map_fields"] == ["friction", "surface_tilt_deg"]
    # -25° tilt breaks the force tracking: its cells fail, so the map has a boundary
    report = (out / "report.md").read_text()
    assert "![force_rel_rmse](maps/force_rel_rmse.png)" in report
    for p in (out / "maps").glob("*.png"):
        p.unlink()
    assert main(["report", str(out), "--threshold", "path_rmse=0.5"]) == 0
    again = capsys.readouterr().out
    assert "path RMSE ≤ 500 mm" in again and "passes for surface_tilt_deg in [-25, 0]" in again
    assert (out / "maps" / "path_rmse.png").is_file()
    # the same folder with another design is refused (one row set per folder)
    other = [a if a != "friction=0.2:0.8:2" else "friction=0.3:0.8:2" for a in args]
    assert main(other) == 1
    assert "holds another sweep" in capsys.readouterr().err


def test_an_interrupted_sweep_command_says_how_to_resume(tmp_path, capsys, monkeypatch):
    from kdtransfer.sweep import cli_support

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli_support, "_run", interrupted)
    out = tmp_path / "sw"
    code = main(["sweep", "--grid", "friction=0.2,0.4", "--no-progress", "--out", str(out)])
    assert code == 130
    err = capsys.readouterr().err
    assert "interrupted; 0 episodes kept" in err and "same command again to resume" in err


def test_a_one_axis_sweep_writes_its_table_and_no_maps(tmp_path, capsys):
    out = tmp_path / "one"
    args = ["sweep", "--grid", "friction=0.2,0.4", *SET, "--executor", "inline", "--out", str(out)]
    assert main([*args, "--no-progress"]) == 0
    assert "no robustness maps" in capsys.readouterr().out
    assert len(SweepTable.read(out / "episodes.csv")) == 2 and not (out / "maps").exists()
