"""Which synergy carries the pressing force: the paper's eq. (2) and a scale-free variant.

eq. (2):  i_F = argmax_i  F_h c_iᵀ            (``method="dot"``)

with F_h (1 × k) the mat force and c_i (1 × k) the i-th activation curve on the same clock.
The dot product depends on each curve's scale (W's normalisation decides it), so
``method="pearson"`` ranks by the Pearson correlation of c_i with F_h instead, which only looks
at the shapes. A curve with zero variance has correlation −inf (it cannot follow the force).

Sign rule: the *largest signed* score wins, never the largest |score|. An antagonist synergy
that relaxes as the hand presses has r = −1 (and, on signed curves, a negative dot product); it
must not be chosen, or the robot would press hardest when the human presses least
(tests/synergy/test_selection_sign.py).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

Method = Literal["dot", "pearson"]
METHODS = ("dot", "pearson")


def force_synergy_scores(
    activations: ArrayLike, force: ArrayLike, method: Method = "dot"
) -> FloatArray:
    """Score of every activation curve (n,): F_h c_iᵀ (N·activation) or Pearson's r."""
    c = np.asarray(activations, dtype=float)
    f = np.asarray(force, dtype=float).reshape(-1)
    if c.ndim == 1:
        c = c[None, :]
    if c.ndim != 2 or c.shape[1] != f.size or f.size < 2:
        raise ShapeError(
            f"activations must be (n, k) and force (k,) with k >= 2; got {c.shape} and {f.shape}"
        )
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(f))):
        raise NonFiniteError("activations and force must be finite (resample and filter first)")
    if method == "dot":
        return np.asarray(c @ f, dtype=float)
    if method == "pearson":
        cc = c - c.mean(axis=1, keepdims=True)
        fc = f - f.mean()
        denom = np.linalg.norm(cc, axis=1) * np.linalg.norm(fc)
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.where(denom > 0, (cc @ fc) / np.where(denom > 0, denom, 1.0), -np.inf)
        return np.asarray(r, dtype=float)
    raise ParameterError(f"method must be one of {METHODS}, got {method!r}")


def select_force_synergy(activations: ArrayLike, force: ArrayLike, method: Method = "dot") -> int:
    """Index of the force synergy, ``argmax`` of :func:`force_synergy_scores` (eq. (2))."""
    return int(np.argmax(force_synergy_scores(activations, force, method)))
