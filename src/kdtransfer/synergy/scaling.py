"""The physical scale of the activation curves: what one unit of ĉ means, at any clock.

NMF fixes the product W C but not how its scale is split between W and C, so eq. (3)'s gain α
(N per unit activation) only means something once the activations are put on a fixed scale.
The paper divides each activation curve by its Euclidean norm over the session matrix,
16 × 939 (ten ~3 s trials on the camera's 30 Hz clock), ĉ = c / ‖c‖₂. That norm grows with
the number of samples K (‖c‖₂ = rms(c) · √K), so the same recording gives a different ĉ at
another clock rate or with more trials, and α = 20 N gives the paper's F̂ range only at K = 939.

Law ``"paper"`` (the default): the paper's unit-norm activation *referred to its 939 samples*,

    ĉ_i = c_i / s_i,   s_i = rms(c_i) · √939 = ‖c_i‖₂ · √(939 / K)

with rms(c) = √(mean_t c(t)²) over the fitted session. rms is a time average, so s_i does not
depend on the clock rate or the number of trials (for trials of the same kind); at K = 939 it
is exactly the paper's ‖c_i‖₂. ĉ is dimensionless, α is in N (per unit ĉ) and F̂ = α ĉ_F in N.

Law ``"max"``: s_i = max_t c_i(t) (ĉ peaks at 1 over the fitted session; also independent of
the sample count, but set by a single sample). Law ``"none"``: s_i = 1 (envelope units of the
normalised EMG, as returned by ``SynergyExtractor``).

The divisors are fixed at fit time and reused for every later session and live stream, so a
new session's activations are on the demonstration's scale.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

PAPER_SAMPLES = 939  # columns of the paper's session matrix M (16 × 939)
SCALING_LAWS = ("paper", "max", "none")


def activation_scale(activations: ArrayLike, law: str = "paper") -> FloatArray:
    """Per-synergy divisors s (n,) of the activation curves C (n, k) under ``law`` (> 0).

    A curve that is zero throughout gets s = 1 (it stays zero rather than becoming NaN).

    Raises:
        ParameterError for an unknown law; ShapeError / NonFiniteError for bad activations.
    """
    c = np.asarray(activations, dtype=float)
    if c.ndim != 2 or c.shape[1] < 1:
        raise ShapeError(f"activations must be (n, k) with k >= 1, got shape {c.shape}")
    if not np.all(np.isfinite(c)):
        raise NonFiniteError("activations must be finite")
    if law == "paper":
        s = np.sqrt(np.mean(c * c, axis=1)) * np.sqrt(PAPER_SAMPLES)
    elif law == "max":
        s = np.max(c, axis=1)
    elif law == "none":
        s = np.ones(c.shape[0])
    else:
        raise ParameterError(f"activation scaling law must be one of {SCALING_LAWS}, got {law!r}")
    return np.where(s > 0, s, 1.0).astype(float)
