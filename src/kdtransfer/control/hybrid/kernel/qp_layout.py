"""The layout of the controller's decision vector.

Decision vector of the controller's QP (``QPLayout``)::

    x = [ q̈ (nv, rad/s²) | τ (nv, N·m) | f_n (1, N) ]

``f_n`` is the normal force the surface exerts on the pen along the outward normal n̂.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QPLayout:
    """Index slices of the decision vector."""

    nv: int

    @property
    def n(self) -> int:
        return 2 * self.nv + 1

    @property
    def qdd(self) -> slice:
        return slice(0, self.nv)

    @property
    def tau(self) -> slice:
        return slice(self.nv, 2 * self.nv)

    @property
    def force(self) -> int:
        return 2 * self.nv
