"""A QP backend that can be told to fail, for the QP-infeasibility fault tests."""

from __future__ import annotations

import numpy as np

from kdtransfer.control import ContactPhase
from kdtransfer.control.hybrid.solvers import ProxSuiteBackend


class FaultyBackend(ProxSuiteBackend):
    """ProxSuite, except that while ``mode`` is set every solve reports failure ("fail") or
    returns NaN while claiming success ("nan")."""

    mode: str | None = None

    def solve(self, H, g, A, b, lb, ub):
        sol = super().solve(H, g, A, b, lb, ub)
        if self.mode == "fail":
            sol.success = False
        elif self.mode == "nan":
            sol.x = np.full_like(sol.x, np.nan)
        return sol


class FailAfterDraw:
    """Wraps a controller built on a :class:`FaultyBackend`: the backend fails for ``ticks``
    controller ticks starting ``after`` ticks into the DRAW phase (for ``kd.sim.simulate``).
    With ``relaxed_fails`` (default) the controller's relaxed soft-limit solve fails too, so
    the QP failure path (last torque, then the safe hold) is what runs."""

    def __init__(
        self, ctrl, backend: FaultyBackend, after: int, ticks: int, relaxed_fails: bool = True
    ) -> None:
        self.ctrl, self.backend, self.after, self.ticks = ctrl, backend, after, ticks
        self.dt = ctrl.dt
        if relaxed_fails:
            fail_relaxed_with(ctrl, backend)
        self.reset()

    @property
    def phase(self) -> ContactPhase:
        return self.ctrl.phase

    def reset(self) -> None:
        self.ctrl.reset()
        self.k = 0
        self.k_draw: int | None = None

    def step(self, state, setpoint):
        if self.k_draw is None and self.ctrl.phase is ContactPhase.DRAW:
            self.k_draw = self.k
        start = None if self.k_draw is None else self.k_draw + self.after
        failing = start is not None and start <= self.k < start + self.ticks
        self.backend.mode = "fail" if failing else None
        self.k += 1
        return self.ctrl.step(state, setpoint)


def fail_relaxed_with(ctrl, backend: FaultyBackend) -> None:
    """Make ``ctrl``'s relaxed (soft joint-limit) solve fail whenever ``backend`` fails."""
    soft_solve = ctrl._soft.solve

    def solve(*args):
        sol = soft_solve(*args)
        if backend.mode == "fail":
            sol.success = False
        return sol

    ctrl._soft.solve = solve
