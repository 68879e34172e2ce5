"""Bounds on the normal-force variable: 0 ≤ f_n ≤ f_cap in contact phases, f_n = 0 otherwise.

The surface can only push (f_n ≥ 0); ``f_cap`` (N) is the most the controller will ever ask
for, whatever the reference says. The bounds are a CasADi expression of the kernel (its
parameter ``cap`` and the tick's contact flag).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.contracts.limit import Limit
from kdtransfer.control.shared.limit_margins import check_force_cap

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


class ForceLimit(Limit):
    """0 ≤ f_n ≤ cap in contact (``s.decisions["contact"]``), f_n = 0 in free space (hard)."""

    block = "force"

    def __init__(self, f_cap: float) -> None:
        super().__init__({"cap": 1})
        self.f_cap = check_force_cap(f_cap)
        self.set("cap", self.f_cap)

    def bounds(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return self.expressions(p, s.decisions["contact"])

    @staticmethod
    def expressions(p: Mapping[str, ca.SX], in_contact: ca.SX) -> tuple[ca.SX, ca.SX]:
        """(lower, upper) bounds on f_n, N."""
        return ca.SX(0.0), ca.if_else(in_contact, p["cap"], 0.0)
