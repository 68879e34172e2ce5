"""kd.tracking.retime: limits on the sampled arrays, human pace, corners, shapes, force warp."""

from __future__ import annotations

import numpy as np
import pytest
from tracking_synth import min_jerk

import kdtransfer as kd
import kdtransfer.tracking.retiming as retiming
from kdtransfer.exceptions import NonFiniteError, ParameterError, RetimingError, ShapeError
from kdtransfer.tracking import CartesianLimits, retime
from kdtransfer.tracking.path_geometry import polyline_distance
from kdtransfer.tracking.shapes import SHAPES


def stroke(duration: float, length: float = 0.12, rate: float = 30.0):
    t = np.arange(0.0, duration + 1e-9, 1.0 / rate)
    s = min_jerk(t / duration)
    p = np.stack([-length / 2 + length * s, 0.003 * np.sin(np.pi * s) ** 2], axis=1)
    return t, p


def check_limits(ref: kd.tracking.Reference, lim: CartesianLimits) -> None:
    """Every limit, on the sampled arrays themselves."""
    dt = np.diff(ref.t)
    assert np.linalg.norm(ref.v, axis=1).max() <= lim.max_speed
    assert np.linalg.norm(ref.a, axis=1).max() <= lim.max_acceleration
    jerk = np.linalg.norm(np.diff(ref.a, axis=0), axis=1) / dt
    assert jerk.max() <= lim.max_jerk
    # the arrays are one consistent trajectory: v and a are the derivatives of p and v
    v_mid = np.diff(ref.p, axis=0) / dt[:, None]
    np.testing.assert_allclose(v_mid, 0.5 * (ref.v[1:] + ref.v[:-1]), atol=lim.max_jerk * 1e-6)
    a_mid = np.diff(ref.v, axis=0) / dt[:, None]
    np.testing.assert_allclose(a_mid, 0.5 * (ref.a[1:] + ref.a[:-1]), atol=lim.max_jerk * 1e-3)


def test_slow_stroke_keeps_the_human_pace() -> None:
    t, p = stroke(3.0)
    ref, rep = retime(t, p)
    lim = CartesianLimits()
    check_limits(ref, lim)
    assert rep.within_limits and rep.status == "ok" and rep.attempts == 1
    # at most the jerk filter's window is added (T_w/2 at each end): the pace is the human's
    assert rep.human_duration < rep.robot_duration <= rep.human_duration + rep.window_s
    assert rep.max_local_stretch < 1.1
    assert rep.max_deviation <= 1e-3 and rep.max_path_distance <= 1e-3
    # the reference at human time τ is where the human was at τ
    want = np.stack([np.interp(rep.human_t, t, p[:, c]) for c in range(2)], axis=1)
    assert np.linalg.norm(ref.p - want, axis=1).max() <= 1e-3
    # and τ runs with the reference clock, delayed by at most half the window
    mid = (ref.t > 1.0) & (ref.t < 2.0)
    lag = ref.t[mid] - rep.human_t[mid]
    assert lag.min() >= 0.0 and lag.max() <= rep.window_s / 2
    np.testing.assert_allclose(np.gradient(rep.human_t[mid], ref.t[mid]), 1.0, atol=0.05)
    # 1 kHz, starts on the first point at rest, ends at rest on the last point
    assert ref.dt == pytest.approx(1e-3) and ref.t0 == t[0]
    np.testing.assert_allclose(ref.p[0], p[0], atol=1e-12)
    np.testing.assert_allclose(ref.p[-1], p[-1], atol=1e-9)
    assert np.all(ref.v[[0, -1]] == 0) and np.all(ref.a[[0, -1]] == 0)


