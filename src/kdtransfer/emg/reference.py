"""The per-channel EMG reference: what one unit of a normalised envelope means.

Before the factorisation each channel's envelope is divided by a reference amplitude r_i (raw
envelope units, e.g. Myo counts), so that loud electrodes do not dominate NMF (the paper's
inter-channel normalisation). The reference is fixed when the demonstration is fitted and
reused for every later session and live stream (``KinodynamicTransfer.emg_scale_``).

Law ``"rms"`` (``KinodynamicTransfer``'s default):

    r_i = √( (1/K) Σ_t e_i(t)² )      over every sample of the fitted session

a time average. For trials of the same kind it converges as the session grows (its sampling
error falls as 1/√(number of trials)) and it does not depend on the clock the envelopes are
sampled at, so the normalised envelopes — and with them W, C and F̂ — do not move when the
same subject records more trials.

Law ``"max"``: r_i = max_t e_i(t), the paper's normalisation to each channel's peak. A maximum
is an extreme-value statistic: it is set by one sample and only grows with more data, so the
normalised data, W and F̂ change with the number of trials (README gives the pilot's numbers).

A channel whose reference is 0 (dead throughout) gets r_i = 1 and stays 0 rather than NaN.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

CHANNEL_REFERENCES = ("rms", "max")
DEFAULT_CHANNEL_REFERENCE = "rms"


def channel_reference(envelopes: ArrayLike, law: str = DEFAULT_CHANNEL_REFERENCE) -> FloatArray:
    """Per-channel reference amplitudes r (d,) of envelopes (d, k) under ``law`` (all > 0).

    Raises:
        ParameterError for an unknown law or negative envelopes; ShapeError for a shape that
        is not (channels, samples ≥ 1); NonFiniteError for NaN/inf.
    """
    e = np.asarray(envelopes, dtype=float)
    if e.ndim != 2 or e.shape[1] < 1:
        raise ShapeError(f"envelopes must be (channels, samples ≥ 1), got shape {e.shape}")
    if not np.all(np.isfinite(e)):
        raise NonFiniteError("envelopes must be finite to take their reference")
    if np.any(e < 0):
        raise ParameterError(
            f"envelopes must be non-negative (rectified); the smallest is {e.min():.3g}"
        )
    if law == "rms":
        r = np.sqrt(np.mean(e * e, axis=1))
    elif law == "max":
        r = np.max(e, axis=1)
    else:
        raise ParameterError(
            f"channel reference law must be one of {CHANNEL_REFERENCES}, got {law!r}"
        )
    return np.where(r > 0, r, 1.0).astype(float)
