"""ProxSuite dense backend: one persistent ``proxqp.dense.QP``, warm-started every tick.

ProxSuite 0.8 can crash if warm starting is switched on before the first solve, and its
closest-feasible mode can run for seconds: the QP object is created and ``init``-ed once;
every later tick calls ``update`` (without recomputing the preconditioner) and ``solve``.
Warm starting from the previous primal-dual solution (``WARM_START_WITH_PREVIOUS_RESULT``) is
switched on only *after* the first successful solve. ``max_iter`` is explicit and small: the
controller must answer within its tick, and a slow solve is treated as a failure by the caller.
"""

from __future__ import annotations

import math
import time

import numpy as np
from proxsuite import proxqp

from kdtransfer.control.hybrid.solvers.aligned import aligned_zeros, is_aligned
from kdtransfer.control.hybrid.solvers.base import QPBackend, QPSolution
from kdtransfer.interface.arrays import FloatArray

SOLVED = proxqp.QPSolverOutput.PROXQP_SOLVED
# Proximal parameter ρ (ProxSuite's default is 1e-6). Our H is positive definite (ε = 1e-8 on
# every variable), so a smaller ρ takes fewer iterations; below about 1e-8 ProxSuite reported
# QPs of a stressed run "solved" far from the KKT solution, so we keep a margin above it
# (benchmarks/qp_solvers.py measures both; its results are in benchmarks/results/).
DEFAULT_RHO = 3e-8
# Iteration limits (outer, inner per outer). A QP with no solution (joint-limit acceleration
# bounds the torque box cannot meet) runs to the limits before ProxSuite gives up (it does not
# certify infeasibility on these QPs), so the limits bound the time of a failing tick; they are
# the smallest that kept every feasible QP of benchmarks/qp_solvers.py's stressed run solved,
# with a margin. DaqpBackend decides the same infeasibility in a few active-set iterations.
MAX_ITER = 50
MAX_ITER_IN = 10
_SOLVED_NAME = str(SOLVED)
_STATUS_NAMES: dict[object, str] = {}  # str() of a ProxSuite status, cached


def new_qp(
    n: int, n_eq: int, eps_abs: float, max_iter: int, max_iter_in: int, rho: float
) -> proxqp.dense.QP:
    """A dense box-constrained ProxSuite QP with our settings (absolute tolerance only,
    iteration limits, proximal ρ, cold equality-constrained initial guess, no timings)."""
    qp = proxqp.dense.QP(n, n_eq, 0, True)
    st = qp.settings
    st.eps_abs = eps_abs
    st.eps_rel = 0.0
    st.max_iter = max_iter
    st.max_iter_in = max_iter_in
    st.verbose = False
    st.compute_timings = False
    # Stop on the duality gap too: the residual tests alone are checked in the space scaled by
    # the preconditioner computed at init (not refreshed every tick) and accepted points above
    # the optimum in cost on random ticks (tests/control/test_qp.py compares with DAQP).
    st.check_duality_gap = True
    st.eps_duality_gap_abs = eps_abs
    st.eps_duality_gap_rel = 0.0
    st.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
    st.default_rho = rho
    return qp


