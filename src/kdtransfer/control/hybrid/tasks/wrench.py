"""Explicit force and torque control along chosen surface-frame axes (a wrist F/T is needed).

The task acts on the tip's spatial acceleration along the chosen ``axes`` of the surface frame:
linear "x", "y", "n" (x̂, ŷ, n̂) and angular "rx", "ry", "rn" (about them). With w the measured
wrench the environment exerts on the tool at the tip (force N, torque N·m, in the surface
frame, ``s.decisions["wrench"]``; :class:`~kdtransfer.interface.messages.RobotState` ``wrench``,
or ``tangential`` and ``force`` when only those are measured), w* the wanted one (the
``wrench_ref`` parameter, same convention: pressing into a table with 8 N is w*_n = +8, pushing
the tool along +x̂ against a wall is w*_x < 0) and ν the tip twist in the surface frame, the
desired acceleration along a chosen axis i is

    a*_i = sat( (−w*_i + k (w_i − w*_i)) / λ_i , ā_i ) − K_d ν_i        (m/s² or rad/s²)
    λ_i = 1 / (ê_iᵀ J_i M⁻¹ J_iᵀ ê_i)

with λ_i the tip's effective mass (kg) or inertia (kg·m²) along the axis (J_i the linear or
angular rows of the tip Jacobian, M the joint-space inertia), k the dimensionless force-error
gain (``k_force`` on force axes, ``k_torque`` on torque axes), ā_i = ``max_accel`` or
``max_angular_accel`` (the saturation bounds the demand; in free space the tool moves towards
the wanted contact at ā/K_d at most) and damping K_d (1/s). The first term is the feed-forward:
the acceleration whose reaction on a resisting environment is the wanted wrench. Resting against
an environment (the real acceleration a = a* + w/λ = 0), the error obeys
(1 + k)(w − w*) = λ K_d ν: the wrench is held exactly at rest and within λ K_d ν/(1 + k) while
creeping (Raibert and Craig's hybrid position/force selection; explicit force control resolved
in acceleration with an inertia-scaled force feed-forward, Siciliano and Villani, *Robot Force
Control*, 1999, ch. 5). The QP does not model the contact along these axes: the measured
wrench closes the loop.

In free space (w = 0) the saturated push moves the tool towards the wanted contact at up to
ā/K_d (0.2 m/s with the defaults, the Cartesian speed limit): faster than the hybrid
controller's own approach (its touch-down law lands at about 10 mm/s), so a contact met this way
can overshoot the force cap on impact. Use ``in_contact_only``, or a lower ā, where that matters.

With ``in_contact_only`` (structural; what
:class:`~kdtransfer.control.hybrid.selection.AxisSelection` uses for the in-plane force axes,
which only a pressed contact makes meaningful) the rows act
only while the contact laws are in contact (``s.decisions["contact"]``) and are 0 otherwise.

An axis whose wrench component is not measured this tick (no ``wrench`` in the state: the
torques, and the tangential forces without ``tangential``) is only damped, a*_i = −K_d ν_i:
without a measurement the task holds the axis still instead of driving it open-loop.

Selection rows: for a linear axis [ê_iᵀ 0], for an angular one [0 ê_iᵀ], ê_i the surface axis
in the world frame. Combine it with :class:`~.plane_position.PlanePositionTask` (``axes``
without the force-controlled ones) to select force or motion per axis (see
:class:`~kdtransfer.control.hybrid.selection.AxisSelection`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.contracts.task import TipTask
from kdtransfer.exceptions import ParameterError

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols

WRENCH_AXES = ("x", "y", "n", "rx", "ry", "rn")  # surface-frame axes, in wrench order


class WrenchTask(TipTask):
    """Force/torque tracking along ``axes`` (a subset of :data:`WRENCH_AXES`, structural).

    Args:
        axes: the surface-frame axes under force/torque control, e.g. ``("x",)``.
        k_force: k on force axes (dimensionless force-error gain).
        k_torque: k on torque axes (dimensionless).
        kd: damping K_d, 1/s.
        weight: the task weight.
        max_accel: ā on force axes, m/s².
        max_angular_accel: ā on torque axes, rad/s².
        wrench_ref: w* (6,), force N then torque N·m, surface frame (a run-time parameter:
            ``task.set("wrench_ref", w)``).
    """

    def __init__(
        self,
        axes: Sequence[str],
        k_force: float = 1.0,
        k_torque: float = 1.0,
        kd: float = 50.0,
        weight: float = 1.0,
        max_accel: float = 10.0,
        max_angular_accel: float = 20.0,
        wrench_ref: Sequence[float] = (0.0,) * 6,
        in_contact_only: bool = False,
    ) -> None:
        axes = tuple(axes)
        self.in_contact_only = bool(in_contact_only)
        if not axes or len(set(axes)) != len(axes) or any(a not in WRENCH_AXES for a in axes):
            raise ParameterError(
                f"WrenchTask.axes must be distinct names from {WRENCH_AXES}, got {axes!r}"
            )
        spec = {k: 1 for k in ("k_force", "k_torque", "kd", "max_accel", "max_angular_accel")}
        super().__init__(weight, {**spec, "wrench_ref": 6})
        self.axes = tuple(sorted(axes, key=WRENCH_AXES.index))
        self.rows = len(self.axes)
        self.set("k_force", check_gain("k_force", k_force, 0.0, 1e3))
        self.set("k_torque", check_gain("k_torque", k_torque, 0.0, 1e3))
        self.set("kd", check_gain("kd_wrench", kd, 0.0, 1e4))
        self.set("max_accel", check_gain("max_accel_wrench", max_accel, 1e-3, 1e3))
        self.set("max_angular_accel", check_gain("max_angular_accel", max_angular_accel, 1e-3, 1e3))
        self.set_reference(wrench_ref)

    def set_reference(self, wrench: Sequence[float]) -> None:
        """w* (6,): force (N) then torque (N·m), surface frame, environment on the tool."""
        w = np.asarray(wrench, dtype=float)
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ParameterError(f"wrench_ref must be 6 finite numbers (N, N·m), got {wrench!r}")
        self.values["wrench_ref"][:] = w

    def _indices(self) -> list[int]:
        return [WRENCH_AXES.index(a) for a in self.axes]

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        """w* − w along the chosen axes (N, N·m)."""
        idx = self._indices()
        return p["wrench_ref"][idx] - s.decisions["wrench"][idx]

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        idx = self._indices()
        R_s = s.R_s
        twist_s = ca.vertcat(s.v_s, ca.mtimes(R_s.T, s.omega))  # surface-frame tip twist
        measured = s.decisions["wrench"], s.decisions["wrench_measured"]
        zeros = ca.SX.zeros(1, 3)
        rows = [
            ca.horzcat(zeros, R_s[:, i % 3].T) if i >= 3 else ca.horzcat(R_s[:, i].T, zeros)
            for i in idx
        ]
        J_rows = ca.mtimes(ca.vertcat(*rows), s.J)  # (r, nv)
        # 1/λ_i = (J_rows M⁻¹ J_rowsᵀ)_ii, one factorisation of M for all rows
        inv_mass = ca.diag(ca.mtimes(J_rows, ca.solve(s.M, J_rows.T)))
        accel = []
        for r, i in enumerate(idx):
            angular = i >= 3
            k = p["k_torque"] if angular else p["k_force"]
            a_max = p["max_angular_accel"] if angular else p["max_accel"]
            w_i, w_ref = measured[0][i], p["wrench_ref"][i]
            push = (-w_ref + k * (w_i - w_ref)) * inv_mass[r]
            push = ca.fmin(ca.fmax(push, -a_max), a_max)
            accel.append(ca.if_else(measured[1][i] > 0.5, push, 0.0) - p["kd"] * twist_s[i])
        S, a_star = ca.vertcat(*rows), ca.vertcat(*accel)
        if self.in_contact_only:
            on = s.decisions["contact"]
            return S * on, a_star * on
        return S, a_star
