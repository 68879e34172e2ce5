"""Muscle synergies: NMF extraction with VAF, force-synergy selection, force command, online NNLS.

- :class:`SynergyExtractor` — M ≈ W C with replicates, VAF curves and a rank rule
  (:mod:`~kdtransfer.synergy.rank_rules`).
- :func:`select_force_synergy` — eq. (2), ``argmax_i F_h c_iᵀ`` (or Pearson).
- :class:`ForceCommand` — eq. (3), F̂ = α c_F with saturation, rate limit and calibration of α.
- :func:`activation_scale` — the clock-independent activation scale α refers to.
- :class:`OnlineActivation` — causal activations for a fixed W, exact NNLS per sample.
- :func:`find_rotation`, :class:`SessionMonitor`, :func:`group_gain` — re-donning (armband
  rotation) and online VAF / gain-drift checks of a new session against the fitted W.
"""

from kdtransfer.synergy.donning import DonningError, RotationReport, find_rotation, rotation_order
from kdtransfer.synergy.extractor import SynergyExtractor, normalise_synergies
from kdtransfer.synergy.force_command import (
    DEFAULT_ALPHA,
    DEFAULT_MAX_FORCE,
    ForceCalibration,
    ForceCommand,
)
from kdtransfer.synergy.group_gain import GainTest, group_gain, group_gain_test, main_channels
from kdtransfer.synergy.monitor import MonitorState, SessionMonitor, channel_gains
from kdtransfer.synergy.nnls import FixedNNLS, nnls_columns
from kdtransfer.synergy.online import OnlineActivation
from kdtransfer.synergy.rank_rules import DEFAULT_RANK_RULE, RANK_RULES, RankRule
from kdtransfer.synergy.scaling import PAPER_SAMPLES, SCALING_LAWS, activation_scale
from kdtransfer.synergy.selection import force_synergy_scores, select_force_synergy
from kdtransfer.synergy.vaf import centred_vaf, muscle_vaf, vaf

__all__ = [
    "DEFAULT_ALPHA",
    "DEFAULT_MAX_FORCE",
    "DEFAULT_RANK_RULE",
    "PAPER_SAMPLES",
    "RANK_RULES",
    "SCALING_LAWS",
    "DonningError",
    "FixedNNLS",
    "ForceCalibration",
    "ForceCommand",
    "GainTest",
    "MonitorState",
    "OnlineActivation",
    "RankRule",
    "RotationReport",
    "SessionMonitor",
    "SynergyExtractor",
    "activation_scale",
    "centred_vaf",
    "channel_gains",
    "find_rotation",
    "force_synergy_scores",
    "group_gain",
    "group_gain_test",
    "main_channels",
    "muscle_vaf",
    "nnls_columns",
    "normalise_synergies",
    "rotation_order",
    "select_force_synergy",
    "vaf",
]
