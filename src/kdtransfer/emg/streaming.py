"""The causal EMG envelope as a stateful stream (per sample or per block).

``CausalEnvelope`` keeps the state of every stage of ``kd.emg.envelope(..., causal=True)`` —
running DC estimate, band-pass and notch filter states, the last N−1 rectified samples — so that
feeding a recording in pieces of any size gives exactly the same output as one offline causal
call on the whole recording (tested). Normalisation uses a fixed per-channel reference
(``scale``), e.g. ``AlignedSession.emg_scale`` from the demonstration, since an online system
cannot know the maximum in advance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.signal import lfilter, sosfilt

from kdtransfer.emg.envelope import (
    DC_TAU_S,
    as_emg,
    check_rate,
    dc_weight,
    resolve_filters,
    window_samples,
)
from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray


class CausalEnvelope:
    """Streaming causal envelope of ``n_channels`` EMG channels.

    Args:
        n_channels: number of channels d.
        fs: sampling rate of the raw stream, Hz (required).
        window_s, bandpass, notch: as in ``kd.emg.envelope`` (window in s).
        scale: required; the per-channel divisor (d,) in raw envelope units, e.g.
            ``AlignedSession.emg_scale`` of the demonstration, or None for raw envelope units.
    """

    def __init__(
        self,
        n_channels: int,
        fs: float,
        window_s: float = 0.1,
        *,
        scale: ArrayLike | None,
        bandpass: bool | tuple[float, float] = False,
        notch: bool | float = False,
    ) -> None:
        if int(n_channels) < 1:
            raise ParameterError(f"n_channels must be >= 1, got {n_channels}")
        self.n_channels = int(n_channels)
        self.fs = check_rate(fs)
        self.n_window = window_samples(fs, window_s)
        self._sos, self._ba = resolve_filters(self.fs, bandpass, notch)
        self._a = float(np.exp(-1.0 / (DC_TAU_S * self.fs)))
        if scale is None:
            self.scale = np.ones(self.n_channels)
        else:
            s = np.asarray(scale, dtype=float).reshape(-1)
            if s.shape != (self.n_channels,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
                raise ParameterError(
                    f"scale must be None or ({self.n_channels},) finite values > 0, got shape "
                    f"{s.shape}"
                )
            self.scale = s
        self.reset()

    def reset(self) -> None:
        """Forget all history (the next sample is treated as the first)."""
        d = self.n_channels
        self._dc: FloatArray | None = None  # unnormalised running mean, started at 0
        self._n = 0  # raw samples seen
        self._sos_zi = None if self._sos is None else np.zeros((self._sos.shape[0], d, 2))
        self._ba_zi = None if self._ba is None else np.zeros((d, len(self._ba[1]) - 1))
        self._hist = np.zeros((d, 0))  # last ≤ N−1 rectified samples

    def process(self, raw: ArrayLike) -> FloatArray:
        """Envelope (d, k) of the next k raw samples (d, k), continuing the stream."""
        x = as_emg(raw)
        if x.shape[0] != self.n_channels:
            raise ShapeError(f"raw must have {self.n_channels} channels, got {x.shape[0]}")
        a = self._a
        if self._dc is None:
            self._dc = np.zeros((self.n_channels, 1))
        ema, zf = lfilter([1.0 - a], [1.0, -a], x, axis=1, zi=a * self._dc)
        self._dc = zf / a  # state of y[n] = (1-a) x + a y[n-1] is a·y_last
        dc = ema / dc_weight(a, self._n + np.arange(1, x.shape[1] + 1))
        self._n += x.shape[1]
        y = x - dc
        if self._sos is not None:
            y, self._sos_zi = sosfilt(self._sos, y, axis=1, zi=self._sos_zi)
        if self._ba is not None:
            y, self._ba_zi = lfilter(self._ba[0], self._ba[1], y, axis=1, zi=self._ba_zi)
        rect = np.concatenate([self._hist, np.abs(y)], axis=1)
        n, h = self.n_window, self._hist.shape[1]
        csum = np.concatenate([np.zeros((self.n_channels, 1)), np.cumsum(rect, axis=1)], axis=1)
        end = np.arange(h + 1, rect.shape[1] + 1)
        start = np.maximum(end - n, 0)
        env = (csum[:, end] - csum[:, start]) / (end - start)
        self._hist = rect[:, -(n - 1) :] if n > 1 else np.zeros((self.n_channels, 0))
        return np.asarray(env / self.scale[:, None], dtype=float)

    def update(self, sample: ArrayLike) -> FloatArray:
        """Envelope (d,) after one raw sample (d,).

        Without band-pass/notch this is a direct per-sample recursion (same state and, to
        rounding, same output as :meth:`process`); with filters it delegates to ``process``.
        """
        x = np.asarray(sample, dtype=float).reshape(-1)
        if self._sos is not None or self._ba is not None:
            return self.process(x[:, None])[:, 0]
        if x.shape != (self.n_channels,):
            raise ShapeError(f"sample must have {self.n_channels} channels, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise NonFiniteError("raw sample holds NaN/inf")
        a = self._a
        ema = (1.0 - a) * x if self._dc is None else a * self._dc[:, 0] + (1.0 - a) * x
        self._dc = ema[:, None]
        self._n += 1
        dc = ema / dc_weight(a, self._n)
        window = np.concatenate([self._hist, np.abs(x - dc)[:, None]], axis=1)
        n = self.n_window
        self._hist = window[:, -(n - 1) :] if n > 1 else window[:, :0]
        return np.asarray(window.sum(axis=1) / (window.shape[1] * self.scale), dtype=float)
