"""Whole-stroke metrics on real closed-loop runs: an aborted stroke is scored as such."""

from __future__ import annotations

import math
import warnings

import pytest

from kdtransfer.sim import Scenario, StrokeNotStartedWarning, simulate
from kdtransfer.sim.scenario import OffMatWarning


def test_a_stroke_aborted_halfway_in_simulation_scores_half_completion():
    # the surface disappears half way through a 0.6 s stroke: the controller reports the loss
    # and lifts; the second half of the planned stroke is not drawn
    scn = Scenario.line_drawing(force=6.0, length=0.03, duration=0.6, surface_removed_at=0.3)
    m = simulate(scn, seed=0).metrics
    assert m["draw_completion"] == pytest.approx(0.5, abs=0.03), m
    assert m["force_rel_rmse"] > 0.6, m  # ≈ √0.5 of the reference's RMS
    assert m["path_max"] > 2e-3, m  # the pen fell past the old surface or lifted off it
    # DRAW-only scores hide it
    assert m["draw_force_rel_rmse"] < 0.4 * m["force_rel_rmse"], m


def test_a_full_stroke_scores_full_completion():
    m = simulate(Scenario.line_drawing(force=6.0, length=0.03, duration=0.6), seed=0).metrics
    assert m["draw_completion"] == pytest.approx(1.0), m
    assert m["force_rmse"] == pytest.approx(m["draw_force_rmse"], rel=1e-6), m
    assert m["path_rmse"] == pytest.approx(m["draw_path_rmse"], rel=1e-6), m


def test_a_stroke_leaving_the_mat_with_mat_feedback_warns():
    with pytest.warns(OffMatWarning, match="leaves the 16 × 10 cm mat"):
        Scenario.line_drawing(length=0.2, force_source="mat")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Scenario.line_drawing(length=0.12, force_source="mat")  # on the mat: no warning
        Scenario.line_drawing(length=0.2)  # the wrist sensor does not need the mat


def test_a_stroke_that_never_starts_warns_and_says_why():
    # a 0.5 s approach (+ the 2 s onset ramp of 40 N at 20 N/s) ends before the pen, 5 cm up
    # (its last 2 cm at 10 mm/s), touches: the run says why
    scn = Scenario.line_drawing(
        force=40.0, length=0.03, duration=0.6, approach_timeout=0.5, start_height=0.05
    )
    with pytest.warns(
        StrokeNotStartedWarning, match="no contact within the approach budget of 2.5"
    ):
        res = simulate(scn, seed=0)
    m = res.metrics
    assert m["stroke_started"] == 0.0 and m["stroke_failure"] == 1.0
    assert m["draw_completion"] == 0.0 and m["force_rel_rmse"] == pytest.approx(1.0)
    assert all(math.isfinite(m[k]) for k in ("force_rmse", "path_rmse", "path_max"))
