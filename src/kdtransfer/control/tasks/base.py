"""Tasks: weighted least-squares rows of the controller's QP objective, as CasADi expressions.

A *tip task* asks for a tip acceleration along ``rows`` directions of the tip's spatial
acceleration: it gives ``rows`` rows S (rows × 6) of a selection matrix and desired
accelerations a*, both functions of the tick's robot quantities (:class:`TickSymbols`) and of
the task's own parameters (gains, weight, references). The controller stacks all tip tasks
and its compiled kernel builds the cost

    Σ_tasks w ‖S J q̈ − (a* − S J̇v)‖²

A task *declares* its parameters (``parameters``: name → shape); the numbers live in a
:class:`ParamValues` store — its own, or views into the controller's kernel input once the
controller binds it — so setting a gain or a reference is a store into that buffer.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from kdtransfer.control.parameters import FloatArray, Shape
from kdtransfer.exceptions import ParameterError

if TYPE_CHECKING:
    from kdtransfer.control.symbols import TickSymbols


def check_gain(name: str, value: float, lo: float = 0.0, hi: float = 1e7) -> float:
    """Validate a finite gain in [lo, hi]; raises ParameterError naming the valid range."""
    if not (isinstance(value, (int, float)) and np.isfinite(value) and lo <= value <= hi):
        raise ParameterError(f"{name} must be in [{lo}, {hi}], got {value}")
    return float(value)


class Parametrised:
    """Something with declared numeric parameters held in (views of) float64 arrays.

    ``self.values[name]`` is the array of parameter ``name``; :meth:`bind` moves the values
    into views supplied by the controller (the compiled kernel's input buffer).
    """

    def __init__(self, spec: Mapping[str, int | Shape]) -> None:
        self.spec = dict(spec)
        self.values: dict[str, FloatArray] = {
            k: np.zeros((s,) if isinstance(s, int) else s) for k, s in self.spec.items()
        }

    def bind(self, views: Mapping[str, Any]) -> None:
        """Copy the current values into ``views`` and use those from now on."""
        for name, view in views.items():
            view[...] = self.values[name]
            self.values[name] = view

    def set(self, name: str, value: Any) -> None:
        self.values[name][...] = value


class TipTask(Parametrised, ABC):
    """Base class of tasks on the tip's spatial acceleration (rows of S J q̈ = a* − S J̇v)."""

    rows: int = 0

    def __init__(self, weight: float, spec: Mapping[str, int | Shape]) -> None:
        super().__init__({"weight": 1, **spec})
        self.set("weight", check_gain(f"{type(self).__name__}.weight", weight))

    @property
    def weight(self) -> float:
        return float(self.values["weight"][0])

    @abstractmethod
    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """(S (rows × 6), a* (rows,)) as expressions of the tick symbols ``s`` and of this
        task's parameter symbols ``p`` (same names as ``self.spec``)."""

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        """The task error (diagnostics and tests); default: none."""
        return ca.SX.zeros(self.rows)
