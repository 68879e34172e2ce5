"""kd.sim.sweep: designs, tidy rows, the resumable episode table, executors (inline, local)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import ParameterError
from kdtransfer.sweep import EpisodeStore, SweepStoreError, SweepTable, expand
from kdtransfer.sweep.design import Grid, RandomDesign
from kdtransfer.sweep.store import format_cell, parse_cell

# short strokes: ≈ 1 s of simulated time, 40-120 ms of wall time per episode
BASE = {"force": 2.0, "length": 0.04, "duration": 0.5, "start_height": 0.003, "settle_time": 0.2}
RANDOM = {"friction": ("uniform", 0.2, 0.8), "surface_tilt_deg": ("uniform", -6.0, 6.0)}
SRC = str(Path(kd.__file__).resolve().parents[1])


def _ids(path: Path) -> list[str]:
    lines = path.read_text().splitlines()
    return [line.split(",", 1)[0] for line in lines[1:]]


@pytest.mark.slow
def test_identical_seeds_give_identical_tables_inline_and_on_the_local_pool():
    a = kd.sim.sweep(RANDOM, n=6, seed=3, base=BASE, executor="inline", progress=False)
    b = kd.sim.sweep(
        RANDOM, n=6, seed=3, base=BASE, executor="local", workers=2, chunk_size=2, progress=False
    )
    assert len(a) == 6 and not a.errors
    assert a.comparable() == b.comparable()
    c = kd.sim.sweep(RANDOM, n=6, seed=4, base=BASE, executor="inline", progress=False)
    assert not np.array_equal(a.column("friction"), c.column("friction"))
    # every metric of the simulation is a column, and so are the scenario's fields
    res = kd.sim.simulate(expand(RandomDesign(RANDOM, 6, 3), BASE, 3)[0].scenario, seed=3)
    for key, value in res.metrics.items():
        assert key in a.columns
        if key not in ("rtf",):
            assert a.rows[0][key] == pytest.approx(value, nan_ok=True, rel=0, abs=0)
    for col in ("surface_tilt_deg", "tool_mass", "force_source", "seed", "wall_time", "error"):
        assert col in a.columns
    assert a.rows[0]["draw_completion"] == pytest.approx(1.0)


def test_a_raising_episode_is_one_row_with_its_error_and_the_sweep_goes_on():
    table = kd.sim.sweep(
        {"ctrl.force_cap": [15.0, 100.0], "friction": [0.3]},
        base=BASE,
        executor="inline",
        progress=False,
    )
    ok, bad = table.rows
    assert ok["error"] is None and ok["force_rmse"] is not None
    assert "force_cap" in bad["error"] and "100" in bad["error"]
    assert bad["force_rmse"] is None and bad["ctrl.force_cap"] == 100.0
    assert [r["index"] for r in table.errors] == [1]


def test_controller_axes_reach_the_controller():
    table = kd.sim.sweep(
        {"ctrl.gains.omega_xy": [30.0, 3.0]}, base=BASE, executor="inline", progress=False
    )
    stiff, soft = table.column("path_rmse")
    assert soft > 3 * stiff  # a 10x lower in-plane bandwidth lags the path
    with pytest.raises(ParameterError, match=r"ctrl\.gains\.nope"):
        kd.sweep.hybrid_factory({"gains.nope": 1.0}, kd.sim.default_robot(), kd.sim.Scenario())


def test_design_validation_names_the_problem():
    with pytest.raises(ParameterError, match="unknown sweep axis 'frictoin'"):
        kd.sim.sweep({"frictoin": [0.1]}, executor="inline")
    with pytest.raises(ParameterError, match="identical"):
        kd.sim.sweep({"friction": [0.3, 0.3]}, base=BASE, executor="inline")
    with pytest.raises(ParameterError, match="executor"):
        kd.sim.sweep({"friction": [0.3]}, executor="dask")
    with pytest.raises(ParameterError, match="friction must be in"):
        kd.sim.sweep({"friction": [5.0]}, base=BASE, executor="inline")


def test_designs_expand_as_documented():
    grid = expand(Grid({"friction": [0.2, 0.4], "force": [1.0, 2.0, 3.0]}), BASE, seed=7, repeats=2)
    assert len(grid) == 12 and [e.seed for e in grid[:2]] == [7, 8]
    assert [e.values["force"] for e in grid[:6:2]] == [1.0, 2.0, 3.0]
    assert grid[2].scenario.resolved_reference().force[0] == 2.0
    assert len({e.episode_id for e in grid}) == 12
    again = expand(Grid({"friction": [0.2, 0.4], "force": [1.0, 2.0, 3.0]}), BASE, 7, 2)
    assert [e.episode_id for e in again] == [e.episode_id for e in grid]
    speed = expand(Grid({"speed": [0.04]}), {"length": 0.08})[0].scenario
    assert speed.resolved_reference().t1 == pytest.approx(2.0)
    scns = [kd.sim.Scenario.line_drawing(force=f, duration=0.5) for f in (1.0, 2.0)]
    listed = expand(kd.sweep.ScenarioList(scns, [{"ctrl.force_cap": 9.0}, {}]))
    assert listed[0].params == {"force_cap": 9.0} and listed[1].scenario == scns[1]


def test_cells_read_back_exactly():
    for value in (0.1 + 0.2, 1e-300, float("inf"), -3, "nan", "12", "'q", "a,b", (0.02, 1.0)):
        back = parse_cell(format_cell(value))
        assert back == value and type(back) is type(value)
    assert parse_cell(format_cell(None)) is None
    assert np.isnan(parse_cell(format_cell(float("nan"))))


def test_a_half_written_last_line_is_dropped_and_the_episode_run_again(tmp_path):
    out = tmp_path / "t.csv"
    design = {"friction": [0.2, 0.5, 0.8]}
    full = kd.sim.sweep(design, base=BASE, out=out, executor="inline", progress=False)
    lines = out.read_text().splitlines(keepends=True)
    out.write_text("".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])  # killed mid-write
    store = EpisodeStore(out)
    assert store.dropped_partial and len(store) == 2
    ran = []
    again = kd.sim.sweep(
        design, base=BASE, out=out, executor="inline", progress=False, on_rows=ran.extend
    )
    assert len(ran) == 1 and ran[0]["episode_id"] == full.rows[-1]["episode_id"]
    assert again.comparable() == full.comparable()
    assert sorted(_ids(out)) == sorted(r["episode_id"] for r in full.rows)


def test_a_damaged_line_inside_the_table_is_an_error(tmp_path):
    out = tmp_path / "t.csv"
    kd.sim.sweep({"friction": [0.2, 0.5]}, base=BASE, out=out, executor="inline", progress=False)
    lines = out.read_text().splitlines(keepends=True)
    lines[1] = lines[1][:40] + "\n"
    out.write_text("".join(lines))
    with pytest.raises(SweepStoreError, match="line 2"):
        EpisodeStore(out)


CHILD = """
import sys, time
sys.path.insert(0, {src!r})
import kdtransfer as kd

