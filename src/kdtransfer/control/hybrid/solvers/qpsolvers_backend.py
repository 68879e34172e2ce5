"""Any solver available through qpsolvers (daqp, quadprog, osqp, clarabel, piqp, proxqp ...).

qpsolvers builds a fresh solver each call (no warm start across ticks); used for cross-checks
and benchmarks, not in the control loop.
"""

from __future__ import annotations

import time

import numpy as np
import qpsolvers

from kdtransfer.control.hybrid.solvers.base import QPBackend, QPSolution
from kdtransfer.exceptions import ParameterError


class QpSolversBackend(QPBackend):
    """Solve through ``qpsolvers.solve_problem`` with the named solver."""

    def __init__(self, n: int, n_eq: int, solver: str = "daqp", **solver_options) -> None:
        super().__init__(n, n_eq)
        if solver not in qpsolvers.available_solvers:
            raise ParameterError(
                f"qpsolvers solver {solver!r} is not installed; available: "
                f"{', '.join(sorted(qpsolvers.available_solvers))}"
            )
        self.solver = solver
        self.name = f"qpsolvers-{solver}"
        self.options = solver_options

    def solve(self, H, g, A, b, lb, ub) -> QPSolution:
        t0 = time.perf_counter()
        try:
            problem = qpsolvers.Problem(P=H, q=g, A=A, b=b, lb=lb, ub=ub)
            sol = qpsolvers.solve_problem(problem, solver=self.solver, **self.options)
            x = sol.x
            ok = bool(sol.found) and x is not None and bool(np.all(np.isfinite(x)))
        except Exception as exc:  # a backend failure must not escape the loop
            x, ok = None, False
            status = f"error: {exc}"
        else:
            status = "found" if ok else "not found"
        dt_us = (time.perf_counter() - t0) * 1e6
        if x is None:
            x = np.full(self.n, np.nan)
        return QPSolution(np.asarray(x, dtype=float), ok, 0, dt_us, status)
