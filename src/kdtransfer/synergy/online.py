"""Live synergy activations for a fixed W: causal envelope + exact NNLS per sample or window.

For each incoming envelope sample m(t) (d,) the activations are

    c(t) = argmin_{c ≥ 0} ||m(t) − W c||²

solved exactly by :class:`~kdtransfer.synergy.nnls.FixedNNLS` (enumerated active sets with
precomputed maps; a few microseconds per sample for n = 3, see ``benchmarks/synergy.py``).
Nothing uses future samples: ``update_raw`` runs the raw sample through a
:class:`~kdtransfer.emg.streaming.CausalEnvelope` first, normalised by the same per-channel
reference as the demonstration (``AlignedSession.emg_scale``), so live activations are on the
scale of the fitted ones. The raw-EMG methods need that reference and the stream's rate:
without ``emg_scale`` the activations are in raw envelope units (65-95× too large for the
pilot's counts) and without ``fs`` the window would be wrong, so they refuse to run unless both
were given. The envelope-sample methods (``update``, ``transform``) take envelopes that are
already normalised.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.emg.streaming import CausalEnvelope
from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.synergy.nnls import FixedNNLS


class OnlineActivation:
    """Causal activations of a fixed synergy matrix W (d, n) from a live stream.

    Args:
        W: synergies (d, n), e.g. ``SynergyExtractor.components_``.
        emg_scale: per-channel normaliser of the envelope (d,), raw envelope units, e.g.
            ``AlignedSession.emg_scale``; required by the raw-EMG methods.
        fs: raw EMG rate, Hz; required by the raw-EMG methods.
        window_s, bandpass, notch: causal envelope options for the raw-EMG methods (s, Hz).
    """

    def __init__(
        self,
        W: ArrayLike,
        *,
        emg_scale: ArrayLike | None = None,
        fs: float | None = None,
        window_s: float = 0.1,
        bandpass: bool | tuple[float, float] = False,
        notch: bool | float = False,
    ) -> None:
        w = np.asarray(W, dtype=float)
        if w.ndim != 2:
            raise ShapeError(f"W must be (d, n), got shape {w.shape}")
        if np.any(w < 0):
            raise ParameterError("W must be non-negative (synergies)")
        self._solver = FixedNNLS(w)
        self.W = self._solver.W
        self.n_channels, self.n_synergies = self.W.shape
        self.envelope: CausalEnvelope | None = None
        if emg_scale is not None and fs is not None:
            self.envelope = CausalEnvelope(
                self.n_channels, fs, window_s, bandpass=bandpass, notch=notch, scale=emg_scale
            )
        elif emg_scale is not None or fs is not None:
            missing = "fs (the raw EMG rate, Hz)" if fs is None else "emg_scale"
            raise ParameterError(
                f"OnlineActivation: raw-EMG use needs both emg_scale and fs; {missing} is missing"
            )
        self.last_: FloatArray = np.zeros(self.n_synergies)

    def reset(self) -> None:
        """Clear the envelope history and the last activation."""
        if self.envelope is not None:
            self.envelope.reset()
        self.last_ = np.zeros(self.n_synergies)

    def update(self, envelope_sample: FloatArray) -> FloatArray:
        """Activations (n,) for one envelope sample (d,) (already normalised).

        This is the hot path: the shape is checked here, NaN/inf are caught by the solver
        (a non-finite sample fails every KKT candidate and is then rejected).
        """
        m = np.asarray(envelope_sample, dtype=float)
        if m.shape != (self.n_channels,):
            raise ShapeError(f"envelope sample must have shape ({self.n_channels},), got {m.shape}")
        self.last_ = self._solver.solve(m)
        return self.last_

    def transform(self, envelopes: ArrayLike) -> FloatArray:
        """Activations (n, k) for a window of envelope samples (d, k)."""
        m = np.asarray(envelopes, dtype=float)
        if m.ndim != 2 or m.shape[0] != self.n_channels:
            raise ShapeError(f"envelopes must be ({self.n_channels}, k), got {m.shape}")
        if not np.all(np.isfinite(m)):
            raise NonFiniteError("envelopes hold NaN/inf")
        c = self._solver.solve_many(m)
        if c.shape[1]:
            self.last_ = c[:, -1].copy()
        return c

    def _raw_envelope(self) -> CausalEnvelope:
        if self.envelope is None:
            raise ParameterError(
                "OnlineActivation was built without emg_scale and fs, so it cannot take raw "
                "EMG: pass emg_scale (the demonstration's per-channel envelope reference, e.g. "
                "AlignedSession.emg_scale) and fs (Hz), or use KinodynamicTransfer."
                "online_activation()"
            )
        return self.envelope

    def update_raw(self, raw_sample: ArrayLike) -> FloatArray:
        """Activations (n,) after one raw EMG sample (d,): causal envelope, then NNLS."""
        return self.update(self._raw_envelope().update(raw_sample))

    def process_raw(self, raw: ArrayLike) -> FloatArray:
        """Activations (n, k) for the next k raw EMG samples (d, k), continuing the stream."""
        return self.transform(self._raw_envelope().process(raw))
