"""Posture regularisation: joint-space PD towards a reference posture, with a small weight.

Desired joint acceleration q̈* = Kp (q_ref − q) − Kd q̇ (rad/s²), cost w ‖q̈ − q̈*‖². With a weight
far below the Cartesian tasks' it acts in their null space (the arm's redundancy about the pen
axis) and keeps the QP strictly convex in q̈.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.contracts.task import JointTask

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


class PostureTask(JointTask):
    """A = I (nv × nv), b = q̈*; ``q_ref`` (rad) is the reference posture."""

    identity = True

    def __init__(self, nv: int, kp: float, kd: float, weight: float = 1e-3) -> None:
        super().__init__(weight, {"kp": 1, "kd": 1, "q_ref": nv})
        self.nv = self.rows = nv
        self.set("kp", check_gain("kp_posture", kp))
        self.set("kd", check_gain("kd_posture", kd))

    @property
    def q_ref(self):
        return self.values["q_ref"]

    def desired_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        """q̈* = Kp (q_ref − q) − Kd q̇, rad/s²."""
        return p["kp"] * (p["q_ref"] - s.q) - p["kd"] * s.v

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return p["q_ref"] - s.q

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return ca.SX.eye(self.nv), self.desired_expression(s, p)
