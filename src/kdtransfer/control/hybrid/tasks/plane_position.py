"""In-plane tracking of the pen tip: PD in acceleration with the reference's feed-forward.

Desired in-plane acceleration (surface frame, m/s²)::

    a* = sat_a(a_ref) + Kp sat(p_ref − p) + Kd (sat_v(v_ref) − ṗ) + Ki I
    sat(e) = e · e_max / max(|e|, e_max),  sat_v: the same with v_max,  sat_a: with a_max
    I ← clip(I + dt · e · [|e| ≤ e_I], ±a_I / Ki)   (per axis; m·s; e = p_ref − p)

I is the kernel's state (``s.decisions["integral"]``), advanced by :meth:`integral_next`.

The integral (state of the controller's kernel, advanced on valid ticks only) removes a steady
path lag — sliding friction the model gets wrong, an arm heavier than its model. It integrates
only within ``i_band`` = e_I (m) of the path and its contribution is bounded by ``i_limit`` =
a_I (m/s²), so jumps and holds do not wind it up.

Selection rows: the surface x̂ and ŷ axes on the linear part (S = [x̂ᵀ 0; ŷᵀ 0]). With
``axes`` "x" or "y" the other axis o is left to a force task (:class:`~.wrench.WrenchTask`) while
in contact (``s.decisions["contact"]``) and within ``release_band`` b (m) of the path: its row is
multiplied by

    κ_o = 1 − contact · clip(2 − |e_o| / b, 0, 1)

so out of contact (approach, lift) the whole path is tracked, in contact only the chosen axis,
and a force axis that runs away (a push the contact cannot hold: sliding friction caps a
tangential force at μ f_n) is taken back to the path between b and 2b. The integral integrates
the chosen axis only. The position
error is saturated at ``max_error`` (m), so a far or jumping target produces a bounded
acceleration demand instead of a torque spike; the reference's feed-forward is saturated at
``max_speed`` (m/s, the arm's Cartesian speed limit) and ``max_accel`` (m/s²), so a reference
faster than the arm is tracked at the limit (the controller flags it, :mod:`..honesty`). With
Kp e_max / Kd below ``max_speed`` a far target is approached at most at the limit too.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.contracts.task import TipTask
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


_AXES = {"xy": (0, 1), "x": (0,), "y": (1,)}


class PlanePositionTask(TipTask):
    """In-plane PD(+I) tracking along ``axes`` ("xy", "x" or "y"; structural)."""

    rows = 2  # (an untracked axis keeps its row, weighted 0 in contact)

    def __init__(
        self,
        kp: float,
        kd: float,
        weight: float = 1.0,
        max_error: float = 0.02,
        max_speed: float = 0.2,
        max_accel: float = 5.0,
        ki: float = 0.0,
        i_limit: float = 8.0,
        i_band: float = 0.005,
        axes: str = "xy",
        release_band: float = 0.02,
    ) -> None:
        if axes not in _AXES:
            raise ParameterError(
                f"PlanePositionTask.axes must be one of {tuple(_AXES)}, got {axes!r}"
            )
        self.axes = axes
        spec = {
            "kp": 1,
            "kd": 1,
            "ki": 1,
            "i_limit": 1,
            "i_band": 1,
            "max_error": 1,
            "max_speed": 1,
            "max_accel": 1,
            "p_ref": 2,
            "v_ref": 2,
            "a_ref": 2,
        }
        if axes != "xy":
            spec["release_band"] = 1  # (only a force-axis task has it: the default is unchanged)
        super().__init__(weight, spec)
        if axes != "xy":
            self.set("release_band", check_gain("release_band", release_band, 1e-4, 1.0))
        self.set("kp", check_gain("kp_xy", kp))
        self.set("kd", check_gain("kd_xy", kd))
        self.set("ki", check_gain("ki_xy", ki))
        self.set("i_limit", check_gain("i_limit_xy", i_limit, 0.0, 100.0))
        self.set("i_band", check_gain("i_band_xy", i_band, 0.0, 1.0))
        self.set("max_error", check_gain("max_error", max_error, 1e-4, 1.0))
        self.set("max_speed", check_gain("max_speed", max_speed, 1e-3, 10.0))
        self.set("max_accel", check_gain("max_accel", max_accel, 1e-3, 1e3))

    def set_reference(self, p: FloatArray, v: FloatArray, a: FloatArray) -> None:
        """Reference position (m), velocity (m/s), acceleration (m/s²) in the surface plane."""
        val = self.values
        val["p_ref"][:] = p
        val["v_ref"][:] = v
        val["a_ref"][:] = a

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return p["p_ref"] - s.p_s[:2]

    def keep(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        """(2,) 1 on a tracked axis; κ_o (module docstring) on the other."""
        e = self.error_expression(s, p)
        out: list[ca.SX | float] = []
        for k in (0, 1):
            if k in _AXES[self.axes]:
                out.append(1.0)
                continue
            released = ca.fmin(ca.fmax(2.0 - ca.fabs(e[k]) / p["release_band"], 0.0), 1.0)
            out.append(1.0 - s.decisions["contact"] * released)
        return ca.SX(ca.vertcat(*out))

    def tracked(self, e: ca.SX, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        """``e`` (2,) along the axes tracked this tick (see :meth:`keep`)."""
        return e if self.axes == "xy" else e * self.keep(s, p)

    def saturated_error(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        e = self.tracked(self.error_expression(s, p), s, p)
        e_max = p["max_error"]
        return e * (e_max / ca.fmax(ca.norm_2(e), e_max))

    def integral_next(self, s: TickSymbols, p: Mapping[str, ca.SX], dt: ca.SX) -> ca.SX:
        """The integral after this tick (m·s), clipped so that |Ki I| ≤ i_limit per axis."""
        bound = p["i_limit"] / ca.fmax(p["ki"], 1e-300)
        e = self.error_expression(s, p)
        # integrate only near the path: a large error (a jump, the end of a hold) is the PD's
        # job, and integrating it would wind the integral up and overshoot afterwards
        if self.axes != "xy":  # only the chosen axis integrates
            e = e * ca.DM([1.0 if k in _AXES[self.axes] else 0.0 for k in (0, 1)])
        near = ca.norm_2(e) <= p["i_band"]
        i1 = s.decisions["integral"] + dt * ca.if_else(near, e, ca.DM.zeros(2))
        return ca.fmin(ca.fmax(i1, -bound), bound)

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        e_sat = self.saturated_error(s, p)
        v_ref, a_ref, v_max, a_max = p["v_ref"], p["a_ref"], p["max_speed"], p["max_accel"]
        v_sat = v_ref * (v_max / ca.fmax(ca.norm_2(v_ref), v_max))
        a_sat = a_ref * (a_max / ca.fmax(ca.norm_2(a_ref), a_max))
        a_star = (
            a_sat
            + p["kp"] * e_sat
            + p["kd"] * (v_sat - s.v_s[:2])
            + p["ki"] * s.decisions["integral"]
        )
        zeros = ca.SX.zeros(2, 3)
        S = ca.horzcat(s.R_s[:, :2].T, zeros)
        if self.axes == "xy":
            return S, a_star
        keep = self.keep(s, p)
        return S * ca.repmat(keep, 1, 6), a_star * keep
