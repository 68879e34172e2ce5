"""The tasks and limits one hybrid controller is made of, and the key of their compiled kernel.

A :class:`TaskSet` is an ordered tuple of :class:`~kdtransfer.control.contracts.task.Task` and
one of :class:`~kdtransfer.control.contracts.limit.Limit`, plus the input checker. The
contact laws of the hybrid controller need four built-ins, found by type: the
:class:`PlanePositionTask` (it carries the setpoint's references and the path integral), the
:class:`PenAxisTask` (its error decides when the pen is ready to descend), the
:class:`JointLimit` (the overspeed check and the safe hold) and the :class:`ForceLimit` (the
force cap); the :class:`TorqueLimit` must be there too (the safe hold's box). Anything else is
free: more tasks of any space, more limits on any block.

Only the *structure* shapes the compiled graph: each task's and limit's class, its declared
parameters (names, shapes) and its structural attributes (plain ``int``, ``str``, ``bool``
attributes and tuples of them, e.g. which joint a joint task acts on: :func:`structure_of`).
Parameter *values* (gains, weights, references, the cap) do not: they are inputs of the
kernel, so they change at run time without recompiling.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from kdtransfer.control.contracts.limit import Limit
from kdtransfer.control.contracts.parameters import Parametrised, Shape
from kdtransfer.control.contracts.task import Task
from kdtransfer.control.hybrid.limits import ForceLimit, JointLimit, TorqueLimit
from kdtransfer.control.hybrid.tasks import PenAxisTask, PlanePositionTask
from kdtransfer.control.shared.input_checks import InputChecker
from kdtransfer.exceptions import ParameterError

T = TypeVar("T")
_PLAIN = (int, str, bool, type(None))


def _plain(value: object) -> bool:
    if isinstance(value, tuple):
        return all(_plain(v) for v in value)
    return isinstance(value, _PLAIN) and not isinstance(value, float)


def structure_of(part: Parametrised) -> tuple[Any, ...]:
    """The part's class, its parameter declaration and its plain attributes (see the module
    docstring): everything about it that can change the kernel's expressions."""
    attrs = tuple(sorted((k, v) for k, v in vars(part).items() if _plain(v)))
    spec = tuple(sorted(part.spec.items()))
    return type(part), spec, attrs


@dataclass(frozen=True)
class TaskSet:
    """The parts of one controller's kernel, in order (tip-task rows are stacked in order)."""

    checker: InputChecker
    tasks: tuple[Task, ...]
    limits: tuple[Limit, ...]

    def __post_init__(self) -> None:
        for t in self.tasks:
            if not isinstance(t, Task):
                raise ParameterError(f"tasks must be Task instances, got {t!r}")
        for lim in self.limits:
            if not isinstance(lim, Limit):
                raise ParameterError(f"limits must be Limit instances, got {lim!r}")
        if len({id(p) for p in (*self.tasks, *self.limits)}) != len(self.tasks) + len(self.limits):
            raise ParameterError("a task or limit appears twice in the controller's lists")
        for kind, items in (
            (PlanePositionTask, self.tasks),
            (PenAxisTask, self.tasks),
            (JointLimit, self.limits),
            (TorqueLimit, self.limits),
            (ForceLimit, self.limits),
        ):
            n = sum(isinstance(x, kind) for x in items)
            if n != 1:
                raise ParameterError(
                    f"the hybrid controller needs exactly one {kind.__name__} "
                    f"(its contact laws and safe hold use it), got {n}"
                )

    def first(self, kind: type[T]) -> T:
        """The one part of this type."""
        for part in (*self.tasks, *self.limits):
            if isinstance(part, kind):
                return part
        raise ParameterError(f"no {kind.__name__} in the task set")

    def roles(self) -> list[tuple[str, Parametrised]]:
        """(parameter group, part) for every task and limit: ``task0``, …, ``limit0``, …"""
        return [(f"task{i}", t) for i, t in enumerate(self.tasks)] + [
            (f"limit{i}", lim) for i, lim in enumerate(self.limits)
        ]

    def role_of(self, part: Parametrised) -> str:
        for role, p in self.roles():
            if p is part:
                return role
        raise ParameterError(f"{part!r} is not part of this task set")

    def specs(self) -> Mapping[str, Mapping[str, int | Shape]]:
        return {role: part.spec for role, part in self.roles()}

    def signature(self, nv: int, fixed: Sequence[tuple[str, Any]]) -> tuple[Any, ...]:
        """The in-process cache key of the compiled kernel (see the module docstring)."""
        parts = tuple(structure_of(p) for _, p in self.roles())
        return nv, type(self.checker), tuple(sorted(self.checker.bounds)), parts, tuple(fixed)
