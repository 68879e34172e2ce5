"""The task contract: a weighted least-squares term of the hybrid controller's QP objective.

The QP's decision vector is x = [q̈ (nv, rad/s²), τ (nv, N·m), f_n (1, N)]. A task asks for
``rows`` linear conditions on one part of x, written as CasADi expressions of the tick's robot
quantities ``s`` (:class:`~kdtransfer.control.hybrid.kernel.symbols.TickSymbols`: q, v, the
tip pose, Jacobian and drift, the surface frame, and the contact laws' decisions of this tick,
``s.decisions``) and of the task's own parameters ``p`` (gains, weight, references; declared
as ``{name: shape}``). Its one method, :meth:`Task.expressions`, returns (A, b); the kernel adds

    w ‖A y − b‖²,   y = the task's ``space`` of x,

with the task's ``weight`` w, and compiles every task of a controller into one tick kernel.
Three spaces (the ``space`` class attribute, set by the three bases below):

* ``"tip"`` (:class:`TipTask`): A = S (rows × 6) selects directions of the tip's spatial
  acceleration [a_lin; α] (LOCAL_WORLD_ALIGNED), b = a* the desired acceleration along them;
  the kernel turns it into the joint-space rows S J q̈ = a* − S J̇v;
* ``"joint"`` (:class:`JointTask`): A (rows × nv) acts on q̈ directly, b = q̈* (rad/s²);
* ``"force"`` (:class:`ForceTask`): A = 1 (1 × 1) on the normal force f_n, b = f* (N).

Parameters are stored in the kernel's input vector once the controller binds the task
(:class:`~kdtransfer.control.contracts.parameters.Parametrised`): changing a gain, a weight or
a reference at run time is a store, with no recompilation. ``error_expression`` (optional) is
the task's error e, used for diagnostics and to check A against finite differences
(for a task on a quantity y(q) with e = y_ref − y: ∂e/∂q = −A for tip and joint tasks).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, ClassVar, Literal

import casadi as ca

from kdtransfer.control.contracts.parameters import Parametrised, Shape, check_gain

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols

TaskSpace = Literal["tip", "joint", "force"]


class Task(Parametrised, ABC):
    """A weighted least-squares term w ‖A y − b‖² on the ``space`` part y of the QP's x.

    Args:
        weight: w ≥ 0 (a parameter: set it at run time with ``task.set("weight", w)``).
        spec: the task's other parameters, ``{name: length or (rows, cols)}``.
    """

    space: ClassVar[TaskSpace]
    rows: int = 0

    def __init__(self, weight: float, spec: Mapping[str, int | Shape]) -> None:
        super().__init__({"weight": 1, **spec})
        self.set("weight", check_gain(f"{type(self).__name__}.weight", weight))

    @property
    def weight(self) -> float:
        return float(self.values["weight"][0])

    @abstractmethod
    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """(A, b) of this task's space (see the module docstring), as expressions of the tick
        symbols ``s`` and of the parameter symbols ``p`` (the names of ``self.spec``)."""

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        """The task error e (diagnostics and tests); default: none (``rows`` zeros)."""
        return ca.SX.zeros(self.rows)


class TipTask(Task, ABC):
    """A task on the tip's spatial acceleration: A = S (rows × 6), b = a* (rows,)."""

    space: ClassVar[TaskSpace] = "tip"


class JointTask(Task, ABC):
    """A task on the joint accelerations: A (rows × nv), b = q̈* (rows,), rad/s²."""

    space: ClassVar[TaskSpace] = "joint"
    identity: ClassVar[bool] = False  # A is the nv × nv identity (the kernel adds w I directly)


class ForceTask(Task, ABC):
    """A task on the normal contact force f_n: A = 1, b = f* (N)."""

    space: ClassVar[TaskSpace] = "force"
    rows = 1
