"""The approach law and the pre-contact gate of the free-space height target
(:func:`kdtransfer.control.shared.contact_laws.height_target`), evaluated from its expressions."""

from __future__ import annotations

import casadi as ca
import pytest

from kdtransfer.control.hybrid import defaults as H
from kdtransfer.control.shared.contact_laws import APPROACH, LIFT, MOTION_SETTINGS, height_target

DT = 1e-3
M = {
    "v_approach": H.APPROACH_SPEED_M_S,
    "v_lift": H.LIFT_SPEED_M_S,
    "max_lead": H.MAX_HEIGHT_LEAD_M,
    "v_far": H.APPROACH_FAR_SPEED_M_S,
    "h_slow": H.APPROACH_SLOW_HEIGHT_M,
    "h_far": H.APPROACH_FAR_HEIGHT_M,
    "h_pre": H.PRE_CONTACT_HEIGHT_M,
}


def target(phase: float, height: float, z0: float, ready: bool) -> tuple[float, float]:
    syms = {k: ca.SX.sym(k) for k in MOTION_SETTINGS}
    ph, h, zt, free, lift, rd = (ca.SX.sym(n) for n in ("ph", "h", "zt", "free", "lift", "rd"))
    _, z_ref, zdot = height_target(ph, h, zt, free, lift, syms, ca.SX(DT), rd)
    fn = ca.Function("t", [ph, h, zt, free, lift, rd, *syms.values()], [z_ref, zdot])
    vals = [M.get(k, 0.0) for k in MOTION_SETTINGS]
    z, zd = fn(phase, height, z0, 1.0, 0.05, 1.0 if ready else 0.0, *vals)
    return float(z), float(zd)


def test_the_gains_order_the_zones():
    assert M["h_slow"] < M["h_pre"] < M["h_far"] and M["v_approach"] < M["v_far"]
    assert M["h_slow"] > 0.01  # contact within the 1 cm untold offset happens at v_touch


@pytest.mark.parametrize("h", [-0.005, 0.0, 0.01, M["h_slow"]])
def test_near_the_surface_the_approach_is_at_the_touch_speed(h):
    z, zd = target(APPROACH, h, h, ready=True)
    assert zd == pytest.approx(-M["v_approach"])
    assert z == pytest.approx(h - M["v_approach"] * DT)


def test_far_above_the_approach_is_fast_and_in_between_it_blends_linearly():
    z, zd = target(APPROACH, 0.08, 0.08, ready=True)
    assert zd == pytest.approx(-M["v_far"]) and z == pytest.approx(0.08 - M["v_far"] * DT)
    mid = 0.5 * (M["h_slow"] + M["h_far"])
    _, zd_mid = target(APPROACH, mid, mid, ready=True)
    assert zd_mid == pytest.approx(-0.5 * (M["v_approach"] + M["v_far"]))


def test_the_target_never_leads_the_tip_by_more_than_the_lead():
    h = 0.01
    z, _ = target(APPROACH, h, h - 0.05, ready=True)  # a target left far below
    assert z == pytest.approx(h - M["max_lead"])


def test_a_pen_that_is_not_ready_rises_to_the_pre_contact_height_then_holds():
    z, zd = target(APPROACH, 0.01, 0.01, ready=False)
    assert zd == pytest.approx(M["v_lift"]) and z == pytest.approx(0.01 + M["v_lift"] * DT)
    z, zd = target(APPROACH, M["h_pre"] - 1e-6, M["h_pre"] - 1e-6, ready=False)
    assert z == pytest.approx(M["h_pre"]) and zd > 0.0  # capped at h_pre
    z, zd = target(APPROACH, 0.06, 0.06, ready=False)
    assert z == pytest.approx(0.06) and zd == 0.0  # above h_pre: holds, does not descend


def test_lift_is_unchanged_by_the_gate():
    z_ready, _ = target(LIFT, 0.01, 0.01, ready=True)
    z_not, _ = target(LIFT, 0.01, 0.01, ready=False)
    assert z_ready == z_not == pytest.approx(0.01 + M["v_lift"] * DT)
