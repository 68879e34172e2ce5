"""Opt-in (``pytest -m soak``): the issue's 200-episode sweep on the local pool and on a local
Ray (2 CPUs) gives one table; a local-pool sweep killed halfway (its whole process group) and
run again completes it with no row lost or duplicated."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import kdtransfer as kd

BASE = {"force": 2.0, "length": 0.04, "duration": 0.5, "start_height": 0.003, "settle_time": 0.2}
DESIGN = {"friction": ("uniform", 0.1, 1.0), "surface_tilt_deg": ("uniform", -10.0, 10.0)}
N = 200
SRC = str(Path(kd.__file__).resolve().parents[1])
CHILD = """
import sys
sys.path.insert(0, {src!r})
import kdtransfer as kd
if __name__ == "__main__":
    kd.sim.sweep({design!r}, n={n}, base={base!r}, out={out!r}, executor="local", workers=2,
                 chunk_size=4, progress=False)
"""


def _rows(path: Path) -> list[str]:
    return [line.split(",", 1)[0] for line in path.read_text().splitlines()[1:]]


@pytest.mark.soak
def test_200_episodes_local_and_ray_identical_and_a_killed_sweep_resumes(tmp_path):
    pytest.importorskip("ray")
    local = kd.sim.sweep(DESIGN, n=N, base=BASE, executor="local", workers=2, progress=False)
    on_ray = kd.sim.sweep(DESIGN, n=N, base=BASE, executor="ray", workers=2, progress=False)
    assert len(local) == N and not local.errors
    assert local.comparable() == on_ray.comparable()

    out = tmp_path / "episodes.csv"
    script = tmp_path / "child.py"
    script.write_text(CHILD.format(src=SRC, design=DESIGN, n=N, base=BASE, out=str(out)))
    child = subprocess.Popen([sys.executable, str(script)], start_new_session=True)
    deadline = time.monotonic() + 600
    while not (out.exists() and len(_rows(out)) >= N // 2):
        assert child.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(child.pid, signal.SIGKILL)  # the driver and its pool workers
    child.wait(30)
    before = len(_rows(out))
    assert N // 2 <= before < N
    resumed = kd.sim.sweep(
        DESIGN, n=N, base=BASE, out=out, executor="local", workers=2, progress=False
    )
    ids = _rows(out)
    assert len(ids) == len(set(ids)) == N
    assert resumed.comparable() == local.comparable()
