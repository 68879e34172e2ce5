"""examples/own_loop.py: the controller driven by a user's own Pinocchio rigid-contact plant."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

import kdtransfer as kd

SCRIPT = Path(__file__).resolve().parents[2] / "examples" / "own_loop.py"


@pytest.fixture(scope="module")
def own_loop():
    spec = importlib.util.spec_from_file_location("own_loop", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["own_loop"] = module
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("own_loop", None)


def test_the_script_draws_a_line_with_the_controller(own_loop, capsys):
    res = own_loop.main(["--robot", "gen2", "--force", "5", "--length", "0.05", "--duration", "1"])
    assert "kinova_gen2: 999 ticks drawing" in capsys.readouterr().out
    assert res["draw_ticks"] >= 990  # the whole stroke in DRAW (the clock was held until then)
    assert res["force_rel_rmse"] <= 0.05
    assert res["path_rmse"] <= 1e-3
    assert res["all_ok"] == 1.0 and res["lifted"] == 1.0


def test_the_plant_keeps_its_own_pinocchio_data(own_loop):
    robot = kd.robot.ur5()
    surface = robot.default_surface()
    q0 = kd.control.start_posture(robot, surface, xy=(0.0, 0.0), height=0.01)
    plant = own_loop.PenOnPlane(robot, surface, q0)
    assert plant.data is not robot.data
    np.testing.assert_allclose(plant.tip_in_surface(), [0.0, 0.0, 0.01], atol=1e-6)
    # falling freely under zero torque the pen moves down; no contact force yet
    for _ in range(5):
        plant.step(np.zeros(robot.nv))
    assert plant.normal_force == 0.0 and plant.tip_in_surface()[2] < 0.01
