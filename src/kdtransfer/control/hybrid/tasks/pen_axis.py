"""Keep the tool's pressing axis along the surface normal (2 rows: rotation about it is free).

With a_t the pressing axis (``tool_axis`` of the tip frame, world: "z", the pen, by default;
"x" or "y" for a tool pressed with its side, :meth:`SurfaceFrame.tool_rotation`) and
a* = −n̂ the desired axis (n̂ the told normal, or the estimated one the kernel hands in,
:mod:`..surface_law`), the orientation error is the rotation vector e = a_t × a* (|e| = sin θ).
Desired angular acceleration (rad/s²)::

    ω̇* = Kp sat(e) − Kd ω,   sat(e) = e · e_max / max(|e|, e_max)

The saturation (``max_error`` = e_max, on sin θ) bounds the demand of a pen started far off the
normal: the axis turns at most at ≈ Kp e_max / Kd rad/s (the PD's steady rate), a smooth
re-alignment within the joint-speed limits instead of a burst that the limits must stop.

projected on the tip frame's two other axes (x_t and y_t for the pen): selection rows
[0 x_tᵀ; 0 y_tᵀ] (they change with the pose, so they are part of the tick's expressions).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.contracts.task import TipTask
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.surface import TOOL_AXES

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


MAX_AXIS_ERROR = 0.03  # e_max, sin θ (≈ 1.7°)


class PenAxisTask(TipTask):
    """Gains Kp (1/s²), Kd (1/s), the weight, e_max (sin θ) and the pressing ``tool_axis``
    (structural: a different axis is a different kernel)."""

    rows = 2

    def __init__(
        self,
        kp: float,
        kd: float,
        weight: float = 0.3,
        max_error: float = MAX_AXIS_ERROR,
        tool_axis: str = "z",
    ) -> None:
        if tool_axis not in TOOL_AXES:
            raise ParameterError(f"tool_axis must be one of {TOOL_AXES}, got {tool_axis!r}")
        super().__init__(weight, {"kp": 1, "kd": 1, "max_error": 1})
        self.tool_axis = tool_axis
        k = "xyz".index(tool_axis)
        self._axis, self._others = k, tuple(i for i in range(3) if i != k)
        self.set("kp", check_gain("kp_axis", kp))
        self.set("kd", check_gain("kd_axis", kd))
        self.set("max_error", check_gain("max_error_axis", max_error, 1e-4, 1.0))

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        # the controller's kernel may hand in the estimated surface normal as p["normal"]
        normal = p["normal"] if "normal" in p else s.normal
        return ca.cross(s.R[:, self._axis], -normal)

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        e = self.error_expression(s, p)
        e_max = p["max_error"]
        e_sat = e * (e_max / ca.fmax(ca.norm_2(e), e_max))
        accel = p["kp"] * e_sat - p["kd"] * s.omega
        i, j = self._others
        axes = s.R[:, i : j + 1 : j - i].T  # rows of the two other tip axes (x_tᵀ, y_tᵀ)
        S = ca.horzcat(ca.SX.zeros(2, 3), axes)
        return S, ca.mtimes(axes, accel)
