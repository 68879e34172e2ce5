"""DAQP backend: one persistent ``daqp.Model`` (dual active set), hot-started every tick.

DAQP's ``Model`` allocates its workspace once in ``setup`` and solves without heap
allocation; every later call hands it the new data through ``update`` and keeps the previous
solve's active set as the starting working set (its hot start). After a failed solve the next
``update`` passes the constraint types again, which restarts from an empty working set in the
same workspace. The QP's box is passed as
DAQP's simple bounds and the dynamics as equality rows (sense 5)::

    lb ≤ x ≤ ub,   b ≤ A x ≤ b.

An active-set method ends with the exact solution of the active set's KKT system, and decides
infeasibility in a few iterations, where an interior or proximal method runs to its iteration
limit (``benchmarks/qp_solvers.py`` compares both; README gives the numbers).
"""

from __future__ import annotations

import math
import time

import daqp
import numpy as np

from kdtransfer.control.hybrid.solvers.base import QPBackend, QPSolution

SENSE_EQUALITY = 5  # DAQP's constraint type of an equality row
# DAQP's exit flags (https://darnstrom.github.io/daqp/parameters)
EXIT_NAMES = {
    1: "solved",
    2: "solved (soft constraints violated)",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "non-convex",
    -6: "initial working set overdetermined",
}
PRIMAL_TOL = 1e-9  # bound and equality tolerance (DAQP's default is 1e-6)
ITER_LIMIT = 200  # active-set changes; the controller's QPs need ≤ 10 (13 variables)


class DaqpBackend(QPBackend):
    """Persistent, hot-started DAQP QP with bounds and equality rows."""

    name = "daqp"

    def __init__(
        self, n: int, n_eq: int, primal_tol: float = PRIMAL_TOL, iter_limit: int = ITER_LIMIT
    ) -> None:
        super().__init__(n, n_eq)
        self.primal_tol = float(primal_tol)
        self.iter_limit = int(iter_limit)
        self._upper = np.zeros(n + n_eq)
        self._lower = np.zeros(n + n_eq)
        self._sense = np.zeros(n + n_eq, dtype=np.intc)
        self._sense[n:] = SENSE_EQUALITY
        self._x = np.zeros(n)
        self._solution = QPSolution(self._x, False, 0, 0.0, "not solved")
        self.reset()

    def reset(self) -> None:
        self._model: daqp.Model | None = None
        self._cold = True  # the next update restarts from an empty working set

    def _setup(self, H, g, A) -> daqp.Model:
        model = daqp.Model()
        settings = model.settings
        settings["primal_tol"] = self.primal_tol
        settings["iter_limit"] = self.iter_limit
        model.settings = settings
        model.setup(H, g, A, self._upper, self._lower, self._sense)
        return model

    def solve(self, H, g, A, b, lb, ub) -> QPSolution:
        t0 = time.perf_counter()
        n = self.n
        up, lo = self._upper, self._lower
        up[:n], up[n:] = ub, b
        lo[:n], lo[n:] = lb, b
        model = self._model
        if model is None:
            model = self._model = self._setup(H, g, A)
        elif self._cold:
            model.update(H=H, f=g, A=A, bupper=up, blower=lo, sense=self._sense)
        else:
            model.update(H=H, f=g, A=A, bupper=up, blower=lo)
        x, _fval, flag, info = model.solve()
        ok = flag > 0 and x is not None
        if ok:
            self._x[:] = x
            ok = math.isfinite(math.fsum(self._x.tolist()))
        self._cold = not ok
        sol = self._solution
        sol.success = ok
        sol.iterations = int(info.get("iterations", 0))
        sol.solve_us = (time.perf_counter() - t0) * 1e6
        sol.status = EXIT_NAMES.get(int(flag), f"exit flag {flag}")
        return sol
