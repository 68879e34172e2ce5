"""Bounds on the normal-force variable: 0 ≤ f_n ≤ f_cap in contact phases, f_n = 0 otherwise.

The surface can only push (f_n ≥ 0); ``f_cap`` (N) is the most the controller will ever ask
for, whatever the reference says. The bounds are parameters ``lo``, ``hi`` of the kernel.
"""

from __future__ import annotations

from kdtransfer.control.tasks.base import Parametrised, check_gain

MAX_FORCE_CAP_N = 50.0


class ForceLimit(Parametrised):
    def __init__(self, f_cap: float) -> None:
        super().__init__({"lo": 1, "hi": 1})
        self.f_cap = check_gain("force_cap", f_cap, 0.1, MAX_FORCE_CAP_N)

    def bounds(self, in_contact: bool) -> tuple[float, float]:
        return (0.0, self.f_cap if in_contact else 0.0)

    def set_contact(self, in_contact: bool) -> None:
        """Write this tick's bounds into the kernel parameters."""
        self.values["hi"][0] = self.f_cap if in_contact else 0.0
