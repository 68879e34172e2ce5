"""The compiled surface-slope laws for Python callers (control/shared/surface_law_function.py):
the same numbers as the surface_law expressions they wrap, the kernel's pressing gate, the
force projection, the predicted rise, the tilt rotation and reset."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from kdtransfer.control.shared.contact_law_function import ContactLaws
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.surface_law import (
    SURFACE_SETTINGS,
    SurfaceEstimateSettings,
    acted_slope,
    reference_map,
    slope_step,
    unit_normal,
)
from kdtransfer.control.shared.surface_law_function import SurfaceLaws, tilt_rotation

DT = 0.01
FLOOR = 0.5


def _direct_function() -> ca.Function:
    g, v, f = ca.SX.sym("g", 2), ca.SX.sym("v", 3), ca.SX.sym("f", 3)
    has_tan, pressing = ca.SX.sym("has_tan"), ca.SX.sym("pressing")
    sv = ca.SX.sym("s", len(SURFACE_SETTINGS))
    s = {k: sv[i] for i, k in enumerate(SURFACE_SETTINGS)}
    n = unit_normal(acted_slope(g, s))
    g_next = slope_step(g, 1.0, v, f, pressing, has_tan, s, DT)[:2]
    outs = [g_next, acted_slope(g_next, s), n, ca.dot(n, f)]
    return ca.Function("direct", [g, v, f, has_tan, pressing, sv], outs)


DIRECT = _direct_function()


def direct(settings: SurfaceEstimateSettings, g, v, f, has_tan, pressing):
    """g_next, g_act, n̂ and f·n̂ from the surface_law expressions, evaluated by CasADi's
    interpreter."""
    vals = settings.values()
    sv = np.array([vals[k] for k in SURFACE_SETTINGS])
    out = DIRECT(g, v, f, float(has_tan), float(pressing), sv)
    g_next, g_act, n, fn = (np.asarray(x, dtype=float).ravel() for x in out)
    return g_next, g_act, n, float(fn[0])


def laws(settings: SurfaceEstimateSettings | None = None) -> SurfaceLaws:
    return SurfaceLaws(settings or SurfaceEstimateSettings(), DT, FLOOR)


@pytest.mark.parametrize("seed", range(4))
def test_compiled_laws_equal_the_surface_law_expressions(seed):
    rng = np.random.default_rng(seed)
    st = SurfaceEstimateSettings(use_force_direction=True, slope_track_length=0.02)
    sl = laws(st)
    for _ in range(20):
        g = rng.uniform(-0.3, 0.3, 2)
        sl._g[:2], sl._g[2] = g, 1.0
        v = np.array([*rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.02, 0.02)])
        f = np.array([*rng.uniform(-2, 2, 2), rng.uniform(1, 10)])
        f_n = sl.measure(v, f, True)
        sl.step(True, 8.0, 8.0)  # pressing: contact, steady, f_n above the floor
        g_next, g_act, _n, f_dot_n = direct(st, g, v, f, True, f_n > FLOOR)
        np.testing.assert_allclose(sl.g, g_next, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(sl.g_act, g_act, rtol=1e-12, atol=1e-15)
        assert f_n == pytest.approx(f_dot_n, rel=1e-12)


def test_measure_projects_the_force_and_predicts_the_rise():
    sl = laws()
    g = np.array([0.2, -0.1])
    sl._g[:2] = g
    g_act = g * (g @ g) / (g @ g + 0.02**2)
    n = np.array([-g_act[0], -g_act[1], 1.0]) / math.sqrt(1 + g_act @ g_act)
    v, f = np.array([0.05, 0.02, 0.0]), np.array([1.0, -0.5, 8.0])
    assert sl.measure(v, f, True) == pytest.approx(float(f @ n), rel=1e-12)
    assert sl.advance == pytest.approx(float(g_act @ v[:2]) * DT, rel=1e-12)
    assert sl.measure(v, f, False) == 8.0  # no tangential reading: the told normal's channel
    no_proj = laws(SurfaceEstimateSettings(project_force=False))
    no_proj._g[:2] = g
    assert no_proj.measure(v, f, True) == 8.0  # the told normal's component


def slide(sl: SurfaceLaws, slope: float, n: int = 300, **step) -> None:
    """Slide along +x at 5 cm/s on z = slope·x, pressing at 8 N."""
    args = {"contact": True, "f_ref_prev": 8.0, "f_ref": 8.0, **step}
    for _ in range(n):
        v = np.array([0.05, 0.0, 0.05 * slope])
        f = np.array([0.0, 0.0, 8.0 + (0.0 if "f" not in step else step["f"])])
        sl.measure(v, f, True)
        sl.step(args["contact"], args["f_ref_prev"], args["f_ref"])


def test_sliding_on_a_slope_converges_and_reset_clears_it():
    sl = laws()
    slide(sl, math.tan(math.radians(10)))
    gx, gy = sl.g
    assert gx == pytest.approx(math.tan(math.radians(10)), rel=1e-3)
    assert gy == 0.0
    n = sl.normal
    assert n @ n == pytest.approx(1.0)
    assert n[0] < -0.17  # the normal leans back against the rise
    sl.reset()
    assert sl.g == (0.0, 0.0)
    np.testing.assert_array_equal(sl.normal, [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(sl.rotation, np.eye(3))


@pytest.mark.parametrize(
    "gate",
    [
        {"contact": False},  # not in a contact phase
        {"f_ref_prev": 7.0},  # a changing force reference (100 N/s > steady_force_rate)
    ],
)
def test_the_estimate_is_held_unless_pressing_steadily(gate):
    sl = laws()
    slide(sl, 0.2, **gate)
    assert sl.g == (0.0, 0.0)


def test_the_estimate_is_held_below_the_contact_floor():
    sl = laws()
    for _ in range(100):
        sl.measure(np.array([0.05, 0.0, 0.01]), np.array([0.0, 0.0, 0.9 * FLOOR]), True)
        sl.step(True, 8.0, 8.0)
    assert sl.g == (0.0, 0.0)


def test_disabled_estimate_stays_on_the_told_surface():
    sl = laws(SurfaceEstimateSettings(enabled=False))
    slide(sl, 0.2)
    assert sl.g == (0.0, 0.0)
    np.testing.assert_array_equal(sl.normal, [0.0, 0.0, 1.0])


@pytest.mark.parametrize("g", [(0.0, 0.0), (0.27, 0.0), (-0.1, 0.3)])
def test_tilt_rotation_takes_z_to_the_normal_and_holds_the_reference_map(g):
    gs = ca.SX.sym("g", 2)
    ns = unit_normal(gs)
    m = reference_map(ns, {"map_reference": ca.SX(1.0)})
    r, n, on = (
        np.asarray(x, dtype=float) for x in ca.Function("r", [gs], [tilt_rotation(ns), ns, m])(g)
    )
    n = n.ravel()
    np.testing.assert_allclose(r @ [0.0, 0.0, 1.0], n, atol=1e-15)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0)
    np.testing.assert_allclose(r[:2, :2], on, atol=1e-15)


@pytest.mark.parametrize("advance", [0.0, -1e-3])
def test_contact_loss_is_decided_against_the_predicted_surface(advance):
    """The tip goes down 1 mm per tick (a surface falling away under the sliding pen) while
    pressing: lost beyond max_sink (5 mm) unless the contact height moves with the predicted
    rise."""
    cl = ContactLaws(PhaseSettings(debounce=1), DT)
    for _ in range(5):
        cl.update(8.0, 8.0, 0.0)
    assert cl.in_contact
    for k in range(1, 21):
        cl.update(8.0, 8.0, -1e-3 * k, advance=advance)
    assert cl.lost is (advance == 0.0)
    if advance:
        assert cl.contact_height == pytest.approx(-0.02, abs=1e-9)
