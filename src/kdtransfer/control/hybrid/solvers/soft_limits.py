"""The relaxed problem: the controller's QP with the joint limits as *soft* bounds, the joint
speed band kept hard while the torque box can hold it.

When the hard QP (:mod:`.base`) has no solution — a joint heads for its position or speed limit
faster than the torque and torque-rate box can stop it, or a limit of the user's asks for what
the task set cannot do, so the joint-acceleration bounds and the dynamics cannot all hold — the
controller solves this one instead. The joint acceleration is split as q̈ = z + e, z inside the
intersected q̈ bounds [q̈⁻, q̈⁺] of every limit and e (rad/s²) their violation; with
y = [z, τ, f_n, e]::

    minimise    ½ xᵀ H x + gᵀ x + ½ w ‖e‖²        with x = [z + e, τ, f_n]
    subject to  M (z + e) − τ − J_cᵀ f_n = b          (dynamics, exact)
                q̈⁻ ≤ z ≤ q̈⁺                           (joint limits: the part that can hold)
                q̈⁻_v − q̈⁻ ≤ e ≤ q̈⁺_v − q̈⁺              (the speed band, hard)
                τ⁻ ≤ τ ≤ τ⁺,  f⁻ ≤ f_n ≤ f⁺           (torque/rate box and force box, hard)

with [q̈⁻_v, q̈⁺_v] the built-in joint limit's rate-aware speed band
(:func:`kdtransfer.control.hybrid.limits.speed_bound.speed_bounds`; where [q̈⁻, q̈⁺] is wider
than the band, the lower end of e's range drops to its upper end). The bounds on e keep q̈ = z +
e inside the speed band for every z: z + e ≥ q̈⁻ + q̈⁻_v − q̈⁻ = q̈⁻_v and likewise above, and
every q̈ of the band is reached (z = q̈⁻, e = q̈⁻_v − q̈⁻ gives q̈⁻_v). As the kernel intersects
the speed band into [q̈⁻, q̈⁺] (q̈⁺ ≤ q̈⁺_v, and q̈⁻ ≥ q̈⁻_v unless the joint limit's own
position bound asks for q̈⁺ < q̈⁻_v, where q̈⁻ = q̈⁺; other limits are moved into the band), the
range of e holds 0 whenever [q̈⁻, q̈⁺] lies in the band, and then min_z e² is the squared
distance of q̈ to [q̈⁻, q̈⁺]: the position and user limits are penalised exactly as by the one-
slack relaxation, and only they yield. A user limit that conflicts with the stroke is violated;
the joints keep their speed limits.

When the torque box cannot hold the speed band either (a joint already past v̄, braking slower
than the band asks), that problem is infeasible and the one-slack relaxation is solved instead:
e free, every q̈ bound soft (:attr:`SoftJointLimitQP.speed_held` False). Without a speed band
(``speed_band`` None) only the one-slack relaxation is solved.

The torque and force boxes stay hard, so the one-slack problem is always feasible (any τ in the
box gives a q̈ through the dynamics, and e absorbs the distance to the joint bounds). The
violation weight w = ``VIOLATION_WEIGHT`` sits orders of magnitude above every task weight (O(1)
on task accelerations of O(1–100) m/s² or rad/s²), so the solution first spends the torque box
on meeting the joint bounds — the violation left is, to within the tasks' pull divided by w, the
least the torque box allows — and only then on the tasks; no task can push a joint further past
its bound. The force task (weight 1e-3) yields before the motion tasks (weight ≥ 0.3).

All constraints are bounds and equalities, so both problems run on persistent, hot-started
:class:`~.daqp_backend.DaqpBackend` models (an active-set method: exact, quick to decide
infeasibility, and it cannot stall at an iteration limit on these well-posed 19-variable
problems as a first-order method with this weight spread can).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from kdtransfer.control.hybrid.solvers.base import QPSolution
from kdtransfer.control.hybrid.solvers.daqp_backend import DaqpBackend
from kdtransfer.interface.arrays import FloatArray

VIOLATION_WEIGHT = 1e4  # w, (rad/s²)⁻²: 4 orders above the tip tasks (w J² ≈ 0.3)
SLACK_ACTIVE_TOL = 1e-4  # rad/s²: a violation above this means a joint bound was not met
FREE = 1e9  # stands for an infinite bound on the violation (rad/s²)
SOFT_STATUS = "relaxed: soft joint limits"  # the status; ", the speed band too" on the fallback

SpeedBand = Callable[[FloatArray, FloatArray], tuple[FloatArray, FloatArray]]


class SoftJointLimitQP:
    """The relaxed problem above for an arm with ``nv`` joints (module docstring).

    ``speed_band(v, M) → (q̈⁻_v, q̈⁺_v)`` gives the speed band (rad/s²) for the velocity v
    (rad/s) and the joint-space inertia M (kg·m², read from the dynamics rows); None: only the
    one-slack relaxation. ``solve`` takes the hard QP's arrays (H, g, A, b, lb, ub with
    x = [q̈, τ, f_n]) and the velocity, and returns a :class:`QPSolution` whose ``x`` holds
    [q̈, τ, f_n]; :attr:`max_slack` is the largest joint-bound violation |e| the solution
    needed, rad/s², and :attr:`speed_held` whether the speed band held hard.
    """

    name = "daqp-soft-joint-limits"

    def __init__(
        self, nv: int, weight: float = VIOLATION_WEIGHT, speed_band: SpeedBand | None = None
    ) -> None:
        self.nv = nv
        self.n = n = 2 * nv + 1
        self.ny = ny = n + nv
        self.weight = float(weight)
        self.speed_band = speed_band
        self.H = np.zeros((ny, ny))
        self.g = np.zeros(ny)
        self.A = np.zeros((nv, ny))
        self.lb = np.full(ny, -FREE)
        self.ub = np.full(ny, FREE)
        self._w_eye = np.eye(nv) * self.weight
        self._backend = DaqpBackend(ny, nv)  # the one-slack relaxation
        self._banded = DaqpBackend(ny, nv)  # the speed band hard
        self.max_slack = 0.0
        self.speed_held = False
        self._x = np.zeros(n)
        self._solution = QPSolution(self._x, False, 0, 0.0, "not solved")

    def reset(self) -> None:
        """Forget the hot starts."""
        self._backend.reset()
        self._banded.reset()

    def solve(
        self,
        H: FloatArray,
        g: FloatArray,
        A: FloatArray,
        b: FloatArray,
        lb: FloatArray,
        ub: FloatArray,
        v: FloatArray | None = None,
    ) -> QPSolution:
        """Solve the relaxed problem for the hard QP's data and the joint velocity ``v``
        (rad/s; None, or no ``speed_band``: the one-slack relaxation); never raises."""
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
        res, self.speed_held = None, False
        if self.speed_band is not None and v is not None:
            lo_v, hi_v = self.speed_band(v, A[:, :nv])
            np.subtract(hi_v, ub[:nv], out=self.ub[n:])
            np.minimum(lo_v - lb[:nv], self.ub[n:], out=self.lb[n:])  # never an empty range
            try:
                res = self._banded.solve(Hy, self.g, self.A, b, self.lb, self.ub)
            except RuntimeError:  # DAQP refused the data (its model is set up afresh next time)
                self._banded.reset()
                res = None
            self.speed_held = res is not None and res.success
            self.lb[n:], self.ub[n:] = -FREE, FREE
        if res is None or not res.success:
            res = self._backend.solve(Hy, self.g, self.A, b, self.lb, self.ub)
        sol = self._solution
        sol.success = res.success
        sol.iterations = res.iterations
        if res.success:
            y = res.x
            np.add(y[:nv], y[n:], out=self._x[:nv])
            self._x[nv:] = y[nv:n]
            self.max_slack = float(np.max(np.abs(y[n:])))
            held = self.speed_held or self.speed_band is None or v is None
            sol.status = SOFT_STATUS if held else f"{SOFT_STATUS}, the speed band too"
        else:
            self.max_slack = math.inf
            sol.status = f"relaxed: {res.status}"
        sol.solve_us = (time.perf_counter() - t0) * 1e6
        return sol

    @property
    def slack_active(self) -> bool:
        """The last solution needed a joint-bound violation above ``SLACK_ACTIVE_TOL``."""
        return self.max_slack > SLACK_ACTIVE_TOL
