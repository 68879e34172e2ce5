"""The common gain of one synergy's main channels: a profile least-squares drift statistic.

Drying or shifted electrodes lower the gain of a group of channels together. For a watched
synergy j its **main channels** are the fewest channels, by decreasing w_ij², that hold
``share`` (0.8) of its unit norm (on the pilot the force synergy's five forearm flexor
channels). With the fitted W fixed, the new envelopes are modelled as

    M ≈ diag(g(γ)) W C,   g_i(γ) = γ for the main channels, 1 for the others,   C ≥ 0,

and the statistic is the profile least-squares estimate

    γ̂ = argmin_γ  min_{C ≥ 0} ‖M − diag(g(γ)) W C‖²_F

found by golden-section search on [``GAMMA_RANGE``] to ``GAMMA_TOL``. One parameter instead of a
gain per channel: the activations are re-fitted for every γ, so a weaker press (C smaller)
does not read as a lower gain, and only the main channels' gain *relative to the rest* of the
synergy's channels and to the other synergies moves γ̂. It is estimated on all samples since
the stream began (up to ``SessionMonitor.drift_window_s``), so its error falls as the session
grows.

Decision law (``SessionMonitor``): flag ``"gain_drift"`` when |γ̂ − 1| > ``gain_tolerance``
(0.2). A false alarm needs the clean session's γ̂ error to exceed the tolerance; a drift of
size δ > tolerance is flagged once the error falls below δ − tolerance. The measured
false-alarm and detection counts are in README ("Re-donning and drift").
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kdtransfer.exceptions import ParameterError, ShapeError
from kdtransfer.synergy.nnls import FixedNNLS

GROUP_SHARE = 0.8
GAMMA_RANGE = (0.3, 2.0)
GAMMA_TOL = 0.005
_GOLD = (np.sqrt(5.0) - 1.0) / 2.0


def main_channels(W: ArrayLike, j: int, share: float = GROUP_SHARE) -> NDArray[np.int64]:
    """Indices of the fewest channels (largest w_ij² first) holding ``share`` of column j's
    squared norm."""
    w = np.asarray(W, dtype=float)
    if w.ndim != 2 or not 0 <= j < w.shape[1]:
        raise ShapeError(f"W must be (d, n) with column {j}, got shape {w.shape}")
    if not 0.0 < share <= 1.0:
        raise ParameterError(f"share must be in (0, 1], got {share}")
    col = w[:, j] ** 2
    order = np.argsort(-col, kind="stable")
    total = float(col.sum()) or 1.0
    k = int(np.searchsorted(np.cumsum(col[order]) / total, share - 1e-12)) + 1
    return np.sort(order[: min(k, w.shape[0])]).astype(np.int64)


def group_gain(W: ArrayLike, M: ArrayLike, channels: ArrayLike) -> float:
    """γ̂, the profile least-squares common gain of ``channels`` (module docstring)."""
    w = np.asarray(W, dtype=float)
    m = np.maximum(np.asarray(M, dtype=float), 0.0)
    if m.ndim != 2 or m.shape[0] != w.shape[0]:
        raise ShapeError(f"M must be ({w.shape[0]}, k), got {m.shape}")
    idx = np.asarray(channels, dtype=np.int64)

    def rss(gamma: float) -> float:
        g = np.ones(w.shape[0])
        g[idx] = gamma
        wg = g[:, None] * w
        return float(np.sum((m - wg @ FixedNNLS(wg).solve_many(m)) ** 2))

    lo, hi = GAMMA_RANGE
    a, b = hi - _GOLD * (hi - lo), lo + _GOLD * (hi - lo)
    fa, fb = rss(a), rss(b)
    while hi - lo > GAMMA_TOL:
        if fa <= fb:
            hi, b, fb = b, a, fa
            a = hi - _GOLD * (hi - lo)
            fa = rss(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + _GOLD * (hi - lo)
            fb = rss(b)
    return float(0.5 * (lo + hi))