def test_fast_stroke_is_stretched_within_limits() -> None:
    t, p = stroke(0.8)  # peak speed 0.28 m/s and 1.1 m/s² — far beyond the drawing limits
    ref, rep = retime(t, p, force=5.0)
    lim = CartesianLimits()
    check_limits(ref, lim)
    assert rep.within_limits
    assert rep.stretch_factor > 1.8 and rep.max_local_stretch > 2.0
    assert rep.stretched_intervals and rep.robot_duration == pytest.approx(ref.duration, abs=2e-3)
    assert rep.max_deviation <= 1e-3  # with time stretched, the path itself is kept
    assert rep.peak_speed > 0.95 * lim.max_speed  # the stretch is not wasteful
    np.testing.assert_allclose(ref.force, 5.0)
    # the warp is monotonic and spans the human time
    assert np.all(np.diff(rep.human_t) >= 0)
    assert rep.human_t[0] == t[0] and rep.human_t[-1] == pytest.approx(t[-1])


def test_tighter_limits_and_force_warp() -> None:
    t, p = stroke(2.0)
    lim = CartesianLimits(max_speed=0.05, max_acceleration=0.2, max_jerk=2.0)
    force = 2.0 + np.sin(t)  # on the camera clock
    ref, rep = retime(t, p, force=force, limits=lim, rate=500.0)
    check_limits(ref, lim)
    assert ref.dt == pytest.approx(2e-3)
    assert rep.stretch_factor > 1.5
    np.testing.assert_allclose(ref.force, np.interp(rep.human_t, t, force), atol=1e-12)
    # the path is the same (geometrically) despite the new timing
    assert rep.max_path_distance <= 1e-3


def test_retime_a_filtered_track() -> None:
    from tracking_synth import stream

    s = stream(2)
    track = kd.tracking.FingertipFilter().filter(s.t, s.z, s.confidence)
    cal = kd.tracking.SurfaceCalibration.from_transform(s.camera_to_surface)
    xy = cal.to_drawing(track.position[:, track.valid])
    ref, rep = retime(track.t[track.valid], xy)
    check_limits(ref, CartesianLimits())
    assert rep.max_deviation <= 1e-3 and rep.max_path_distance <= 1e-3
    assert rep.solve_time_s > 0 and rep.attempts >= 1
    # and it is close to the true path too (filter error + retiming error)
    truth_xy = cal.to_drawing(s.truth)
    assert polyline_distance(ref.p, truth_xy).max() < 5e-3


@pytest.mark.parametrize("name", list(SHAPES))
@pytest.mark.parametrize("timing", ["human", "fastest"])
def test_letters_and_polylines_are_retimed_within_limits(name: str, timing: str) -> None:
    t, p = SHAPES[name]
    lim = CartesianLimits()
    ref, rep = retime(t, p, force=4.0, timing=timing)
    check_limits(ref, lim)
    assert rep.within_limits and rep.max_path_distance <= 1e-3
    assert polyline_distance(ref.p, p).max() <= 1e-3  # measured independently of the report
    # the whole path is drawn: every input vertex is passed within the tolerance
    assert polyline_distance(p, ref.p).max() <= 1e-3
    if timing == "fastest":  # never slower than with the human's pace
        _, paced = retime(t, p, force=4.0, timing="human")
        assert rep.robot_duration <= paced.robot_duration + 1e-9


@pytest.mark.parametrize("name", ["M", "polyline", "Z"])
def test_corners_are_passed_exactly_at_rest(name: str) -> None:
    t, p = SHAPES[name]
    ref, rep = retime(t, p, timing="fastest")
    assert rep.corners == len(p) - 2 and rep.stops == len(p)
    for corner in p[1:-1]:
        k = int(np.argmin(np.linalg.norm(ref.p - corner, axis=1)))
        assert np.linalg.norm(ref.p[k] - corner) < 1e-6
        assert np.linalg.norm(ref.v[k]) < 1e-3 and np.linalg.norm(ref.a[k]) < 2e-2


def test_small_turns_are_rounded_within_the_tolerance() -> None:
    # a 40-vertex polyline on a circle of 3 cm: 9° per vertex, below the corner angle
    a = np.linspace(0.0, np.pi, 21)
    p = 0.03 * np.stack([np.cos(a), np.sin(a)], 1)
    ref, rep = retime(np.linspace(0.0, 2.0, 21), p, tolerance=5e-4)
    assert rep.corners == 0 and rep.stops == 2
    assert polyline_distance(ref.p, p).max() <= 5e-4
    # ... and the pen does not stop at the vertices
    inner = (ref.t > ref.t0 + 0.5) & (ref.t < ref.t1 - 0.5)
    assert np.linalg.norm(ref.v[inner], axis=1).min() > 0.01


