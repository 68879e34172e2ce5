"""Muscle synergies: NMF extraction with VAF, force-synergy selection, force command, online NNLS.

- :class:`SynergyExtractor` — M ≈ W C with replicates and the VAF rank rule.
- :func:`select_force_synergy` — eq. (2), ``argmax_i F_h c_iᵀ`` (or Pearson).
- :class:`ForceCommand` — eq. (3), F̂ = α c_F with saturation, rate limit and calibration of α.
- :func:`activation_scale` — the clock-independent activation scale α refers to.
- :class:`OnlineActivation` — causal activations for a fixed W, exact NNLS per sample.
"""

from kdtransfer.synergy.extractor import SynergyExtractor, normalise_synergies
from kdtransfer.synergy.force_command import (
    DEFAULT_ALPHA,
    DEFAULT_MAX_FORCE,
    ForceCalibration,
    ForceCommand,
)
from kdtransfer.synergy.nnls import FixedNNLS, nnls_columns
from kdtransfer.synergy.online import OnlineActivation
from kdtransfer.synergy.scaling import PAPER_SAMPLES, SCALING_LAWS, activation_scale
from kdtransfer.synergy.selection import force_synergy_scores, select_force_synergy
from kdtransfer.synergy.vaf import muscle_vaf, vaf

__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_MAX_FORCE",
    "PAPER_SAMPLES",
    "SCALING_LAWS",
    "FixedNNLS",
    "ForceCalibration",
    "ForceCommand",
    "OnlineActivation",
    "SynergyExtractor",
    "activation_scale",
    "force_synergy_scores",
    "muscle_vaf",
    "nnls_columns",
    "normalise_synergies",
    "select_force_synergy",
    "vaf",
]
