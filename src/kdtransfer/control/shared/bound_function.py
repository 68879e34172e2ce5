"""A compiled CasADi function bound once to NumPy arrays, called with no copies.

CasADi's ``Function.buffer()`` gives a call object whose argument and result pointers are set
once; each call then reads the argument arrays and writes the result arrays in place, with no
conversion or allocation.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca


class BoundFunction:
    """A CasADi function bound once to NumPy arrays (CasADi's ``Function.buffer``): every
    ``call()`` reads the argument arrays and writes the result arrays in place, with no
    conversion or allocation. The arrays must be C-contiguous float64 and stay alive (they
    are kept here); a matrix argument is passed as the C-contiguous view of its column-major
    memory (its transpose)."""

    def __init__(self, fn: ca.Function, args: Sequence[Any], results: Sequence[Any]) -> None:
        buf, self.call = fn.buffer()
        for i, a in enumerate(args):
            buf.set_arg(i, memoryview(a))  # type: ignore[call-arg]
        for i, a in enumerate(results):
            buf.set_res(i, memoryview(a))  # type: ignore[call-arg]
        self._keep = (buf, list(args), list(results))
