"""Whole-stroke metrics on real closed-loop runs: an aborted stroke is scored as such."""

from __future__ import annotations

import pytest

from kdtransfer.sim import Scenario, simulate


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
