"""Normal-force tracking: the force reference plus a leaky PI on the measured force.

With f_ref the (rate-limited) reference and f_m the measured normal force (N)::

    e = f_ref − f_m
    İ = e − λ I                     (leaky integral, λ = ``leak`` 1/s)
    u = f_ref + Kp e + Ki I         (clamped to [−f_cap, f_cap])

The surface can only push, so the force variable's target is f* = max(u, 0). A negative u
means the arm presses harder than wanted even with no push at all (e.g. it is heavier than
its model): the controller then turns the excess −u into an acceleration away from the
surface (see :class:`~kdtransfer.control.hybrid.tasks.normal_motion.NormalMotionTask`'s ``a_bias``),
so the force falls back instead of staying above the reference or the cap.
Anti-windup: the integral is not advanced in the direction that would push u further past a
clamp, and |Ki I| is bounded by f_cap. Cost: w (f_n − f*)² on the force variable; the
dynamics equality turns f_n into the torques J_cᵀ f_n that produce the push.

The PI is written once, as CasADi expressions
(:func:`~kdtransfer.control.shared.contact_laws.force_pi_step`), compiled into the tick
kernel; Python callers step it through
:class:`~kdtransfer.control.shared.contact_law_function.ContactLaws`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import casadi as ca

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.contracts.task import ForceTask

if TYPE_CHECKING:
    from kdtransfer.control.hybrid.kernel.symbols import TickSymbols


class ContactForceTask(ForceTask):
    """Cost w (f_n − f*)² on the normal-force variable (N); f* = max(u, 0) in contact and 0
    in free space, this tick's decision ``s.decisions["f_target"]`` of the force PI."""

    def __init__(self, weight: float = 1.0) -> None:
        super().__init__(check_gain("ContactForceTask.weight", weight), {})

    def error_expression(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> ca.SX:
        return s.decisions["f_target"]  # minus f_n, which is a decision variable, not a symbol

    def expressions(self, s: TickSymbols, p: Mapping[str, ca.SX]) -> tuple[ca.SX, ca.SX]:
        return ca.SX(1.0), s.decisions["f_target"]
