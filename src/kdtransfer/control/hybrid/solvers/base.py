"""The QP every backend solves, and the solution it returns.

    minimise    ½ xᵀ H x + gᵀ x
    subject to  A x = b,   lb ≤ x ≤ ub

All of the controller's inequalities are bounds on the decision variables (joint accelerations,
torques, the normal force), so backends only need equalities and a box.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from kdtransfer.interface.arrays import FloatArray


@dataclass
class QPSolution:
    """Result of one solve.

    Attributes:
        x: primal solution (a view into the backend's buffer for persistent backends: copy it
            if you keep it across ticks).
        success: the backend reported a solution within its tolerances.
        iterations: backend iterations (0 if the backend does not report them).
        solve_us: wall time of the solve call, µs.
        status: backend's own status text.
    """

    x: FloatArray
    success: bool
    iterations: int
    solve_us: float
    status: str

    def residuals(self, H, g, A, b, lb, ub) -> dict[str, float]:
        """Equality residual ‖A x − b‖∞ and worst bound violation, for self-checks."""
        x = self.x
        return {
            "eq": float(np.abs(A @ x - b).max()) if A.size else 0.0,
            "bound": float(max(np.max(lb - x), np.max(x - ub), 0.0)),
        }


class QPBackend(ABC):
    """A QP solver for a fixed problem size (n variables, n_eq equalities, box bounds)."""

    name: str = "backend"

    def __init__(self, n: int, n_eq: int) -> None:
        self.n = n
        self.n_eq = n_eq

    @abstractmethod
    def solve(
        self,
        H: FloatArray,
        g: FloatArray,
        A: FloatArray,
        b: FloatArray,
        lb: FloatArray,
        ub: FloatArray,
    ) -> QPSolution:
        """Solve the QP; never raises for numerical failure (returns success=False)."""

    def reset(self) -> None:  # noqa: B027 - optional hook
        """Forget warm-start data."""
