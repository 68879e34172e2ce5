"""Untold surfaces: tilts about any in-plane axis, cylinders and spheres, scored on the truth."""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np
import pytest

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ContactPhase
from kdtransfer.sim import Scenario, build_scene, simulate
from kdtransfer.sim.scene import SURFACE_GEOM, tilt_rotation
from kdtransfer.sim.surfaces import SurfaceShape, true_frame
from kdtransfer.sim.surfaces import tilt_rotation as tilt_about


def test_tilt_about_y_is_the_original_tilt_and_about_x_turns_the_normal_in_y():
    np.testing.assert_allclose(tilt_about(7.0, 90.0), tilt_rotation(7.0), atol=1e-15)
    a = math.radians(5.0)
    np.testing.assert_allclose(tilt_about(5.0, 0.0)[:, 2], [0.0, -math.sin(a), math.cos(a)])
    f = true_frame(offset=0.004, tilt_deg=5.0, tilt_axis_deg=0.0)
    np.testing.assert_allclose(f.origin - np.array([0.45, 0.0, 0.0]), 0.004 * f.normal, atol=1e-15)


@pytest.mark.parametrize("shape", ["cylinder", "sphere"])
def test_curved_shapes_distance_normal_and_coordinates(shape):
    s = SurfaceShape(true_frame(), shape, 0.3, axis_deg=90.0)
    o = s.frame.origin
    assert float(s.distance(o)) == pytest.approx(0.0, abs=1e-15)
    assert float(s.distance(o + 0.002 * s.frame.normal)) == pytest.approx(0.002)
    np.testing.assert_allclose(s.normal_at(o + 0.002 * s.frame.normal), s.frame.normal)
    # across the cylinder axis (along x) and on the sphere the surface drops ≈ x²/(2r)
    x = 0.06
    on = o + np.array([x, 0.0, -(0.3 - math.sqrt(0.3**2 - x**2))])
    assert float(s.distance(on)) == pytest.approx(0.0, abs=1e-12)
    c = s.coordinates(on)
    np.testing.assert_allclose(c, [x, 0.0, 0.0], atol=1e-12)
    along_y = o + np.array([0.0, 0.05, 0.0])
    if shape == "cylinder":  # no curvature along the axis
        assert float(s.distance(along_y)) == pytest.approx(0.0, abs=1e-12)
    else:
        assert float(s.distance(along_y)) > 0.004


@pytest.mark.parametrize("shape", ["cylinder", "sphere"])
def test_the_mujoco_geom_is_the_shape(shape):
    s = SurfaceShape(true_frame(tilt_deg=3.0, tilt_axis_deg=30.0), shape, 0.4, axis_deg=20.0)
    scene = build_scene(shape=s)
    m = scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    g = scene.surface_geom
    kind = mujoco.mjtGeom.mjGEOM_CYLINDER if shape == "cylinder" else mujoco.mjtGeom.mjGEOM_SPHERE
    assert m.geom_type[g] == kind and m.geom_size[g, 0] == pytest.approx(0.4)
    np.testing.assert_allclose(d.geom_xpos[g], s.centre, atol=1e-12)
    if shape == "cylinder":
        np.testing.assert_allclose(d.geom_xmat[g].reshape(3, 3)[:, 2], s.axis, atol=1e-12)
    np.testing.assert_allclose(scene.surface.normal, s.frame.normal, atol=1e-15)
    assert m.geom(SURFACE_GEOM).id == g


def test_bad_surface_fields_are_rejected():
    with pytest.raises(ParameterError, match="surface_radius"):
        Scenario(surface_shape="sphere")
    with pytest.raises(ParameterError, match="surface_radius"):
        Scenario(surface_shape="cylinder", surface_radius=0.01)
    with pytest.raises(ParameterError, match="surface_shape"):
        Scenario(surface_shape="torus", surface_radius=0.3)
    assert Scenario(surface_shape="sphere", surface_radius=0.3).perturbed


@pytest.mark.parametrize(
    "fields",
    [
        {"surface_shape": "sphere", "surface_radius": 0.3},
        {"surface_shape": "cylinder", "surface_radius": 0.3, "surface_offset": 0.004},
        {"surface_tilt_deg": 8.0, "surface_tilt_axis_deg": 0.0},
    ],
    ids=["sphere", "cylinder", "tilt about x"],
)
def test_a_short_stroke_on_an_untold_surface_is_scored_on_the_true_surface(fields):
    scn = Scenario.line_drawing(force=5.0, length=0.03, duration=0.6, **fields)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the stroke starts
        res = simulate(scn, seed=0)
    m = res.metrics
    touching = res.contact_force > 0.5
    # in contact the pen is pressed ≈ 1 mm into the true surface, whatever its shape
    assert np.all(res.height[touching] < 0.0) and np.all(res.height[touching] > -2.5e-3)
    assert m["draw_completion"] >= 0.99 and m["contact_losses"] == 0, m
    # path error in the true surface's coordinates
    xy = res.tip_true_surface[:, :2]
    drawn = res.phase_mask(ContactPhase.DRAW)
    assert np.sqrt(np.mean(np.sum((xy[drawn] - res.setpoint_p[drawn]) ** 2, 1))) < 2e-3
