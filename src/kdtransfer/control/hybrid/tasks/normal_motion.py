"""Motion of the pen tip along the surface normal, by phase.

Desired normal acceleration a_n* (m/s²), with z the tip height above the plane and ż its rate:

* free space (approach, lift):  a_n* = Kp (z_ref − z) + Kd (ż_ref − ż) + a_bias
* in contact:                   a_n* = Kc (ż_ref − ż) + a_bias

Which one applies, z_ref, ż_ref and a_bias are this tick's decisions of the contact laws
(``s.decisions``: "free", "z_ref", "zdot_ref", "a_bias";
:mod:`kdtransfer.control.shared.contact_laws`):
the height target of the approach and lift, and a_bias (m/s², ≥ 0, away from the surface,
``excess_to_accel`` per N of excess force): out of contact a measured force above the cap
(e.g. an untold surface rising under a lifting pen), in contact the arm pressing harder than
wanted even with zero push (the force PI's negative demand). In
contact ż_ref is the rate at which the estimated surface rises under the sliding pen, g·v_xy
(:mod:`kdtransfer.control.shared.surface_law`; 0 on the told plane).

Selection row: the outward normal n̂ on the linear part. In contact the force task, not this
one, sets the push; the damping row only removes normal velocity.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.contracts.task import TipTask

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


class NormalMotionTask(TipTask):
    """Gains Kp, Kd (free space, 1/s², 1/s), Kc (contact damping, 1/s) and the weight."""

    rows = 1

    def __init__(self, kp: float, kd: float, kc: float, weight: float = 1.0) -> None:
        super().__init__(weight, dict.fromkeys(("kp", "kd", "kc"), 1))
        for name, value in (("kp", kp), ("kd", kd), ("kc", kc)):
            self.set(name, check_gain(f"{name}_normal", value))

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return s.decisions["z_ref"] - s.p_s[2]

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        d = s.decisions
        z, zd = s.p_s[2], s.v_s[2]
        position = p["kp"] * (d["z_ref"] - z) + p["kd"] * (d["zdot_ref"] - zd) + d["a_bias"]
        damping = d["a_bias"] + p["kc"] * (d["zdot_ref"] - zd)
        a_star = ca.if_else(d["free"] > 0.5, position, damping)
        S = ca.horzcat(s.normal.T, ca.SX.zeros(1, 3))
        return S, a_star