class ProxSuiteBackend(QPBackend):
    """Persistent warm-started ProxSuite dense QP with box constraints."""

    name = "proxsuite"

    def __init__(
        self,
        n: int,
        n_eq: int,
        eps_abs: float = 1e-9,
        max_iter: int = MAX_ITER,
        warm_start: bool = True,
        rho: float = DEFAULT_RHO,
        max_iter_in: int = MAX_ITER_IN,
    ) -> None:
        super().__init__(n, n_eq)
        self.eps_abs = eps_abs
        self.rho = rho
        self.max_iter = max_iter
        self.max_iter_in = max_iter_in
        self.warm_start = warm_start
        self._qp = self._make_qp()
        self._initialised = False
        self._solution = QPSolution(np.zeros(n), False, 0, 0.0, "not solved")
        # the arrays of the previous call and what was passed to ProxSuite for them: a
        # persistent caller passes the same six arrays every tick (checked with `is`)
        self._last_args: tuple = (None,) * 6
        self._inputs: tuple = ()
        self._inputs_copied = False
        self._views: tuple = ()
        # inputs not 64-byte aligned are copied here first (bit-reproducible solves)
        self._buf = {
            "H": aligned_zeros((n, n)),
            "g": aligned_zeros(n),
            "A": aligned_zeros((n_eq, n)),
            "b": aligned_zeros(n_eq),
            "lb": aligned_zeros(n),
            "ub": aligned_zeros(n),
        }

    def _aligned(self, name: str, a: FloatArray) -> FloatArray:
        """``a`` itself if 64-byte aligned, else a copy in this backend's aligned buffer (only
        called when the caller passes new arrays: checking alignment costs µs)."""
        if is_aligned(a):
            return a
        buf = self._buf[name]
        buf[...] = a
        return buf

    def _make_qp(self) -> proxqp.dense.QP:
        return new_qp(self.n, self.n_eq, self.eps_abs, self.max_iter, self.max_iter_in, self.rho)

    def reset(self) -> None:
        self._qp = self._make_qp()
        self._initialised = False

    def solve(self, H, g, A, b, lb, ub) -> QPSolution:
        qp = self._qp
        t0 = time.perf_counter()
        args = (H, g, A, b, lb, ub)
        last = self._last_args
        if not (
            H is last[0]
            and g is last[1]
            and A is last[2]
            and b is last[3]
            and lb is last[4]
            and ub is last[5]
        ):
            al = self._aligned
            self._inputs = (
                al("H", H),
                al("g", g),
                al("A", A),
                al("b", b),
                al("lb", lb),
                al("ub", ub),
            )
            self._last_args = args
            self._inputs_copied = any(x is not y for x, y in zip(self._inputs, args, strict=True))
        elif self._inputs_copied:
            for name, a in zip(("H", "g", "A", "b", "lb", "ub"), args, strict=True):
                self._buf[name][...] = a
        H, g, A, b, lb, ub = self._inputs
        if not self._initialised:
            qp.init(H, g, A, b, None, None, None, l_box=lb, u_box=ub)
            # live views of the results (ProxSuite sizes them in init and writes in place)
            self._views = views = (qp.results.info, qp.results.x)
        else:
            qp.update(H=H, g=g, A=A, b=b, l_box=lb, u_box=ub, update_preconditioner=False)
            views = self._views
        qp.solve()
        info, x = views
        status = info.status
        ok = status == SOLVED
        if not ok and self._initialised and self.warm_start:
            # A warm start far from the new solution can make ProxSuite report infeasibility
            # (seen on random, uncorrelated ticks): retry once from a cold initial guess.
            qp.settings.initial_guess = proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
            qp.solve()
            qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            status = info.status
            ok = status == SOLVED
        dt_us = (time.perf_counter() - t0) * 1e6
        if ok and not self._initialised:
            self._initialised = True
            if self.warm_start:
                qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        elif not self._initialised:
            # the first solve failed: start again from a fresh object next time
            self._qp = self._make_qp()
        sol = self._solution
        sol.x = x
        # finiteness through math.fsum on a list: no NumPy reduction wrappers in the tick
        sol.success = ok and math.isfinite(math.fsum(x.tolist()))
        sol.iterations = info.iter
        sol.solve_us = dt_us
        if ok:
            sol.status = _SOLVED_NAME
        else:
            known = _STATUS_NAMES.get(status)
            if known is None:
                known = _STATUS_NAMES[status] = str(status)
            sol.status = known
        return sol


class ProxSuiteRebuiltBackend(QPBackend):
    """ProxSuite with a new QP object every call (the cold baseline for benchmarks)."""

    name = "proxsuite-rebuilt"

    def __init__(
        self,
        n: int,
        n_eq: int,
        eps_abs: float = 1e-9,
        max_iter: int = MAX_ITER,
        rho: float = DEFAULT_RHO,
        max_iter_in: int = MAX_ITER_IN,
    ) -> None:
        super().__init__(n, n_eq)
        self.eps_abs, self.max_iter, self.rho = eps_abs, max_iter, rho
        self.max_iter_in = max_iter_in

    def solve(self, H, g, A, b, lb, ub) -> QPSolution:
        t0 = time.perf_counter()
        qp = new_qp(self.n, self.n_eq, self.eps_abs, self.max_iter, self.max_iter_in, self.rho)
        qp.init(H, g, A, b, None, None, None, l_box=lb, u_box=ub)
        qp.solve()
        dt_us = (time.perf_counter() - t0) * 1e6
        x: FloatArray = np.array(qp.results.x)
        ok = qp.results.info.status == SOLVED and bool(np.all(np.isfinite(x)))
        return QPSolution(x, ok, int(qp.results.info.iter), dt_us, str(qp.results.info.status))
