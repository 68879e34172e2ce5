"""The kernel's surface-slope law (control/shared/surface_law.py): an independent NumPy statement of
the law as the oracle, convergence on synthetic contact data, gates, bounds, the shrinkage and
the reference map."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from kdtransfer.control.shared.surface_law import (
    SURFACE_SETTINGS,
    SurfaceEstimateSettings,
    acted_slope,
    reference_map,
    slope_step,
    unit_normal,
)
from kdtransfer.exceptions import ParameterError

DT = 1e-3


def _step_fn() -> ca.Function:
    g, v, f = ca.SX.sym("g", 2), ca.SX.sym("v", 3), ca.SX.sym("f", 3)
    info = ca.SX.sym("info")
    pressing, has_tan = ca.SX.sym("pressing"), ca.SX.sym("has_tan")
    s = {k: ca.SX.sym(k) for k in SURFACE_SETTINGS}
    out = slope_step(g, info, v, f, pressing, has_tan, s, DT)
    args = [g, info, v, f, pressing, has_tan, ca.vertcat(*s.values())]
    return ca.Function("step", args, [out])


STEP = _step_fn()


def settings_vector(st: SurfaceEstimateSettings) -> np.ndarray:
    vals = st.values()
    return np.array([vals[k] for k in SURFACE_SETTINGS])


DEFAULT = SurfaceEstimateSettings()


def step_info(g, v, f, pressing=True, has_tan=True, st=DEFAULT, info=1.0) -> np.ndarray:
    """(g_x, g_y, ι) after one tick from (g, ι)."""
    out = STEP(g, info, v, f, float(pressing), float(has_tan), settings_vector(st))
    return np.asarray(out).ravel()


def step(g, v, f, pressing=True, has_tan=True, st=DEFAULT, info=1.0) -> np.ndarray:
    """g after one tick (an informed estimate, ι = 1, unless ``info`` says otherwise)."""
    return step_info(g, v, f, pressing, has_tan, st, info)[:2]


def oracle(g, v, f, pressing, has_tan, st: SurfaceEstimateSettings, info=1.0) -> np.ndarray:
    """The law as the module docstring states it, in NumPy: (g_x, g_y, ι)."""
    g, v, f = (np.asarray(a, dtype=float) for a in (g, v, f))
    if not st.enabled:
        return np.zeros(3)
    speed = math.hypot(v[0], v[1])
    if not (pressing and speed > st.slide_speed and abs(v[2]) <= st.max_slope * speed):
        new = g.copy()
    else:
        u = v[:2] / speed
        w = np.array([-u[1], u[0]])
        e_u = v[2] / speed - g @ u
        rise = g @ u
        t = np.array([u[0], u[1], rise]) / math.sqrt(1 + rise**2)
        fp = f - (f @ t) * t
        e_w = 0.0
        if st.use_force_direction and has_tan and fp[2] > 1e-3:
            e_w = -(fp[:2] @ w) / fp[2] - g @ w
        a = min(1.0, speed * DT / st.slope_track_length)
        info = info * (1.0 - a) + a
        k = a / max(st.slope_prior + (1.0 - st.slope_prior) * info, 1e-12)
        delta = k * (e_u * u + e_w * w)
        n = np.linalg.norm(delta)
        if n > st.max_slope_rate * DT:
            delta *= st.max_slope_rate * DT / n
        new = g + delta
    n = np.linalg.norm(new)
    if n > st.max_slope:
        new *= st.max_slope / n
    return np.array([*new, info])


@pytest.mark.parametrize("seed", range(3))
def test_kernel_law_matches_the_stated_law(seed: int) -> None:
    rng = np.random.default_rng(seed)
    variants = [
        SurfaceEstimateSettings(),
        SurfaceEstimateSettings(use_force_direction=True),
        SurfaceEstimateSettings(max_slope_rate=50.0, slope_track_length=1e-3),
        SurfaceEstimateSettings(max_slope=0.05, use_force_direction=True),
        SurfaceEstimateSettings(slope_prior=0.0),
        SurfaceEstimateSettings(slope_prior=1.0, max_slope_rate=50.0),
        SurfaceEstimateSettings(enabled=False),
    ]
    for _ in range(200):
        st = variants[rng.integers(len(variants))]
        g = rng.normal(0, 0.2, 2)
        v = rng.normal(0, 0.05, 3)
        f = np.array([*rng.normal(0, 2, 2), rng.uniform(-1, 10)])
        pressing, has_tan = bool(rng.integers(2)), bool(rng.integers(2))
        info = float(rng.choice([0.0, rng.uniform(0, 1), 1.0]))
        np.testing.assert_allclose(
            step_info(g, v, f, pressing, has_tan, st, info),
            oracle(g, v, f, pressing, has_tan, st, info),
            rtol=1e-9,
            atol=1e-12,
        )


def slide(g_true, n_ticks=1500, speed=0.05, direction=(1.0, 0.0), mu=0.3, st=None, has_tan=True):
    """The pen sliding on the plane z = g_true·(x, y) at ``speed``; the F/T sees 8 N along the
    normal plus kinetic friction μ N against the motion, along the surface."""
    st = st or SurfaceEstimateSettings(max_slope_rate=10.0, use_force_direction=True)
    g_true = np.asarray(g_true, dtype=float)
    d = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    v = np.array([*(speed * d), speed * (g_true @ d)])
    n = np.array([-g_true[0], -g_true[1], 1.0]) / math.sqrt(1 + g_true @ g_true)
    t = v / np.linalg.norm(v)
    f = 8.0 * n - mu * 8.0 * t
    g = np.zeros(2)
    for _ in range(n_ticks):
        g = step(g, v, f, True, has_tan, st)
    return g


def test_slope_along_the_stroke_from_the_contact_points_only() -> None:
    g = slide([0.2, 0.1], has_tan=False)
    assert g[0] == pytest.approx(0.2, abs=2e-3)  # observed: along the stroke
    assert g[1] == 0.0  # across a straight stroke: not observable without the force direction


def test_slope_across_the_stroke_from_the_force_direction() -> None:
    g = slide([0.2, 0.1], has_tan=True)
    np.testing.assert_allclose(g, [0.2, 0.1], atol=2e-3)
    g = slide([-0.1, 0.25], direction=(0.0, 1.0))
    np.testing.assert_allclose(g, [-0.1, 0.25], atol=2e-3)
    off = slide(
        [0.2, 0.1], st=SurfaceEstimateSettings(max_slope_rate=10.0, use_force_direction=False)
    )
    assert off[1] == 0.0


def test_the_estimate_forgets_over_the_track_length() -> None:
    st = SurfaceEstimateSettings(max_slope_rate=100.0, slope_track_length=0.004)
    # 4 mm slid at 50 mm/s = 80 ticks: 1 − e⁻¹ of the way (a discrete first-order step)
    g = slide([0.2, 0.0], n_ticks=80, st=st, has_tan=False)
    expected = 0.2 * (1 - (1 - 0.05 * DT / 0.004) ** 80)
    assert g[0] == pytest.approx(expected, rel=1e-9)
    assert g[0] == pytest.approx(0.2 * (1 - math.exp(-1)), rel=0.01)


@pytest.mark.parametrize("prior", [0.0, 0.25, 1.0])
def test_a_fresh_estimate_averages_the_prior_and_what_it_has_seen(prior: float) -> None:
    """After a reset (ι = 0) the gain is a / (ι₀ + (1 − ι₀) ι): the estimate is the
    distance-weighted mean of the told plane's 0 (weight ι₀ (1 − a)ⁿ) and of the samples
    (forgetting (1 − a) per tick); ι₀ = 0 takes the first sample whole, ι₀ = 1 is the plain
    first-order lag from 0; ι grows as 1 − (1 − a)ⁿ."""
    st = SurfaceEstimateSettings(max_slope_rate=100.0, slope_track_length=0.004, slope_prior=prior)
    f = np.array([0.0, 0.0, 8.0])
    a = 0.05 * DT / 0.004
    first = step_info([0.0, 0.0], [0.05, 0.0, 0.05 * 0.08], f, st=st, info=0.0)
    np.testing.assert_allclose(first, [0.08 * a / (prior + (1 - prior) * a), 0.0, a], rtol=1e-12)
    slopes = [0.08, 0.04, 0.09, 0.06, 0.03] * 8  # steps within the rate bound (0.1)
    state = np.zeros(3)
    for sl in slopes:
        state = step_info(state[:2], [0.05, 0.0, 0.05 * sl], f, st=st, info=state[2])
    n = len(slopes)
    weights = a * (1 - a) ** np.arange(n)[::-1]
    prior_weight = prior * (1 - a) ** n
    expected = weights @ slopes / (weights.sum() + prior_weight)
    assert state[0] == pytest.approx(expected, rel=1e-9)
    assert state[2] == pytest.approx(1 - (1 - a) ** n, rel=1e-12)
    # an informed estimate (ι = 1) moves by a of the error: the steady LMS tracker
    assert step([0.0, 0.0], [0.05, 0.0, 0.004], f, st=st)[0] == pytest.approx(a * 0.08, rel=1e-12)
    # not sliding: ι held too
    held = step_info([0.1, 0.0], [0.001, 0.0, 0.0], f, st=st, info=0.3)
    np.testing.assert_array_equal(held, [0.1, 0.0, 0.3])


def test_held_when_not_pressing_or_not_sliding() -> None:
    g0 = np.array([0.05, -0.02])
    f = np.array([1.0, 0.0, 8.0])
    assert np.array_equal(step(g0, [0.05, 0.0, 0.02], f, pressing=False), g0)
    assert np.array_equal(step(g0, [0.004, 0.0, 0.002], f), g0)  # below slide_speed 5 mm/s
    assert not np.array_equal(step(g0, [0.006, 0.0, 0.002], f), g0)
    # rising faster than the steepest slope followed (0.577) explains: a step, not a slope
    assert np.array_equal(step(g0, [0.05, 0.0, 0.03], f), g0)
    assert not np.array_equal(step(g0, [0.05, 0.0, 0.028], f), g0)


def test_rate_and_slope_bounds() -> None:
    st = SurfaceEstimateSettings(max_slope_rate=2.0, slope_track_length=1e-5)
    g = step([0.0, 0.0], [0.05, 0.0, 0.025], [0.0, 0.0, 8.0], st=st)  # slope 0.5 in one tick
    assert np.linalg.norm(g) == pytest.approx(2.0 * DT, rel=1e-12)
    # the force direction says 0.3 across the stroke, the kinematics 0.08 along: |g| → 0.1
    st = SurfaceEstimateSettings(
        max_slope=0.1, max_slope_rate=100.0, slope_track_length=1e-5, use_force_direction=True
    )
    f = 8.0 * np.array([0.0, -0.3, 1.0]) / math.sqrt(1.09)
    g = np.zeros(2)
    for _ in range(100):
        g = step(g, [0.05, 0.0, 0.004], f, st=st)
    assert np.linalg.norm(g) == pytest.approx(0.1, rel=1e-12)
    disabled = SurfaceEstimateSettings(enabled=False)
    out = step_info([0.3, 0.1], [0.05, 0, 0.01], [0, 0, 8.0], st=disabled, info=0.5)
    assert np.array_equal(out, [0, 0, 0])


def _num(expr_fn, *args):
    syms = [ca.SX.sym(f"a{i}", np.size(a)) for i, a in enumerate(args)]
    return np.asarray(ca.Function("f", syms, [expr_fn(*syms)])(*args))


def test_acted_slope_shrinks_within_the_noise_floor() -> None:
    s = {"slope_noise": 0.01}
    small = _num(lambda g: acted_slope(g, s), np.array([0.005, 0.0])).ravel()
    assert small[0] == pytest.approx(0.005 * 0.2, rel=1e-12)  # 0.25e-4 / (0.25e-4 + 1e-4)
    big = _num(lambda g: acted_slope(g, s), np.array([0.0, math.tan(math.radians(15))])).ravel()
    assert big[1] == pytest.approx(math.tan(math.radians(15)) * 0.99861, rel=1e-4)


def test_unit_normal_and_reference_map_of_a_tilt() -> None:
    th = math.radians(12.0)
    n = _num(unit_normal, np.array([-math.tan(th), 0.0])).ravel()
    np.testing.assert_allclose(n, [math.sin(th), 0.0, math.cos(th)], atol=1e-15)
    M = _num(lambda v: reference_map(v, {"map_reference": 1.0}), n)
    np.testing.assert_allclose(M, [[math.cos(th), 0.0], [0.0, 1.0]], atol=1e-15)
    off = _num(lambda v: reference_map(v, {"map_reference": 0.0}), n)
    np.testing.assert_array_equal(off, np.eye(2))
    # any normal: M is the top-left block of the rotation taking ẑ to n̂ (columns of R)
    n = np.array([0.2, -0.3, 1.0]) / np.linalg.norm([0.2, -0.3, 1.0])
    M = _num(lambda v: reference_map(v, {"map_reference": 1.0}), n)
    col = np.array([M[0, 0], M[1, 0], -n[0]])  # R ê_x = (M₀₀, M₁₀, −a)
    assert np.linalg.norm(col) == pytest.approx(1.0, abs=1e-12)
    assert col @ n == pytest.approx(0.0, abs=1e-12)


def test_settings_are_checked() -> None:
    with pytest.raises(ParameterError, match="slope_track_length"):
        SurfaceEstimateSettings(slope_track_length=0.0)
    with pytest.raises(ParameterError, match="max_slope_rate"):
        SurfaceEstimateSettings(max_slope_rate=float("nan"))
    with pytest.raises(ParameterError, match="project_force"):
        SurfaceEstimateSettings(project_force=1)  # type: ignore[arg-type]
