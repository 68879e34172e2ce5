"""Explicit force and torque control along chosen surface-frame axes (a wrist F/T is needed).

The task acts on the tip's spatial acceleration along the chosen ``axes`` of the surface frame:
linear "x", "y", "n" (x̂, ŷ, n̂) and angular "rx", "ry", "rn" (about them). With w the measured
wrench the environment exerts on the tool at the tip (force N, torque N·m, in the surface
frame, ``s.decisions["wrench"]``; :class:`~kdtransfer.interface.messages.RobotState` ``wrench``,
or ``tangential`` and ``force`` when only those are measured), w* the wanted one (the
``wrench_ref`` parameter, same convention: pressing into a table with 8 N is w*_n = +8, pushing
the tool along +x̂ against a wall is w*_x < 0) and ν the tip twist in the surface frame, the
desired acceleration along a chosen axis i is

    a*_i = sat(k_i (w_i − w*_i), ā_i) − K_d ν_i          (m/s² or rad/s²)

with k_i = ``k_force`` (m/s² per N) on force axes and ``k_torque`` (rad/s² per N·m) on torque
axes, ā_i = ``max_accel`` or ``max_angular_accel`` (the saturation bounds the demand; in free
space the tool moves towards the wanted contact at ā/K_d at most) and damping K_d (1/s).
Against a contact of stiffness k_e along the axis (w = −k_e δ, δ the tool's travel into it)
the loop is δ̈ + K_d δ̇ + k k_e δ = −k w*: stable for any k, K_d > 0, at rest where w = w*
(Raibert and Craig's hybrid position/force selection; explicit force control resolved in
acceleration, Siciliano and Villani, *Robot Force Control*, 1999, ch. 5).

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
        k_force: k on force axes, m/s² per N.
        k_torque: k on torque axes, rad/s² per N·m.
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
        k_force: float = 0.5,
        k_torque: float = 5.0,
        kd: float = 20.0,
        weight: float = 1.0,
        max_accel: float = 2.0,
        max_angular_accel: float = 5.0,
        wrench_ref: Sequence[float] = (0.0,) * 6,
    ) -> None:
        axes = tuple(axes)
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
        measured = s.decisions["wrench_measured"]
        rows, accel = [], []
        for i in idx:
            angular = i >= 3
            k = p["k_torque"] if angular else p["k_force"]
            a_max = p["max_angular_accel"] if angular else p["max_accel"]
            push = k * (s.decisions["wrench"][i] - p["wrench_ref"][i])
            push = ca.fmin(ca.fmax(push, -a_max), a_max)
            a_i = ca.if_else(measured[i] > 0.5, push, 0.0) - p["kd"] * twist_s[i]
            e_i = R_s[:, i % 3].T
            zeros = ca.SX.zeros(1, 3)
            rows.append(ca.horzcat(zeros, e_i) if angular else ca.horzcat(e_i, zeros))
            accel.append(a_i)
        return ca.vertcat(*rows), ca.vertcat(*accel)
