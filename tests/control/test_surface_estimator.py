"""SurfaceEstimator: recursive least squares on contact points (+ force direction)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kdtransfer.control.shared.surface_estimator import SurfaceEstimator
from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.surface import SurfaceFrame

NOMINAL = SurfaceFrame()
DT = 1e-3


def plane(gx: float, gy: float, h: float = 0.0):
    """Height and outward unit normal (world) of z = h + gx x + gy y in the nominal frame."""
    n = np.array([-gx, -gy, 1.0]) / math.sqrt(1 + gx * gx + gy * gy)

    def point(xy: np.ndarray) -> np.ndarray:
        z = h + gx * xy[0] + gy * xy[1]
        return NOMINAL.to_world(np.array([xy[0], xy[1], z]))

    return point, NOMINAL.rotation @ n


def circle(n: int, radius: float = 0.03) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n)
    return radius * np.stack([np.cos(a), np.sin(a)], 1)


def line(n: int, length: float = 0.12) -> np.ndarray:
    return np.stack([np.linspace(-length / 2, length / 2, n), np.zeros(n)], 1)


def run(est: SurfaceEstimator, path: np.ndarray, point, f_dir=None, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    out = None
    for xy in path:
        p = point(xy) + noise * rng.standard_normal(3)
        out = est.update(p, True, f_dir(xy) if f_dir is not None else None)
    return out


def test_a_tilted_offset_plane_is_found_from_a_curved_stroke():
    gx, gy, h = math.tan(math.radians(5.0)), math.tan(math.radians(-3.0)), 0.004
    point, n_true = plane(gx, gy, h)
    est = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=10.0, max_height_rate=1.0)
    e = run(est, circle(3000), point)
    np.testing.assert_allclose(e.gradient, [gx, gy], atol=1e-4)
    assert e.height == pytest.approx(h, abs=5e-5)
    assert np.degrees(np.arccos(e.normal @ n_true)) < 0.01
    # the frame: on the plane, z the normal; a plane point is at height 0 in it
    assert abs(e.height_above(point(np.array([0.01, -0.02])))) < 1e-6
    np.testing.assert_allclose(e.frame.normal, e.normal)
    assert e.tilt_deg == pytest.approx(math.degrees(math.atan(math.hypot(gx, gy))), abs=0.01)


def test_noisy_contact_points_still_give_the_plane():
    gx, gy = math.tan(math.radians(8.0)), 0.0
    point, _ = plane(gx, gy)
    est = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=10.0)
    e = run(est, circle(3000), point, noise=2e-4)
    np.testing.assert_allclose(e.gradient, [gx, gy], atol=3e-3)
    assert e.gradient_std.max() < 5e-3  # and it knows it is well determined


def test_a_straight_line_cannot_observe_the_tilt_about_its_own_direction():
    # the plane slopes across the stroke (tilt about x): contact points on the x axis all lie
    # at the same height, whatever g_y is
    gx, gy = math.tan(math.radians(4.0)), math.tan(math.radians(6.0))
    point, _ = plane(gx, gy)
    est = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=10.0, tilt_prior_std=0.05)
    e = run(est, line(1500), point)
    assert e.gradient[0] == pytest.approx(gx, abs=1e-4)  # along the stroke: observed
    assert e.gradient[1] == pytest.approx(0.0, abs=1e-9)  # across: stays at the prior
    assert e.gradient_std[1] == pytest.approx(0.05, rel=1e-6)  # ... and says so
    assert e.gradient_std[0] < 1e-3
    # no wind-up: a long straight stroke keeps the unobserved direction at the prior's spread
    e = run(est, np.vstack([line(1500)] * 2), point)
    assert e.gradient_std[1] <= 0.05 * (1 + 1e-9)


def test_the_force_direction_observes_the_tilt_about_the_stroke_direction():
    gx, gy = math.tan(math.radians(4.0)), math.tan(math.radians(6.0))
    point, n_true = plane(gx, gy)
    mu = 0.3  # sliding friction along −(stroke direction) = −x on this stroke
    u_world = NOMINAL.rotation @ np.array([1.0, 0.0, gx]) / math.hypot(1.0, gx)

    def f_dir(_xy):
        return n_true - mu * u_world

    est = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=10.0)
    e = run(est, line(1500), point, f_dir=f_dir)
    np.testing.assert_allclose(e.gradient, [gx, gy], atol=2e-3)
    assert e.gradient_std[1] < 5e-3
    # friction along the stroke does not bias the tilt along it either
    assert e.gradient[0] == pytest.approx(gx, abs=1e-3)


def test_the_normal_turns_no_faster_than_its_rate_bound():
    gx = math.tan(math.radians(15.0))
    point, _ = plane(gx, 0.0)
    rate = 0.5  # rad/s
    est = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=rate)
    normals = []
    for xy in circle(600):
        normals.append(est.update(point(xy), True).normal)
    turns = np.arccos(np.clip(np.sum(np.array(normals[1:]) * normals[:-1], axis=1), -1, 1))
    assert turns.max() <= rate * DT * (1 + 1e-6)
    assert turns.max() >= 0.99 * rate * DT  # the bound is what limited it
    # with time it gets there
    e = run(est, circle(2500), point)
    assert e.gradient[0] == pytest.approx(gx, abs=1e-3)


def test_the_height_moves_no_faster_than_its_rate_bound():
    point, _ = plane(0.0, 0.0, h=0.01)
    est = SurfaceEstimator(NOMINAL, dt=DT, max_height_rate=0.02)
    heights = [est.update(point(xy), True).height for xy in circle(200)]
    assert np.max(np.diff(np.r_[0.0, heights])) <= 0.02 * DT * (1 + 1e-9)


def test_forgetting_follows_a_surface_that_changes():
    est = SurfaceEstimator(NOMINAL, dt=DT, memory=0.2, max_turn_rate=10.0)
    run(est, circle(1200), plane(math.tan(math.radians(5.0)), 0.0)[0])
    gx = math.tan(math.radians(-5.0))
    e = run(est, circle(1200), plane(gx, 0.0)[0])
    assert e.gradient[0] == pytest.approx(gx, abs=2e-3)
    # without forgetting (a very long memory) the old surface would still weigh half
    slow = SurfaceEstimator(NOMINAL, dt=DT, memory=1e6, max_turn_rate=10.0)
    run(slow, circle(1200), plane(math.tan(math.radians(5.0)), 0.0)[0])
    e_slow = run(slow, circle(1200), plane(gx, 0.0)[0])
    assert abs(e_slow.gradient[0]) < 0.5 * abs(gx)


def test_held_out_of_contact_and_cleared_by_reset():
    point, _ = plane(0.05, 0.0, h=0.003)
    est = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=10.0, max_height_rate=1.0)
    e = run(est, circle(1000), point)
    held = est.update(point(np.zeros(2)) + np.array([0.0, 0.0, 0.05]), False)  # lifted: ignored
    assert held is e and est.estimate.n_points == 1000
    est.reset()
    e0 = est.estimate
    assert e0.n_points == 0 and e0.height == 0.0
    np.testing.assert_allclose(e0.normal, NOMINAL.normal)
    np.testing.assert_allclose(e0.frame.origin, NOMINAL.origin)
    np.testing.assert_allclose(e0.gradient_std, [0.05, 0.05])


def test_a_tilted_nominal_frame_is_the_reference():
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # yawed 90°
    nominal = SurfaceFrame(origin=np.array([0.4, 0.1, 0.02]), rotation=rot)
    est = SurfaceEstimator(nominal, dt=DT, max_turn_rate=10.0)
    gx = 0.05
    for xy in circle(1200):
        est.update(nominal.to_world(np.array([xy[0], xy[1], gx * xy[0]])), True)
    assert est.estimate.gradient[0] == pytest.approx(gx, abs=1e-4)


def test_bad_input_is_rejected():
    with pytest.raises(ParameterError, match="memory"):
        SurfaceEstimator(memory=0.0)
    with pytest.raises(ParameterError, match="max_turn_rate"):
        SurfaceEstimator(max_turn_rate=float("nan"))
    est = SurfaceEstimator()
    with pytest.raises(ShapeError, match="p_tip_world"):
        est.update(np.zeros(2), True)
    with pytest.raises(NonFiniteError):
        est.update(np.array([np.nan, 0.0, 0.0]), True)
    with pytest.raises(ShapeError, match="f_dir"):
        est.update(NOMINAL.origin, True, f_dir=np.zeros(2))


def test_on_a_simulated_stroke_over_an_untold_tilt():
    # MuJoCo contact points and contact-force directions of a stroke along x on a surface
    # tilted 8° about x (across the stroke): the force direction reveals the tilt
    from kdtransfer.control import ContactPhase
    from kdtransfer.sim import Scenario, simulate
    from kdtransfer.sim.result import PHASE_CODE

    scn = Scenario.line_drawing(
        force=6.0, length=0.06, duration=1.5, surface_tilt_deg=8.0, surface_tilt_axis_deg=0.0
    )
    res = simulate(scn, seed=0)
    # the sliding pen's samples (DRAW): while it presses at rest (RAMP_UP) static friction
    # holds part of the push and the force direction is not the normal's
    draw = res.phase == PHASE_CODE[ContactPhase.DRAW]
    touching = (res.contact_force > 1.0) & draw
    est = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=10.0)
    without = SurfaceEstimator(NOMINAL, dt=DT, max_turn_rate=10.0)
    for p, f, c in zip(res.tip_pos, res.contact_world, touching, strict=True):
        est.update(p, bool(c), f_dir=f)
        without.update(p, bool(c))
    g = math.tan(math.radians(8.0))
    assert est.estimate.gradient[1] == pytest.approx(g, abs=0.01)
    assert abs(est.estimate.gradient[0]) < 0.01
    # contact points alone hardly observe it: the pen's ≈ 1 mm sideways wander is all the
    # spread across the stroke there is, and the estimate says it is uncertain
    assert without.estimate.gradient_std[1] > 5 * est.estimate.gradient_std[1]
    # the height of the pen-tip plane: the tip is ≈ its radius above the material (pressed in)
    assert abs(est.estimate.height_above(res.tip_pos[touching][-1])) < 5e-4
