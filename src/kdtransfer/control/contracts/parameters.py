"""Named slots in one flat float64 vector: the numeric input of the compiled tick kernel.

Tasks and limits declare their parameters (gains, weights, references) as ``{name: shape}``.
A :class:`ParameterLayout` gives every declared parameter a slice of one vector, so that

* the kernel graph reads them as CasADi symbols (:meth:`ParameterLayout.symbols`), and
* the controller, tasks and limits write them as NumPy *views* into the one buffer the
  compiled kernel reads (:meth:`ParameterLayout.views`): setting a reference is a store into
  that buffer, with no copy or call at evaluation time.

Matrices are stored row-major (NumPy's order) and read back the same way by the symbols.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, TypeVar

import casadi as ca
import numpy as np

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray

Shape = tuple[int, ...]
T = TypeVar("T")


class ParameterLayout:
    """An ordered set of named, shaped slots in one flat vector."""

    def __init__(self) -> None:
        self._slots: dict[str, tuple[int, Shape]] = {}
        self.size = 0

    def add(self, name: str, shape: int | Shape = 1) -> None:
        """Reserve a slot; ``shape`` is a length or a (rows, cols) pair."""
        if name in self._slots:
            raise ValueError(f"parameter {name!r} declared twice")
        shp: Shape = (shape,) if isinstance(shape, int) else tuple(shape)
        self._slots[name] = (self.size, shp)
        self.size += math.prod(shp)

    def add_all(self, prefix: str, spec: Mapping[str, int | Shape]) -> None:
        """Reserve ``prefix.name`` for every entry of a task's or limit's declaration."""
        for name, shape in spec.items():
            self.add(f"{prefix}.{name}", shape)

    def offset(self, name: str) -> int:
        """Index of the first element of slot ``name`` in the flat vector."""
        return self._slots[name][0]

    def symbols(self, flat: ca.SX) -> dict[str, ca.SX]:
        """Each slot as a CasADi expression of the flat symbol (scalars, columns, matrices)."""
        out: dict[str, ca.SX] = {}
        for name, (start, shp) in self._slots.items():
            piece = flat[start : start + math.prod(shp)]
            if len(shp) == 2:
                # row-major storage: reshape column-major into (cols, rows) and transpose
                piece = ca.reshape(piece, shp[1], shp[0]).T
            out[name] = piece
        return out

    def views(self, buffer: FloatArray) -> dict[str, FloatArray]:
        """Each slot as a writable NumPy view of ``buffer`` (shape (size,))."""
        if buffer.shape != (self.size,):
            raise ValueError(f"buffer must have shape ({self.size},), got {buffer.shape}")
        return {
            name: buffer[start : start + math.prod(shp)].reshape(shp)
            for name, (start, shp) in self._slots.items()
        }

    def scoped(self, mapping: Mapping[str, T], prefix: str) -> dict[str, T]:
        """The entries of ``mapping`` (symbols or views) that belong to ``prefix``, unprefixed."""
        head = prefix + "."
        return {k[len(head) :]: v for k, v in mapping.items() if k.startswith(head)}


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
