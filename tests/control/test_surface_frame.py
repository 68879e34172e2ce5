"""SurfaceFrame.from_normal / from_points: the frame they build and the inputs they refuse."""

from __future__ import annotations

import numpy as np
import pytest

from kdtransfer.exceptions import KdTransferError, NonFiniteError, ParameterError
from kdtransfer.interface.surface import SurfaceFrame


def _proper(r: np.ndarray) -> None:
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)


def test_from_normal_horizontal_is_the_default_frame():
    s = SurfaceFrame.from_normal((0.45, 0.0, 0.0), (0.0, 0.0, 2.0))
    np.testing.assert_array_equal(s.rotation, np.eye(3))
    np.testing.assert_array_equal(s.origin, [0.45, 0.0, 0.0])


def test_from_normal_tilt_about_y_matches_a_rotation_about_y():
    a = np.deg2rad(20.0)
    s = SurfaceFrame.from_normal((0.4, 0.0, 0.1), (np.sin(a), 0.0, np.cos(a)))
    ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    np.testing.assert_allclose(s.rotation, ry, atol=1e-15)


def test_from_normal_whiteboard_has_x_horizontal_and_y_up():
    s = SurfaceFrame.from_normal((0.5, 0.0, 0.3), (-1.0, 0.0, 0.0))
    _proper(s.rotation)
    np.testing.assert_allclose(s.rotation[:, 0], [0.0, -1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(s.rotation[:, 1], [0.0, 0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(s.normal, [-1.0, 0.0, 0.0], atol=1e-15)
    back = SurfaceFrame.from_normal((-0.5, 0.0, 0.3), (1.0, 0.0, 0.0))
    np.testing.assert_allclose(back.rotation[:, 1], [0.0, 0.0, 1.0], atol=1e-15)


def test_from_normal_x_axis_is_projected_into_the_plane():
    n = np.array([0.3, -0.2, 0.9])
    s = SurfaceFrame.from_normal(np.zeros(3), n, x_axis=(1.0, 1.0, 1.0))
    _proper(s.rotation)
    np.testing.assert_allclose(s.normal, n / np.linalg.norm(n), atol=1e-15)
    x = np.array([1.0, 1.0, 1.0])
    x = x - (x @ s.normal) * s.normal
    np.testing.assert_allclose(s.rotation[:, 0], x / np.linalg.norm(x), atol=1e-15)
    # a world point on the plane has height 0, one along n̂ has its distance as height
    p = s.to_world(np.array([0.1, -0.2, 0.03]))
    np.testing.assert_allclose(s.to_surface(p), [0.1, -0.2, 0.03], atol=1e-15)


def test_from_points_right_hand_rule_and_axes():
    p0, p1, p2 = np.array([0.4, 0.1, 0.0]), np.array([0.5, 0.1, 0.0]), np.array([0.4, 0.3, 0.0])
    s = SurfaceFrame.from_points(p0, p1, p2)
    np.testing.assert_allclose(s.rotation, np.eye(3), atol=1e-15)
    np.testing.assert_array_equal(s.origin, p0)
    flipped = SurfaceFrame.from_points(p0, p2, p1)
    np.testing.assert_allclose(flipped.normal, [0.0, 0.0, -1.0], atol=1e-15)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q0, q1, q2 = rng.normal(size=(3, 3))
        s = SurfaceFrame.from_points(q0, q1, q2)
        _proper(s.rotation)
        for q in (q0, q1, q2):
            assert abs(s.to_surface(q)[2]) < 1e-12
        assert s.to_surface(q1)[1] == pytest.approx(0.0, abs=1e-12)
        assert s.to_surface(q1)[0] > 0.0
        assert s.to_surface(q2)[1] > 0.0  # counter-clockwise seen from +n̂


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (((0, 0, 0), (0, 0, 0)), "normal must be a non-zero"),
        (((0, 0, 0), (0, 0, 1), (0, 0, 5)), "x_axis must have a component"),
        (((0, 0, 0), (0, 0, 1), (0, 0, 0)), "x_axis must have a component"),
        (((0, 0), (0, 0, 1)), r"origin must have shape \(3,\)"),
        (((0, 0, 0), "up"), "normal must be 3 numbers"),
        (((0, 0, 0), (0, 0, 1, 0)), r"normal must have shape \(3,\), got shape \(4,\)"),
    ],
)
def test_from_normal_refuses_bad_input(args, match):
    with pytest.raises(ParameterError, match=match):
        SurfaceFrame.from_normal(*args)


def test_from_normal_refuses_non_finite():
    with pytest.raises(NonFiniteError, match="normal must be finite"):
        SurfaceFrame.from_normal((0, 0, 0), (0, np.nan, 1))


@pytest.mark.parametrize(
    ("pts", "match"),
    [
        (((0, 0, 0), (0, 0, 0), (1, 0, 0)), "three distinct points"),
        (((0, 0, 0), (1, 0, 0), (1, 0, 0)), "three distinct points"),
        (((0, 0, 0), (1, 0, 0), (3, 0, 0)), "not collinear"),
        (((0, 0, 0), (1, 1, 1), (2, 2, 2 + 1e-13)), "not collinear"),
    ],
)
def test_from_points_refuses_degenerate_triangles(pts, match):
    with pytest.raises(KdTransferError, match=match):
        SurfaceFrame.from_points(*pts)
