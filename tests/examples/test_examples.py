"""The examples in examples/ run, and do what their docstrings say."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_elbow_posture_task_holds_the_elbow_swivel_without_hurting_the_stroke():
    res = _load("elbow_posture_task").main(["--duration", "2", "--weight", "0.05"])
    plain, held = res["default tasks"], res["+ elbow task"]
    assert held["elbow_deviation_rad"] < 0.5 * plain["elbow_deviation_rad"]
    assert held["force_rel_rmse"] <= 1.1 * plain["force_rel_rmse"] + 1e-3
    assert held["path_rmse_mm"] <= 1.1 * plain["path_rmse_mm"] + 0.01


@pytest.mark.slow
def test_joint_centering_limit_keeps_the_joint_in_its_band():
    res = _load("joint_centering_limit").main(["--duration", "2", "--band", "0.002"])
    assert res["default limits"]["beyond_band_rad"] > 1e-3  # the stroke would leave the band
    assert res["+ band limit"]["beyond_band_rad"] < 1e-4
    assert res["+ band limit"]["draw_completion"] >= 0.99
    assert res["+ band limit"]["speed_over_limit"] <= 1.0


@pytest.mark.slow
def test_whiteboard_pen_yaw_task_turns_the_pen_about_its_axis():
    res = _load("whiteboard_pen_yaw").main(["--duration", "2", "--turn", "20"])
    assert abs(res["default tasks"]["yaw_error_deg"]) > 3.0
    assert abs(res["+ pen-yaw task"]["yaw_error_deg"]) < 1.0
    assert res["+ pen-yaw task"]["path_rmse_mm"] < 1.0


@pytest.mark.slow
def test_tool_x_force_axis_presses_with_the_tool_x_and_pushes_sideways():
    res = _load("tool_x_force_axis").main(["--duration", "2"])
    pressed, side = res["tool x presses"], res["+ sideways force"]
    assert pressed["axis_angle_deg"] < 1.0  # the tip x axis stays along −n̂
    assert pressed["draw_completion"] >= 0.99
    assert pressed["force_rel_rmse"] < 0.02 and pressed["path_rmse_mm"] < 0.5
    assert side["side_force_n"] == pytest.approx(1.5, rel=0.1)  # the wanted sideways push
    assert side["draw_completion"] >= 0.99 and side["force_rel_rmse"] < 0.05
