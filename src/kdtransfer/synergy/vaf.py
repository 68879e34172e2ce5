"""Variance accounted for (VAF), the usual goodness of fit of a synergy decomposition.

For non-negative data M (d × k) and its reconstruction R = W C, the (uncentred) VAF is

    VAF = 1 − ||M − R||²_F / ||M||²_F

and the per-muscle VAF of channel i is ``1 − Σ_t (M_it − R_it)² / Σ_t M_it²`` (1 for an
all-zero channel reproduced exactly, 0 if an all-zero channel is not). Being uncentred, VAF
credits a model for reproducing each channel's mean level; with envelopes that sit on a
baseline even one synergy can score high, which is why the whole curve over n matters.

The centred VAF (R²) measures the residual against each channel's variation about its own
mean instead, ``1 − ||M − R||²_F / ||M − m̄||²_F`` with m̄ the per-channel time mean, so a
model gets no credit for the baseline alone.
"""

from __future__ import annotations

import numpy as np

from kdtransfer.interface.arrays import FloatArray


def vaf(M: FloatArray, R: FloatArray) -> float:
    """Global uncentred VAF of the reconstruction R of M (same shape)."""
    total = float(np.sum(M * M))
    if total == 0.0:
        return 1.0 if not np.any(R) else 0.0
    return 1.0 - float(np.sum((M - R) ** 2)) / total


def muscle_vaf(M: FloatArray, R: FloatArray) -> FloatArray:
    """Per-channel (row) uncentred VAF, shape (d,)."""
    total = np.sum(M * M, axis=1)
    resid = np.sum((M - R) ** 2, axis=1)
    out = np.where(total > 0, 1.0 - resid / np.where(total > 0, total, 1.0), 0.0)
    out[(total == 0) & (resid == 0)] = 1.0
    return np.asarray(out, dtype=float)


def centred_vaf(M: FloatArray, R: FloatArray) -> float:
    """Global centred VAF (R²) of the reconstruction R of M: residual over the variance of
    each channel about its time mean (1 for a perfect fit; can be < 0)."""
    centred = M - M.mean(axis=1, keepdims=True)
    total = float(np.sum(centred * centred))
    resid = float(np.sum((M - R) ** 2))
    if total == 0.0:
        return 1.0 if resid == 0.0 else 0.0
    return 1.0 - resid / total
