"""The measured wrench on the tool as the wrench task sees it (tick decisions).

From the kernel's inputs (:mod:`.graph`): ``RobotState.wrench`` (world frame at the tip, the
environment on the tool; force N, torque N·m) rotated into the surface frame,

    w = [R_sᵀ f ; R_sᵀ τ]          (has_wrench = 1)
    w = [f_t,x, f_t,y, f_n, 0, 0, 0]  otherwise (the tangential and normal forces, f_t = 0
                                      without a tangential reading)

and which of its six components are measured this tick (the force components with a wrench
or a tangential reading, the normal always, the torques only with a wrench).
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca

from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


def measured_wrench(s: TickSymbols, inputs: Mapping[str, ca.SX], f_vec: ca.SX) -> dict:
    """The decisions "wrench" (6,: the measured wrench on the tool in the surface frame, N and
    N·m: ``RobotState.wrench`` rotated, or [tangential, force, 0, 0, 0] without one) and
    "wrench_measured" (6,: 1 for each component measured this tick)."""
    has_w = inputs["has_wrench"] > 0.5
    w = inputs["wrench"]
    R_t = s.R_s.T
    sensed = ca.vertcat(ca.mtimes(R_t, w[:3]), ca.mtimes(R_t, w[3:]))
    wrench = ca.if_else(has_w, sensed, ca.vertcat(f_vec, ca.SX.zeros(3)))
    tangential = ca.logic_or(has_w, inputs["has_tangential"] > 0.5)
    measured = ca.vertcat(tangential, tangential, 1.0, has_w, has_w, has_w)
    return {"wrench": wrench, "wrench_measured": measured}
