"""In-plane tracking of the pen tip: PD in acceleration with the reference's feed-forward.

Desired in-plane acceleration (surface frame, m/s²)::

    a* = a_ref + Kp sat(p_ref − p) + Kd (v_ref − ṗ),   sat(e) = e · e_max / max(|e|, e_max)

Selection rows: the surface x̂ and ŷ axes on the linear part (S = [x̂ᵀ 0; ŷᵀ 0]). The position
error is saturated at ``max_error`` (m), so a far or jumping target produces a bounded
acceleration demand instead of a torque spike.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.parameters import FloatArray
from kdtransfer.control.tasks.base import TipTask, check_gain

if TYPE_CHECKING:
    from kdtransfer.control.symbols import TickSymbols


class PlanePositionTask(TipTask):
    rows = 2

    def __init__(self, kp: float, kd: float, weight: float = 1.0, max_error: float = 0.02) -> None:
        spec = {"kp": 1, "kd": 1, "max_error": 1, "p_ref": 2, "v_ref": 2, "a_ref": 2}
        super().__init__(weight, spec)
        self.set("kp", check_gain("kp_xy", kp))
        self.set("kd", check_gain("kd_xy", kd))
        self.set("max_error", check_gain("max_error", max_error, 1e-4, 1.0))

    def set_reference(self, p: FloatArray, v: FloatArray, a: FloatArray) -> None:
        """Reference position (m), velocity (m/s), acceleration (m/s²) in the surface plane."""
        val = self.values
        val["p_ref"][:] = p
        val["v_ref"][:] = v
        val["a_ref"][:] = a

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return p["p_ref"] - s.p_s[:2]

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        e = self.error_expression(s, p)
        e_max = p["max_error"]
        e_sat = e * (e_max / ca.fmax(ca.norm_2(e), e_max))
        a_star = p["a_ref"] + p["kp"] * e_sat + p["kd"] * (p["v_ref"] - s.v_s[:2])
        zeros = ca.SX.zeros(2, 3)
        S = ca.horzcat(s.R_s[:, :2].T, zeros)
        return S, a_star
