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

Test (:func:`group_gain_test`). With RSS(γ) the profile residual sum of squares, the
likelihood-ratio statistic of Gaussian residuals against "no drift" (γ = 1) is

    Λ = n_eff · ln(RSS(1) / RSS(γ̂)),   n_eff = N (1 − ρ) / (1 + ρ)

(Wilks: Λ ~ χ²₁ under γ = 1), N = d · k residual entries and ρ their pooled lag-1
autocorrelation: the envelopes are moving averages, so neighbouring residuals are not
independent, and n_eff is the effective sample size of an AR(1) sequence (Bartlett). The noise
level is the session's own residual RSS(γ̂) / N — whatever the fixed W does not explain,
misfit included — so Λ is small when the samples carry little information on γ (a window of
weak presses, where the main channels are barely active).

Decision law (``SessionMonitor``): flag ``"gain_drift"`` when |γ̂ − 1| > ``gain_tolerance``
(0.2, the effect size) and Λ > χ²₁(1 − p) (significance, p = 0.05). A false alarm needs the
clean session's γ̂ error to exceed the tolerance; a drift of size δ > tolerance is flagged
once the error falls below δ − tolerance and Λ has passed its threshold. The measured
false-alarm and detection rates are in README ("Re-donning and drift";
``python -m benchmarks.drift_flag``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kdtransfer.exceptions import ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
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


@dataclass(frozen=True)
class GainTest:
    """The drift test of one channel group (module docstring, "Test").

    gamma: γ̂.  statistic: Λ = n_eff · ln(RSS(1) / RSS(γ̂)).  n_eff: effective number of
    independent residual samples.  rho: pooled lag-1 autocorrelation of the residual at γ̂.
    """

    gamma: float
    statistic: float
    n_eff: float
    rho: float


def group_gain(W: ArrayLike, M: ArrayLike, channels: ArrayLike) -> float:
    """γ̂, the profile least-squares common gain of ``channels`` (module docstring)."""
    w, m, idx = _inputs(W, M, channels)
    return _search(lambda gamma: float(np.sum(_residual(w, m, idx, gamma) ** 2)))


def group_gain_test(W: ArrayLike, M: ArrayLike, channels: ArrayLike) -> GainTest:
    """γ̂ and its likelihood-ratio statistic Λ against γ = 1 (module docstring, "Test")."""
    w, m, idx = _inputs(W, M, channels)
    gamma = _search(lambda g: float(np.sum(_residual(w, m, idx, g) ** 2)))
    r = _residual(w, m, idx, gamma)
    rss1 = float(np.sum(r * r))
    rss0 = float(np.sum(_residual(w, m, idx, 1.0) ** 2))
    lag = float(np.sum(r[:, 1:] * r[:, :-1]))
    rho = float(np.clip(lag / rss1, 0.0, 0.999)) if rss1 > 0 else 0.0
    n_eff = r.size * (1.0 - rho) / (1.0 + rho)
    stat = n_eff * float(np.log(rss0 / rss1)) if rss1 > 0 and rss0 > rss1 else 0.0
    return GainTest(gamma=gamma, statistic=stat, n_eff=float(n_eff), rho=rho)


def _inputs(
    W: ArrayLike, M: ArrayLike, channels: ArrayLike
) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    w = np.asarray(W, dtype=float)
    m = np.maximum(np.asarray(M, dtype=float), 0.0)
    if m.ndim != 2 or m.shape[0] != w.shape[0]:
        raise ShapeError(f"M must be ({w.shape[0]}, k), got {m.shape}")
    return w, m, np.asarray(channels, dtype=np.int64)


def _residual(w: FloatArray, m: FloatArray, idx: NDArray[np.int64], gamma: float) -> FloatArray:
    """M − diag(g(γ)) W C with C ≥ 0 the exact NNLS activations for that gain."""
    g = np.ones(w.shape[0])
    g[idx] = gamma
    wg = g[:, None] * w
    return np.asarray(m - wg @ FixedNNLS(wg).solve_many(m))


def _search(rss: Callable[[float], float]) -> float:
    """Golden-section minimum of ``rss`` on ``GAMMA_RANGE`` to ``GAMMA_TOL``."""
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
