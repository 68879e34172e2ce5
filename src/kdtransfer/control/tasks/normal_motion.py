"""Motion of the pen tip along the surface normal, by phase.

Desired normal acceleration a_n* (m/s²), with z the tip height above the plane and ż its rate:

* velocity mode:                   a_n* = Kv (ż_ref − ż)
* position mode (approach, lift):   a_n* = Kp (z_ref − z) + Kd (ż_ref − ż)
* damping mode (in contact):        a_n* = Kc (ż_ref − ż) + a_bias

(in contact ż_ref is the rate at which the estimated surface rises under the sliding pen,
g·v_xy, :mod:`..surface_law`; 0 on the told plane)

``a_bias`` (m/s², ≥ 0, away from the surface) is set by the controller when the arm presses
harder than wanted even with zero push (see :class:`LeakyForcePI`).

Selection row: the outward normal n̂ on the linear part. In contact the force task, not this
one, sets the push; the damping row only removes normal velocity. The mode is a parameter of
the compiled kernel (two 0/1 flags), so switching it costs two stores.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.tasks.base import TipTask, check_gain

if TYPE_CHECKING:
    from kdtransfer.control.symbols import TickSymbols

VELOCITY, POSITION, DAMPING = "velocity", "position", "damping"
_FLAGS = {VELOCITY: (0.0, 1.0), POSITION: (1.0, 0.0), DAMPING: (0.0, 0.0)}


class NormalMotionTask(TipTask):
    rows = 1

    def __init__(self, kv: float, kp: float, kd: float, kc: float, weight: float = 1.0) -> None:
        spec = dict.fromkeys(
            ("kv", "kp", "kd", "kc", "position", "velocity", "z_ref", "zdot_ref", "a_bias"), 1
        )
        super().__init__(weight, spec)
        for name, value in (("kv", kv), ("kp", kp), ("kd", kd), ("kc", kc)):
            self.set(name, check_gain(f"{name}_normal", value))
        self._mode = DAMPING

    @property
    def mode(self) -> str:
        """ "velocity", "position" or "damping"."""
        return self._mode

    @mode.setter
    def mode(self, mode: str) -> None:
        pos, vel = _FLAGS[mode]
        self.values["position"][0] = pos
        self.values["velocity"][0] = vel
        self._mode = mode

    def set_targets(self, z_ref: float, zdot_ref: float) -> None:
        """Height target (m above the plane) and its rate (m/s) for position/velocity modes."""
        self.values["z_ref"][0] = z_ref
        self.values["zdot_ref"][0] = zdot_ref

    def set_bias(self, a_bias: float) -> None:
        self.values["a_bias"][0] = a_bias

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return p["z_ref"] - s.p_s[2]

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        z, zd = s.p_s[2], s.v_s[2]
        velocity = p["kv"] * (p["zdot_ref"] - zd)
        position = p["kp"] * (p["z_ref"] - z) + p["kd"] * (p["zdot_ref"] - zd)
        damping = p["a_bias"] + p["kc"] * (p["zdot_ref"] - zd)
        a_star = ca.if_else(
            p["position"] > 0.5, position, ca.if_else(p["velocity"] > 0.5, velocity, damping)
        )
        S = ca.horzcat(s.normal.T, ca.SX.zeros(1, 3))
        return S, a_star
