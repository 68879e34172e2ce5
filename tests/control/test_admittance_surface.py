"""The admittance controller on a surface it is not told about: its online slope estimate
(control/admittance/surface_estimate.py) in a kinematic loop on a tilted spring plane, what the
estimate feeds (tip velocity, pen-axis target), its ``info`` keys and ``reset()``."""

from __future__ import annotations

import math

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.control import AdmittanceController, ContactPhase, RobotState, Setpoint
from kdtransfer.control.admittance.info import INFO_KEYS
from kdtransfer.control.admittance.limits import pen_tilt
from kdtransfer.control.admittance.surface_estimate import EstimatedSurface
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.exceptions import ParameterError
from kdtransfer.sim import min_jerk

DT = 0.01
K_SPRING = 5e3  # N/m
LINE, DURATION = 0.12, 3.0
SLOPE = math.tan(math.radians(10.0))  # the real surface: z = SLOPE·x in the told frame


class TiltedSpring:
    """q ← q + q̇ dt on the spring plane z = SLOPE·x (told frame): the force k·d along its
    normal n for a depth d, read as a wrist F/T would (told-frame x, y and normal components)."""

    def __init__(self, robot, q0, told) -> None:
        self.robot, self.q = robot, np.array(q0, dtype=float)
        self.told = told
        self.n = np.array([-SLOPE, 0.0, 1.0]) / math.hypot(1.0, SLOPE)

    def tip(self) -> np.ndarray:
        return self.told.to_surface(self.robot.tip_pose(self.q).translation)

    def force(self) -> np.ndarray:
        p = self.tip()
        depth = max(0.0, -float(p @ self.n))  # the plane passes through the told origin
        return K_SPRING * depth * self.n


def run(robot, settings=None, pen_follows=False, force=8.0, told=None):
    """The stroke over the told plane ``told`` (default: the mat) whose real surface rises
    along its x by SLOPE."""
    told = told or kd.control.SurfaceFrame()
    x0 = -LINE / 2
    q0 = kd.control.start_posture(robot, told, xy=(x0, 0.0), height=0.01 + SLOPE * x0)
    ctrl = AdmittanceController(
        robot, dt=DT, surface=told, surface_estimate=settings, pen_follows_surface=pen_follows
    )
    sim = TiltedSpring(robot, q0, told)
    qdot = np.zeros(6)
    s_draw, outs, f_true = None, [], []
    for k in range(round(5.0 / DT)):
        t = k * DT
        if s_draw is None and ctrl.phase is ContactPhase.DRAW:
            s_draw = t
        s = 0.0 if s_draw is None else t - s_draw
        pos, vel, acc = min_jerk(s / DURATION)
        sp = Setpoint(
            p=np.array([x0 + LINE * pos, 0.0]),
            v=np.array([LINE * vel / DURATION, 0.0]),
            a=np.array([LINE * acc / DURATION**2, 0.0]),
            force=force if s <= DURATION else 0.0,
            t=t,
        )
        f = sim.force()
        out = ctrl.step(RobotState(sim.q.copy(), qdot.copy(), float(f[2]), f[:2].copy(), t), sp)
        outs.append((s, out))
        f_true.append(float(np.linalg.norm(f)))
        qdot = out.qdot
        sim.q = sim.q + qdot * DT
    return ctrl, sim, outs, np.array(f_true)


def mid_stroke(outs, f_true):
    """Indices of the ticks 1.0-2.0 s into the stroke (the fast middle, 4-6 cm/s)."""
    return [i for i, (s, out) in enumerate(outs) if 1.0 <= s <= 2.0 and out.info["f_ref"] > 0]


@pytest.fixture(scope="module")
def estimate_run(robot):
    return run(robot)


def test_the_estimate_finds_the_slope_and_holds_the_force_on_it(estimate_run):
    _ctrl, _sim, outs, f_true = estimate_run
    idx = mid_stroke(outs, f_true)
    assert len(idx) > 90
    gx, gy = outs[idx[-1]][1].info["surface_slope"]
    assert gx == pytest.approx(SLOPE, rel=0.05) and abs(gy) < 1e-3
    # the true normal force stays at the reference: the surface's rise is fed forward
    assert np.max(np.abs(f_true[idx] - 8.0)) < 0.5
    assert all(outs[i][1].ok for i in idx)
    # the contact height (against which loss is decided) moves with the predicted rise, so it
    # stays where the tip is (tracked by its 0.1 s filter alone it lags by 1.2 mm)
    lag = [abs(outs[i][1].info["surface_height"] - outs[i][1].info["tip"][2]) for i in idx]
    assert max(lag) < 1e-4


def test_the_estimate_is_in_the_told_frame_of_a_turned_and_tilted_board(robot):
    """A told board turned 90° about the vertical and tilted 8° about its x axis: the slope is
    found in its frame and the force held (a world/told mix-up of the tip velocity or the
    normal would show here, not on the mat, whose frame is the world's)."""
    c, s = math.cos(math.radians(8.0)), math.sin(math.radians(8.0))
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    told = kd.control.SurfaceFrame(origin=np.array([0.45, 0.0, 0.0]), rotation=rz @ rx)
    ctrl, sim, outs, f_true = run(robot, told=told)
    idx = mid_stroke(outs, f_true)
    n_world = told.rotation @ sim.n  # the real surface's normal, world
    np.testing.assert_allclose(ctrl.estimate.normal_w, n_world, atol=0.01)
    gx, gy = outs[idx[-1]][1].info["surface_slope"]
    assert gx == pytest.approx(SLOPE, rel=0.05) and abs(gy) < 2e-3
    assert np.max(np.abs(f_true[idx] - 8.0)) < 0.5
    assert all(outs[i][1].ok for i in idx)