def test_a_pause_is_kept() -> None:
    # the human stops for 0.5 s half way along a line, pressing harder meanwhile
    t = np.array([0.0, 1.0, 1.5, 2.5])
    p = np.array([[-0.05, 0.0], [0.0, 0.0], [0.0, 0.0], [0.05, 0.0]])
    force = np.array([2.0, 2.0, 6.0, 2.0])
    ref, rep = retime(t, p, force=force)
    still = np.linalg.norm(ref.p - [0.0, 0.0], axis=1) < 1e-9
    assert still.sum() * ref.dt >= 0.5 - rep.window_s
    assert ref.force[still].max() > 4.5  # the force rise of the pause is carried (2 → 6 N)
    assert np.all(np.diff(ref.force[still][: still.sum() // 2]) >= 0)


def test_speed_cap_slows_the_stroke_and_is_reported() -> None:
    t, p = stroke(1.0)

    def cap(points: np.ndarray, tangents: np.ndarray) -> np.ndarray:
        return np.where(points[:, 0] > 0.0, 0.03, 1.0)  # right half: at most 3 cm/s

    ref, rep = retime(t, p, speed_cap=cap, timing="fastest")
    right = ref.p[:, 0] > 0.001
    assert np.linalg.norm(ref.v[right], axis=1).max() <= 0.03
    assert rep.status == "slowed by speed_cap" and rep.cap_limited_length > 0.05
    _, free = retime(t, p, timing="fastest")
    assert free.status == "ok" and rep.robot_duration > free.robot_duration + 1.0


def test_a_result_outside_the_limits_is_never_returned(monkeypatch) -> None:
    t, p = stroke(1.0)
    with pytest.raises(RetimingError, match="speed limit falls"):
        retime(t, p, speed_cap=lambda q, d: np.zeros(len(q)))
    # a planner whose samples always break the jerk limit: retime raises, naming it
    real = retiming.filtered

    def jerky(law, ts, w):
        s, v, a, tau = real(law, ts, w)
        a = a.copy()
        a[len(a) // 2] += 0.2  # a 0.2 m/s² step in 1 ms: 200 m/s³
        return s, v, a, tau

    monkeypatch.setattr(retiming, "filtered", jerky)
    with pytest.raises(RetimingError, match="jerk"):
        retime(t, p)


def test_a_dot_is_held() -> None:
    t = np.linspace(0.0, 1.0, 11)
    ref, _rep = retime(t, np.zeros((11, 2)), force=3.0)
    assert ref.duration == pytest.approx(1.0) and np.all(ref.v == 0)
    np.testing.assert_allclose(ref.force, 3.0)


def test_bad_input() -> None:
    t, p = stroke(1.0)
    bad = p.copy()
    bad[3, 0] = np.nan
    with pytest.raises(NonFiniteError, match="invalid"):
        retime(t, bad)
    with pytest.raises(ParameterError, match="strictly increasing"):
        retime(t[::-1], p)
    with pytest.raises(ShapeError):
        retime(t[:1], p[:1])
    with pytest.raises(ShapeError):
        retime(t, p.T)
    with pytest.raises(ParameterError, match="timing"):
        retime(t, p, timing="slow")
    with pytest.raises(ParameterError, match="corner_angle_deg"):
        retime(t, p, corner_angle_deg=0.0)
    with pytest.raises(ParameterError, match="ds"):
        retime(t, p, ds=0.01)
    with pytest.raises(ShapeError):
        retime(t, p, force=np.ones(3))
    with pytest.raises(ParameterError, match="Gen2"):
        CartesianLimits(max_speed=0.3)
    with pytest.raises(ParameterError):
        CartesianLimits(max_jerk=0.0)