def stall(rows, seen=[]):
    seen.extend(rows)
    if len(seen) >= 3:  # well inside the sweep: tell the parent, then wait to be killed
        open({marker!r}, "w").close()
        time.sleep(120)

if __name__ == "__main__":
    kd.sim.sweep({design!r}, base={base!r}, out={out!r}, executor="inline", chunk_size=1,
                 progress=False, on_rows=stall)
"""


def test_killed_halfway_and_resumed_no_row_is_lost_or_duplicated(tmp_path):
    design = {"friction": [0.2, 0.5, 0.8], "surface_tilt_deg": [-4.0, 4.0]}
    out, marker = tmp_path / "sweep" / "episodes.csv", tmp_path / "marker"
    script = tmp_path / "child.py"
    script.write_text(
        textwrap.dedent(
            CHILD.format(src=SRC, marker=str(marker), design=design, base=BASE, out=str(out))
        )
    )
    child = subprocess.Popen([sys.executable, str(script)], env={**os.environ})
    try:
        deadline = time.monotonic() + 120
        while not marker.exists():
            assert child.poll() is None, "the sweep process ended before it was killed"
            assert time.monotonic() < deadline
            time.sleep(0.05)
        child.send_signal(signal.SIGKILL)
        child.wait(30)
    finally:
        if child.poll() is None:
            child.kill()
    done_before = len(_ids(out))
    assert 3 <= done_before < 6
    ran = []
    resumed = kd.sim.sweep(
        design, base=BASE, out=out.parent, executor="inline", progress=False, on_rows=ran.extend
    )
    assert len(ran) == 6 - done_before
    ids = _ids(out)
    assert len(ids) == len(set(ids)) == 6
    reference = kd.sim.sweep(design, base=BASE, executor="inline", progress=False)
    assert resumed.comparable() == reference.comparable()
    assert SweepTable.read(out).comparable() == reference.comparable()


def test_ray_missing_gives_the_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray → ImportError
    with pytest.raises(ParameterError, match=r"pip install .*cluster"):
        kd.sim.sweep({"friction": [0.3]}, base=BASE, executor="ray", progress=False)
