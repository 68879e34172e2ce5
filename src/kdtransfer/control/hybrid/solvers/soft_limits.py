"""The relaxed problem: the controller's QP with the joint limits as *soft* bounds.

When the hard QP (:mod:`.base`) has no solution — a joint heads for its position or speed limit
faster than the torque and torque-rate box can stop it, so the joint-acceleration bounds and
the dynamics cannot all hold — the controller solves this one instead. The joint acceleration
is split as q̈ = z + e, z inside the joint bounds and e (rad/s²) the violation; with
y = [z, τ, f_n, e]::

    minimise    ½ xᵀ H x + gᵀ x + ½ w ‖e‖²        with x = [z + e, τ, f_n]
    subject to  M (z + e) − τ − J_cᵀ f_n = b          (dynamics, exact)
                q̈⁻ ≤ z ≤ q̈⁺                           (joint limits: the part that can hold)
                τ⁻ ≤ τ ≤ τ⁺,  f⁻ ≤ f_n ≤ f⁺           (torque/rate box and force box, hard)

The torque and force boxes stay hard, so the problem is always feasible (any τ in the box gives
a q̈ through the dynamics, and e absorbs the distance to the joint bounds). The violation weight
w = ``VIOLATION_WEIGHT`` sits orders of magnitude above every task weight (O(1) on task
accelerations of O(1–100) m/s² or rad/s²), so the solution first spends the torque box on
meeting the joint bounds — the violation left is, to within the tasks' pull divided by w, the
least the torque box allows — and only then on the tasks; no task can push a joint further past
its bound. The force task (weight 1e-3) yields before the motion tasks (weight ≥ 0.3).

All constraints are bounds and equalities, so the relaxed problem runs on a persistent,
hot-started :class:`~.daqp_backend.DaqpBackend` (an active-set method: exact, and it cannot
stall at an iteration limit on these well-posed 19-variable problems as a first-order method
with this weight spread can).
"""

from __future__ import annotations

import math
import time

import numpy as np

from kdtransfer.control.hybrid.solvers.base import QPSolution
from kdtransfer.control.hybrid.solvers.daqp_backend import DaqpBackend
from kdtransfer.interface.arrays import FloatArray

VIOLATION_WEIGHT = 1e4  # w, (rad/s²)⁻²: 4 orders above the tip tasks (w J² ≈ 0.3)
SLACK_ACTIVE_TOL = 1e-4  # rad/s²: a violation above this means a joint bound was not met
FREE = 1e9  # stands for an infinite bound on the violation (rad/s²)


class SoftJointLimitQP:
    """The relaxed problem above for an arm with ``nv`` joints (module docstring).

    ``solve`` takes the hard QP's arrays (H, g, A, b, lb, ub with x = [q̈, τ, f_n]) and returns a
    :class:`QPSolution` whose ``x`` holds [q̈, τ, f_n]; :attr:`max_slack` is the largest
    joint-bound violation |e| the solution needed, rad/s².
    """

    name = "daqp-soft-joint-limits"

    def __init__(self, nv: int, weight: float = VIOLATION_WEIGHT) -> None:
        self.nv = nv
        self.n = n = 2 * nv + 1
        self.ny = ny = n + nv
        self.weight = float(weight)
        self.H = np.zeros((ny, ny))
        self.g = np.zeros(ny)
        self.A = np.zeros((nv, ny))
        self.lb = np.full(ny, -FREE)
        self.ub = np.full(ny, FREE)
        self._w_eye = np.eye(nv) * self.weight
        self._backend = DaqpBackend(ny, nv)
        self.max_slack = 0.0
        self._x = np.zeros(n)
        self._solution = QPSolution(self._x, False, 0, 0.0, "not solved")

    def reset(self) -> None:
        """Forget the hot start."""
        self._backend.reset()

    def solve(
        self,
        H: FloatArray,
        g: FloatArray,
        A: FloatArray,
        b: FloatArray,
        lb: FloatArray,
        ub: FloatArray,
    ) -> QPSolution:
        """Solve the relaxed problem for the hard QP's data; never raises."""
        t0 = time.perf_counter()
        n, nv, Hy = self.n, self.nv, self.H
        Hy[:n, :n] = H
        Hy[n:, n:] = H[:nv, :nv]
        Hy[n:, n:] += self._w_eye
        Hy[:n, n:] = H[:, :nv]
        Hy[n:, :n] = H[:nv, :]
        self.g[:n] = g
        self.g[n:] = g[:nv]
        self.A[:, :n] = A
        self.A[:, n:] = A[:, :nv]
        self.lb[:n] = lb
        self.ub[:n] = ub
        res = self._backend.solve(Hy, self.g, self.A, b, self.lb, self.ub)
        sol = self._solution
        sol.success = res.success
        sol.iterations = res.iterations
        if res.success:
            y = res.x
            np.add(y[:nv], y[n:], out=self._x[:nv])
            self._x[nv:] = y[nv:n]
            self.max_slack = float(np.max(np.abs(y[n:])))
            sol.status = "relaxed: soft joint limits"
        else:
            self.max_slack = math.inf
            sol.status = f"relaxed: {res.status}"
        sol.solve_us = (time.perf_counter() - t0) * 1e6
        return sol

    @property
    def slack_active(self) -> bool:
        """The last solution needed a joint-bound violation above ``SLACK_ACTIVE_TOL``."""
        return self.max_slack > SLACK_ACTIVE_TOL
