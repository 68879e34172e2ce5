"""Untold surface shapes and tilts are applied to the surface the controller is told about (any
robot's default surface or a given SurfaceFrame), not to the Gen2's mat."""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import SurfaceFrame
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ContactPhase
from kdtransfer.sim import Scenario, build_scene, simulate, true_surface
from kdtransfer.sim.surfaces import SurfaceShape, tilt_rotation, true_frame

WHITEBOARD = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))


def test_true_frame_tilts_about_the_nominal_surfaces_own_axes():
    offset, tilt = 0.004, 7.0
    f = true_frame(offset, tilt, 0.0, nominal=WHITEBOARD)
    np.testing.assert_allclose(f.rotation, WHITEBOARD.rotation @ tilt_rotation(tilt, 0.0))
    # a tilt about the board's own x axis keeps that axis in the plane
    np.testing.assert_allclose(f.rotation[:, 0], WHITEBOARD.rotation[:, 0], atol=1e-15)
    assert math.degrees(math.acos(f.normal @ WHITEBOARD.normal)) == pytest.approx(tilt)
    np.testing.assert_allclose(f.origin - WHITEBOARD.origin, offset * f.normal, atol=1e-15)
    # about its own y axis (90°) it is the tilt of ``true_surface`` (the scene's own law)
    g = true_frame(offset, tilt, 90.0, nominal=WHITEBOARD)
    ref = true_surface(offset, tilt, WHITEBOARD)
    np.testing.assert_allclose(g.rotation, ref.rotation, atol=1e-15)
    np.testing.assert_allclose(g.origin, ref.origin, atol=1e-15)


def test_scenario_true_shape_follows_the_told_surface_and_robot():
    sphere = {"surface_shape": "sphere", "surface_radius": 0.3, "surface_offset": 0.002}
    on_board = Scenario.line_drawing(force=5.0, surface=WHITEBOARD, **sphere).true_shape()
    np.testing.assert_allclose(on_board.frame.origin, WHITEBOARD.origin + 0.002 * WHITEBOARD.normal)
    np.testing.assert_allclose(on_board.centre, on_board.frame.origin - 0.3 * WHITEBOARD.normal)
    ur5 = kd.robot.ur5()
    on_ur5 = Scenario.line_drawing(force=5.0, robot=ur5, **sphere).true_shape()
    np.testing.assert_allclose(
        on_ur5.frame.origin, ur5.default_surface().origin + np.array([0.0, 0.0, 0.002])
    )
    # an explicit nominal (what simulate passes) wins over the scenario's own
    given = Scenario(surface=WHITEBOARD, **sphere).true_shape(ur5.default_surface())
    np.testing.assert_allclose(given.frame.origin, on_ur5.frame.origin)


def test_the_scene_puts_a_curved_untold_surface_on_the_told_whiteboard():
    scn = Scenario.line_drawing(
        force=5.0, surface=WHITEBOARD, surface_shape="cylinder", surface_radius=0.4
    )
    shape = scn.true_shape(WHITEBOARD)
    scene = build_scene(robot=kd.robot.kinova_gen2(), surface=WHITEBOARD, shape=shape)
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    g = scene.surface_geom
    assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER
    np.testing.assert_allclose(
        d.geom_xpos[g], WHITEBOARD.origin - 0.4 * WHITEBOARD.normal, atol=1e-12
    )
    # the axis along the board's y (world up): a stroke along the board's x crosses the crown
    np.testing.assert_allclose(
        d.geom_xmat[g].reshape(3, 3)[:, 2], WHITEBOARD.rotation[:, 1], atol=1e-12
    )
    np.testing.assert_allclose(scene.surface.origin, WHITEBOARD.origin, atol=0)


def test_an_untold_tilt_that_makes_the_told_surface_face_down_is_refused():
    # the board's x axis is world −y: +10° about it turns the normal (−x) towards −z
    shape = SurfaceShape(true_frame(0.0, 10.0, 0.0, nominal=WHITEBOARD))
    assert shape.frame.normal[2] == pytest.approx(-math.sin(math.radians(10.0)))
    with pytest.raises(ParameterError, match="tilted surface normal"):
        build_scene(surface=WHITEBOARD, shape=shape)
    down = Scenario.line_drawing(
        force=5.0, surface=WHITEBOARD, surface_tilt_deg=10.0, surface_tilt_axis_deg=0.0
    )
    with pytest.raises(ParameterError, match="tilted surface normal"):
        simulate(down)
    up = down.replace(surface_tilt_deg=-10.0).true_shape()
    build_scene(surface=WHITEBOARD, shape=up)  # facing up: accepted
    with pytest.raises(ParameterError, match="shape must be a SurfaceShape"):
        build_scene(shape=WHITEBOARD)  # type: ignore[arg-type]


def test_a_short_stroke_on_the_whiteboard_with_an_untold_offset_is_scored_on_the_truth():
    # starts where the 12 cm line of the whiteboard scenario starts (the Gen2 finds no
    # pen-perpendicular start posture near the board's centre line)
    scn = Scenario.line_drawing(
        force=5.0,
        length=0.03,
        duration=0.6,
        centre=(-0.045, 0.0),
        surface=WHITEBOARD,
        surface_offset=0.003,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the stroke starts, no MuJoCo warning
        res = simulate(scn, seed=0)
    np.testing.assert_allclose(res.surface.origin, WHITEBOARD.origin)
    np.testing.assert_allclose(
        res.surface_shape.frame.origin, WHITEBOARD.origin + 0.003 * WHITEBOARD.normal, atol=1e-15
    )
    touching = res.contact_force > 0.5
    # pressed ≈ 1 mm into the true (offset) board, 3 mm in front of the told one
    assert np.all(res.height[touching] < 0.0) and np.all(res.height[touching] > -2.5e-3)
    told_height = res.tip_surface[touching, 2]
    assert np.all(told_height > 0.0005) and np.all(told_height < 0.003)
    m = res.metrics
    assert m["draw_completion"] >= 0.99 and m["contact_losses"] == 0, m
    assert m["force_rel_rmse"] < 0.05 and m["path_rmse"] < 1e-3, m
    drawn = res.phase_mask(ContactPhase.DRAW)
    xy = res.tip_true_surface[drawn, :2]
    assert np.sqrt(np.mean(np.sum((xy - res.setpoint_p[drawn]) ** 2, 1))) < 1e-3
