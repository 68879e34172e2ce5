"""The limit contract: bounds on one block of the hybrid controller's QP decision vector.

x = [q̈ (nv, rad/s²), τ (nv, N·m), f_n (1, N)]. A limit's one method, :meth:`Limit.bounds`,
returns (lower, upper) on its ``block`` of x as CasADi expressions of the tick symbols ``s``
(:class:`~kdtransfer.control.hybrid.kernel.symbols.TickSymbols`, including the contact laws'
decisions ``s.decisions``) and of its parameters ``p``. The kernel intersects every limit of a
block, element-wise:

    lb = max_k lo_k,   ub = min_k hi_k   (where lb > ub, ub wins: the QP stays well posed)

Hard or soft: the τ and f_n blocks are always hard (the torque box, the torque-rate box and
the force cap hold on every tick). The q̈ block is hard in the QP and *soft* in its relaxed
problem (solved when the QP fails): q̈ = z + e with z inside the intersected bounds and the
slack e penalised by the relaxed problem's weight (above every task's), so a state the
joint-limit bounds cannot hold still gets the torque that comes closest
(:mod:`kdtransfer.control.hybrid.solvers.soft_limits`). ``soft`` says which. One part of the
q̈ block ranks above the others: the built-in joint limit's speed band
(:mod:`kdtransfer.control.hybrid.limits.speed_bound`). When a task set has other q̈ limits,
the kernel moves their intersection into that band, and the relaxed problem keeps the band
hard (while the torque box can hold it) and lets only the other q̈ bounds yield.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from typing import TYPE_CHECKING, ClassVar, Literal

import casadi as ca

from kdtransfer.control.contracts.parameters import Parametrised

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols

LimitBlock = Literal["qdd", "tau", "force"]


class Limit(Parametrised, ABC):
    """Bounds on the ``block`` part of x (see the module docstring)."""

    block: ClassVar[LimitBlock]

    @property
    def soft(self) -> bool:
        """True where the relaxed problem turns these bounds into a penalised slack (q̈)."""
        return self.block == "qdd"

    @abstractmethod
    def bounds(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        """(lower, upper) on the block, as expressions of ``s`` and of the parameter symbols
        ``p`` (the names of ``self.spec``); shapes (block size,) or scalars."""
