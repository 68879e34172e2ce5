"""Posture regularisation: joint-space PD towards a reference posture, with a small weight.

Desired joint acceleration q̈* = Kp (q_ref − q) − Kd q̇ (rad/s²), cost w ‖q̈ − q̈*‖². With a weight
far below the Cartesian tasks' it acts in their null space (the arm's redundancy about the pen
axis) and keeps the QP strictly convex in q̈.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.tasks.base import Parametrised, check_gain

if TYPE_CHECKING:
    from kdtransfer.control.symbols import TickSymbols


class PostureTask(Parametrised):
    def __init__(self, nv: int, kp: float, kd: float, weight: float = 1e-3) -> None:
        super().__init__({"weight": 1, "kp": 1, "kd": 1, "q_ref": nv})
        self.nv = nv
        self.set("weight", check_gain("PostureTask.weight", weight))
        self.set("kp", check_gain("kp_posture", kp))
        self.set("kd", check_gain("kd_posture", kd))

    @property
    def weight(self) -> float:
        return float(self.values["weight"][0])

    @property
    def q_ref(self):
        return self.values["q_ref"]

    def desired_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return p["kp"] * (p["q_ref"] - s.q) - p["kd"] * s.v
