"""Exact non-negative least squares for a fixed, small synergy matrix W.

Problem, for each envelope sample m (d,):

    c* = argmin_{c ≥ 0} ||m − W c||²          W (d, n), full column rank

Method: enumeration of active sets with everything precomputed. For every subset S of the n
synergies (the *passive* set, where c may be positive) the unconstrained solution on S is
``c_S = (W_Sᵀ W_S)⁻¹ W_Sᵀ m`` (zero elsewhere) and the gradient of ½||m − Wc||² is
``g = Wᵀ W c − Wᵀ m``. The KKT conditions of the convex problem, ``c ≥ 0``, ``g ≥ 0``,
``c_j g_j = 0``, hold for exactly the optimal subset (G = WᵀW is positive definite, so the
optimum is unique), and both ``c`` and ``g`` are *linear* in m for a fixed S. Stacking the
2ⁿ maps gives one matrix K (2ⁿ·2n × d): a single product ``K m`` yields every candidate's
``[c, g]``, and the answer is the candidate whose entries are all ≥ −tol. That is exact (not
iterative) and costs one small matrix-vector product. When the unconstrained least-squares
solution is already non-negative (98 % of the pilot's envelope samples) only its n rows are
needed. Per sample, W 16 × 3: about 4 µs against 15 µs for scipy's NNLS on the shared 2-core
development machine (``python -m benchmarks.synergy``, table 3); a window of samples costs
about 0.25 µs per sample.
For n > ``MAX_ENUM`` synergies the 2ⁿ table would be large, and
:func:`scipy.optimize.nnls` is used per sample instead.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import nnls as _scipy_nnls

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

MAX_ENUM = 8  # largest n solved by enumeration (2^8 = 256 candidate subsets)
_RTOL = 1e-9  # KKT tolerance relative to the scale of Wᵀm


class FixedNNLS:
    """Exact NNLS solver for a fixed W: ``solve(m)`` for one sample, ``solve_many(M)`` for columns.

    Args:
        W: (d, n) non-negative synergy matrix of full column rank.

    Raises:
        ShapeError / ParameterError if W is not 2-D, not finite, or rank deficient.
    """

    def __init__(self, W: ArrayLike) -> None:
        w = np.asarray(W, dtype=float)
        if w.ndim != 2 or w.shape[1] < 1 or w.shape[0] < w.shape[1]:
            raise ShapeError(f"W must be (d, n) with d >= n >= 1, got shape {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ParameterError("W must be finite")
        gram = w.T @ w
        if np.linalg.cond(gram) > 1e12:
            raise ParameterError("W must have full column rank (its synergies are collinear)")
        self.W = w
        self.n = w.shape[1]
        self._wt = np.ascontiguousarray(w.T)
        self._gram = gram
        self._kkt: FloatArray | None = None
        if self.n <= MAX_ENUM:
            self._kkt = self._build_table()
            self._full = np.ascontiguousarray(self._kkt[: self.n])  # m ↦ (WᵀW)⁻¹Wᵀm

    def _build_table(self) -> FloatArray:
        """Stack, for every passive set S, the linear maps m ↦ c_S and m ↦ g_S (2n × d each)."""
        n, g = self.n, self._gram
        blocks = []
        for size in range(n, -1, -1):  # larger passive sets first: the usual answer
            for subset in itertools.combinations(range(n), size):
                s = list(subset)
                c_map = np.zeros((n, self.W.shape[0]))
                if s:
                    c_map[s] = np.linalg.solve(g[np.ix_(s, s)], self._wt[s])
                g_map = g @ c_map - self._wt
                g_map[s] = 0.0  # zero by construction; remove rounding noise
                blocks.append(np.vstack([c_map, g_map]))
        return np.ascontiguousarray(np.vstack(blocks))

    def solve(self, m: FloatArray) -> FloatArray:
        """c* (n,) for one sample m (d,) (the caller checks the shape; NaN/inf raise).

        Fast path: the unconstrained least-squares c when it is already ≥ 0. Otherwise the
        candidate whose [c, g] are all ≥ 0 exactly (plain Python on one list, the cheapest
        check for a handful of numbers); if rounding puts a true zero at −1e-17, a second pass
        accepts −tol; scipy's NNLS is the last resort.
        """
        if self._kkt is None:
            return np.asarray(_scipy_nnls(self.W, m)[0])
        n = self.n
        # the all-passive candidate comes first and has g = 0 by construction: if its
        # unconstrained least-squares c is already ≥ 0 it is the answer (the usual case)
        full = (self._full @ m).tolist()
        if min(full) >= 0.0:
            return np.array(full)
        vals = (self._kkt @ m).tolist()
        width = 2 * n
        for i in range(width, len(vals), width):
            row = vals[i : i + width]
            if min(row) >= 0.0:
                return np.array(row[:n])
        if not np.all(np.isfinite(m)):  # NaN/inf fail every candidate and land here
            raise NonFiniteError("the sample holds NaN/inf")
        tol = _RTOL * (1.0 + max(max(vals), -min(vals)))
        for i in range(0, len(vals), width):
            row = vals[i : i + width]
            if min(row) >= -tol:
                return np.maximum(np.array(row[:n]), 0.0)
        return np.asarray(_scipy_nnls(self.W, m)[0])

    def solve_many(self, M: FloatArray) -> FloatArray:
        """C* (n, k) for the columns of M (d, k)."""
        k_cols = M.shape[1]
        if self._kkt is None:
            return np.column_stack([_scipy_nnls(self.W, M[:, j])[0] for j in range(k_cols)])
        v = (self._kkt @ M).reshape(-1, 2 * self.n, k_cols)  # (subsets, 2n, k)
        tol = _RTOL * (1.0 + np.abs(v).max(axis=(0, 1)))
        ok = (v >= -tol[None, None, :]).all(axis=1)  # (subsets, k)
        first = ok.argmax(axis=0)
        out = np.maximum(v[first, : self.n, np.arange(k_cols)].T, 0.0)
        for j in np.flatnonzero(~ok[first, np.arange(k_cols)]):
            out[:, j] = _scipy_nnls(self.W, M[:, j])[0]
        return np.asarray(out)


def nnls_columns(W: ArrayLike, M: ArrayLike) -> FloatArray:
    """Convenience: exact NNLS activations (n, k) of every column of M (d, k) for W (d, n)."""
    solver = FixedNNLS(W)
    m = np.asarray(M, dtype=float)
    if m.ndim != 2 or m.shape[0] != solver.W.shape[0]:
        raise ShapeError(f"M must be ({solver.W.shape[0]}, k), got {m.shape}")
    return solver.solve_many(m)
