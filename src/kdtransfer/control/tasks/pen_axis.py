"""Keep the pen perpendicular to the surface (2 rows: rotation about the pen axis is free).

With z_t the pen axis (tip frame z, world) and z* = −n̂ the desired axis, the orientation error
is the rotation vector e = z_t × z* (|e| = sin θ). Desired angular acceleration (rad/s²)::

    ω̇* = Kp e − Kd ω

projected on the tip frame's x and y axes: selection rows [0 x_tᵀ; 0 y_tᵀ] (they change with
the pose, so they are part of the tick's expressions).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.tasks.base import TipTask, check_gain

if TYPE_CHECKING:
    from kdtransfer.control.symbols import TickSymbols


class PenAxisTask(TipTask):
    rows = 2

    def __init__(self, kp: float, kd: float, weight: float = 0.3) -> None:
        super().__init__(weight, {"kp": 1, "kd": 1})
        self.set("kp", check_gain("kp_axis", kp))
        self.set("kd", check_gain("kd_axis", kd))

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return ca.cross(s.R[:, 2], -s.normal)

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        accel = p["kp"] * self.error_expression(s, p) - p["kd"] * s.omega
        axes = s.R[:, :2].T  # rows x_tᵀ, y_tᵀ
        S = ca.horzcat(ca.SX.zeros(2, 3), axes)
        return S, ca.mtimes(axes, accel)
