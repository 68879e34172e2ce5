"""Online checks of a session against the fitted synergies: VAF monitor and per-channel gain drift.

**Gain model.** Electrodes that dry or shift change each channel's gain: the new session's
normalised envelopes are M ≈ diag(g) W C with the fitted W and unknown gains g (d,) and
activations C ≥ 0. :func:`channel_gains` estimates g by alternating least squares,

    C ← NNLS(diag(g) W, M),   g_i ← Σ_t M_it R_it / Σ_t R_it²  with R = W C,

then g ← g / median(g) (a change common to all channels cannot be told from a weaker
activation, so gains are relative to the median channel), for ``n_iter`` rounds from g = 1.
A channel that the reconstruction leaves at zero keeps g = 1.

**Monitor.** :class:`SessionMonitor` takes the normalised envelope samples of a live stream
(d × k blocks at ``fs`` Hz, e.g. ``CausalEnvelope`` output), keeps the last ``window_s`` seconds
(at most ``MAX_RATE`` = 50 samples a second, taking every j-th sample), and every ``update_s``
seconds, once ``min_s`` seconds are in, computes on that window

- the VAF of the exact NNLS fit on W, flag ``"low_vaf"`` when below ``vaf_floor`` (default
  0.85; the demonstration's own VAF on the pilot is ≈ 0.92-0.97);
- the per-channel gains g, warm-started from the previous estimate (``n_iter`` = 10 rounds an
  update), and the gain of each watched synergy's channels, G_j = Σ_i w_ij² g_i (W has
  unit-norm columns), reported in ``synergy_gains`` (a diagnostic: on short windows a weaker
  press is confounded with a lower gain, so it wanders);
- the drift statistic: for each watched synergy the common gain γ̂_j of its main channels,
  a profile least-squares estimate on every sample since the start (at most
  ``drift_window_s``, kept at ``DRIFT_RATE``), from ``drift_min_s`` on
  (:mod:`kdtransfer.synergy.group_gain`), with its likelihood-ratio statistic Λ_j against
  γ = 1; flag ``"gain_drift"`` when for a watched synergy both |γ̂_j − 1| > ``gain_tolerance``
  (0.2, the effect worth a recalibration) and Λ_j > χ²₁(1 − ``drift_p``) (3.84 at the default
  0.05: the data determine γ̂ well enough to tell it from 1). README ("Re-donning and drift")
  has the measured false-alarm and detection rates. Watch the force synergy (``watch``):
  weakly active synergies have poorly determined gains.

A flag, once raised, stays in ``flags_`` with the time it was first raised
(``flag_times_``); ``state_`` holds the last estimate. The usual remedies: re-donning
(``kd.synergy.find_rotation``) for a low VAF, a short recalibration
(``KinodynamicTransfer.recalibrate``) for gain drift.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.stats import chi2
from threadpoolctl import threadpool_limits

from kdtransfer.emg.envelope import check_rate
from kdtransfer.exceptions import ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.synergy.group_gain import group_gain_test, main_channels
from kdtransfer.synergy.nnls import FixedNNLS
from kdtransfer.synergy.vaf import vaf

MAX_RATE = 50.0  # samples per second kept in the monitor's window
VAF_FLOOR = 0.85
GAIN_TOLERANCE = 0.2
DRIFT_RATE = 25.0  # samples per second kept for the drift statistic
DRIFT_P = 0.05  # significance level of one drift test (χ²₁ threshold 3.84)


def channel_gains(
    W: ArrayLike, M: ArrayLike, n_iter: int = 10, start: ArrayLike | None = None
) -> FloatArray:
    """Per-channel gains g (d,), median 1, with M ≈ diag(g) W C (module docstring), after
    ``n_iter`` rounds from ``start`` (default g = 1)."""
    w = np.asarray(W, dtype=float)
    m = np.asarray(M, dtype=float)
    if m.ndim != 2 or m.shape[0] != w.shape[0]:
        raise ShapeError(f"M must be ({w.shape[0]}, k), got {m.shape}")
    g = np.ones(w.shape[0]) if start is None else np.asarray(start, dtype=float).copy()
    with threadpool_limits(1):  # small products: BLAS threads only stall on a busy machine
        return _alternate(w, m, g, int(n_iter))


def _alternate(w: FloatArray, m: FloatArray, g: FloatArray, n_iter: int) -> FloatArray:
    for _ in range(n_iter):
        c = FixedNNLS(g[:, None] * w).solve_many(m)
        r = w @ c
        rr = np.sum(r * r, axis=1)
        live = rr > 1e-12 * max(float(rr.max()), 1e-300)
        g = np.where(live, np.sum(m * r, axis=1) / np.where(live, rr, 1.0), 1.0)
        med = float(np.median(g[live])) if live.any() else 1.0
        g = g / (med if med > 0 else 1.0)
    return np.asarray(g, dtype=float)


@dataclass(frozen=True)
class MonitorState:
    """One estimate of :class:`SessionMonitor` (t: stream time of its last sample, s)."""

    t: float
    vaf: float
    gains: FloatArray
    flags: tuple[str, ...]
    synergy_gains: FloatArray | None = None
    group_gains: FloatArray | None = None  # γ̂ per synergy (NaN: not watched or not yet)
    drift_statistics: FloatArray | None = None  # Λ per synergy (NaN: not watched or not yet)


class SessionMonitor:
    """Residual/VAF monitor and per-channel gain-drift estimate of a live session.

    Args:
        W: fitted synergies (d, n).
        fs: rate of the envelope samples given to :meth:`update`, Hz.
        window_s: length of the analysed window, s. update_s: period of the estimates, s.
        min_s: data needed before the first estimate, s.
        vaf_floor: VAF below which ``"low_vaf"`` is raised.
        gain_tolerance: relative gain change above which ``"gain_drift"`` is raised.
        watch: synergy indices whose channel gain is checked (None: all).
        drift_window_s: longest stretch of stream the drift statistic uses, s.
        drift_min_s: stream needed before the drift statistic is computed, s.
        drift_p: significance level of the drift test (threshold χ²₁(1 − drift_p) on Λ).
    """

    def __init__(
        self,
        W: ArrayLike,
        *,
        fs: float,
        window_s: float = 5.0,
        update_s: float = 1.0,
        min_s: float = 3.0,
        vaf_floor: float = VAF_FLOOR,
        gain_tolerance: float = GAIN_TOLERANCE,
        watch: int | list[int] | None = None,
        drift_window_s: float = 30.0,
        drift_min_s: float = 6.0,
        drift_p: float = DRIFT_P,
    ) -> None:
        self.W = np.asarray(W, dtype=float)
        n = self.W.shape[1]
        idx = list(range(n)) if watch is None else ([watch] if isinstance(watch, int) else watch)
        if not idx or any(not 0 <= int(i) < n for i in idx):
            raise ParameterError(f"watch must be synergy indices in [0, {n - 1}], got {watch}")
        self.watch = [int(i) for i in idx]
        self._solver = FixedNNLS(self.W)
        self.fs = check_rate(fs)
        durations = (
            ("window_s", window_s),
            ("update_s", update_s),
            ("min_s", min_s),
            ("drift_window_s", drift_window_s),
            ("drift_min_s", drift_min_s),
        )
        for name, v in durations:
            if not (np.isfinite(v) and v > 0):
                raise ParameterError(f"{name} must be a duration > 0 s, got {v}")
        if min_s > window_s:
            raise ParameterError(f"min_s ({min_s} s) must not exceed window_s ({window_s} s)")
        if not 0.0 < vaf_floor < 1.0:
            raise ParameterError(f"vaf_floor must be in (0, 1), got {vaf_floor}")
        if not 0.0 < gain_tolerance < 1.0:
            raise ParameterError(f"gain_tolerance must be in (0, 1), got {gain_tolerance}")
        self.stride = max(1, int(np.ceil(self.fs / MAX_RATE)))
        rate = self.fs / self.stride
        self.window = max(2, round(window_s * rate))
        self.update_every = max(1, round(update_s * rate))
        self.min_samples = max(2, round(min_s * rate))
        self.drift_stride = max(1, int(np.ceil(self.fs / DRIFT_RATE)))
        drift_rate = self.fs / self.drift_stride
        self.drift_window = max(2, round(drift_window_s * drift_rate))
        self.drift_min = max(2, round(drift_min_s * drift_rate))
        self._groups = {j: main_channels(self.W, j) for j in self.watch}
        self.vaf_floor = float(vaf_floor)
        self.gain_tolerance = float(gain_tolerance)
        if not (np.isfinite(drift_p) and 0.0 < drift_p < 1.0):
            raise ParameterError(f"drift_p must be a probability in (0, 1), got {drift_p}")
        self.drift_p = float(drift_p)
        self.drift_threshold = float(chi2.isf(self.drift_p, 1))
        self.reset()

    def reset(self) -> None:
        """Forget the stream, the estimates and the flags."""
        d = self.W.shape[0]
        self._buf = np.zeros((d, 0))
        self._drift_buf = np.zeros((d, 0))
        self._seen = 0  # samples received
        self._since = 0  # kept samples since the last estimate
        self.state_: MonitorState | None = None
        self.flags_: set[str] = set()
        self.flag_times_: dict[str, float] = {}
        self.history_: list[MonitorState] = []
        self._gains = np.ones(self.W.shape[0])

    def update(self, envelopes: ArrayLike) -> MonitorState | None:
        """Feed normalised envelope samples (d, k); returns a new estimate when one is due."""
        m = np.asarray(envelopes, dtype=float)
        if m.ndim == 1:
            m = m[:, None]
        if m.ndim != 2 or m.shape[0] != self.W.shape[0]:
            raise ShapeError(f"envelopes must be ({self.W.shape[0]}, k), got {m.shape}")
        first = (-self._seen) % self.stride  # keep every stride-th sample of the stream
        kept = m[:, first :: self.stride]
        first_d = (-self._seen) % self.drift_stride
        self._drift_buf = np.concatenate(
            [self._drift_buf, m[:, first_d :: self.drift_stride]], axis=1
        )[:, -self.drift_window :]
        self._seen += m.shape[1]
        self._buf = np.concatenate([self._buf, kept], axis=1)[:, -self.window :]
        self._since += kept.shape[1]
        if self._buf.shape[1] < self.min_samples or self._since < self.update_every:
            return None
        self._since = 0
        return self._estimate(self._seen / self.fs)

    def _estimate(self, t: float) -> MonitorState:
        m = np.maximum(self._buf, 0.0)
        with threadpool_limits(1):
            v = vaf(m, self.W @ self._solver.solve_many(m))
        g = channel_gains(self.W, m, 10, self._gains)
        self._gains = g
        groups = (self.W**2).T @ g
        gamma = np.full(self.W.shape[1], np.nan)
        stat = np.full(self.W.shape[1], np.nan)
        if self._drift_buf.shape[1] >= self.drift_min:
            drift = np.maximum(self._drift_buf, 0.0)
            with threadpool_limits(1):
                for j, ch in self._groups.items():
                    test = group_gain_test(self.W, drift, ch)
                    gamma[j], stat[j] = test.gamma, test.statistic
        flags = []
        if v < self.vaf_floor:
            flags.append("low_vaf")
        off = np.abs(gamma[self.watch] - 1.0) > self.gain_tolerance
        if np.any(off & (stat[self.watch] > self.drift_threshold)):
            flags.append("gain_drift")
        for f in flags:
            if f not in self.flags_:
                self.flags_.add(f)
                self.flag_times_[f] = t
        self.state_ = MonitorState(
            t=t,
            vaf=float(v),
            gains=g,
            flags=tuple(flags),
            synergy_gains=groups,
            group_gains=gamma,
            drift_statistics=stat,
        )
        self.history_.append(self.state_)
        return self.state_