def test_without_the_estimate_the_force_lags_the_slope(robot):
    _ctrl, _sim, outs, f_true = run(robot, SurfaceEstimateSettings(enabled=False))
    idx = mid_stroke(outs, f_true)
    assert outs[idx[-1]][1].info["surface_slope"] == (0.0, 0.0)
    assert np.max(np.abs(f_true[idx] - 8.0)) > 1.0  # what the test above rules out


def test_the_pen_follows_the_estimated_normal_only_when_asked(robot, estimate_run):
    ctrl, sim, _, _ = estimate_run
    n_told = ctrl.surface.normal
    n_true = ctrl.surface.rotation @ sim.n
    rot_end = robot.tip_pose(sim.q).rotation  # after the stroke: the last posture held
    assert pen_tilt(rot_end, n_told) < math.radians(1.0)  # default: perpendicular to told
    _, sim_f, _, _ = run(robot, pen_follows=True)
    rot_f = robot.tip_pose(sim_f.q).rotation
    assert pen_tilt(rot_f, n_true) < math.radians(1.5)
    assert pen_tilt(rot_f, n_told) > math.radians(8.0)


def test_info_has_the_surface_keys_and_reset_clears_the_estimate(robot, estimate_run):
    ctrl, sim, outs, _ = estimate_run
    assert {"surface_slope", "surface_height"} <= set(INFO_KEYS)
    assert all(set(out.info) == set(INFO_KEYS) for _, out in outs[:5])
    assert outs[0][1].info["surface_height"] != outs[0][1].info["surface_height"]  # NaN
    assert ctrl.estimate.slope[0] > 0.1
    # a hold tick (invalid setpoint) still reports the estimate
    bad = ctrl.step(RobotState(sim.q, np.zeros(6), 0.0, None, 10.0), Setpoint(np.full(2, np.nan)))
    assert not bad.ok and bad.info["surface_slope"] == ctrl.estimate.slope
    ctrl.reset()
    assert ctrl.estimate.slope == (0.0, 0.0)
    np.testing.assert_array_equal(ctrl.estimate.normal_w, ctrl.surface.normal)
    out = ctrl.step(
        RobotState(sim.q, np.zeros(6), 0.0, None, 0.0), Setpoint(np.array([0.0, 0.0]), t=0.0)
    )
    assert out.info["surface_slope"] == (0.0, 0.0)
    assert math.isnan(out.info["surface_height"])


def test_tip_velocity_on_the_estimated_plane():
    surface = kd.control.SurfaceFrame()
    est = EstimatedSurface(surface, SurfaceEstimateSettings(slope_noise=0.0), DT, 0.5)
    est.laws._g[:2] = (0.2, -0.1)
    est.step(False, 0.0, 0.0)  # not pressing: g held, the normal and rotation updated
    n = est.normal_s
    np.testing.assert_allclose(n, np.array([-0.2, 0.1, 1.0]) / math.sqrt(1.05))
    v = est.tip_velocity(0.05, 0.02, 0.0, True)
    assert v[2] == pytest.approx(0.2 * 0.05 - 0.1 * 0.02)  # the rise under the pen
    assert v @ n == pytest.approx(0.0, abs=1e-15)  # on the estimated plane
    v_n = est.tip_velocity(0.05, 0.02, -0.01, True) - v
    np.testing.assert_allclose(v_n, -0.01 * n, atol=1e-15)  # the admittance speed along n̂
    np.testing.assert_array_equal(est.tip_velocity(0.05, 0.02, -0.01, False), [0.05, 0.02, -0.01])
    told_goal = surface.tool_rotation(0.3)
    np.testing.assert_array_equal(est.pen_goal(told_goal), told_goal)  # pen_follows off
    follow = EstimatedSurface(surface, SurfaceEstimateSettings(slope_noise=0.0), DT, 0.5, True)
    follow.laws._g[:2] = (0.2, -0.1)
    follow.step(False, 0.0, 0.0)
    goal = follow.pen_goal(told_goal)
    np.testing.assert_allclose(goal[:, 2], -follow.normal_w, atol=1e-14)  # pen along −n̂
    np.testing.assert_allclose(goal.T @ goal, np.eye(3), atol=1e-14)


def test_reference_on_the_estimated_plane_only_with_map_reference():
    surface = kd.control.SurfaceFrame()
    p, v = np.array([0.1, 0.0]), np.array([0.05, 0.0])
    for on in (False, True):
        st = SurfaceEstimateSettings(slope_noise=0.0, map_reference=on)
        est = EstimatedSurface(surface, st, DT, 0.5)
        est.laws._g[:2] = (SLOPE, 0.0)
        est.step(False, 0.0, 0.0)
        p2, v2 = est.reference(p, v)
        c = math.cos(math.radians(10.0)) if on else 1.0
        np.testing.assert_allclose(p2, [0.1 * c, 0.0], atol=1e-15)
        np.testing.assert_allclose(v2, [0.05 * c, 0.0], atol=1e-15)


@pytest.mark.parametrize("kwargs", [{"surface_estimate": "on"}, {"pen_follows_surface": 1}])
def test_bad_surface_arguments_raise(robot, kwargs):
    with pytest.raises(ParameterError, match=next(iter(kwargs))):
        AdmittanceController(robot, **kwargs)
