"""sEMG processing: the linear envelope (offline, causal, streaming), the per-channel reference
and channel quality checks."""

from kdtransfer.emg.envelope import (
    DEFAULT_BANDPASS_HZ,
    DEFAULT_NOTCH_HZ,
    envelope,
    normalize_channels,
)
from kdtransfer.emg.quality import MYO_RAILS, ChannelQuality, QualityReport, channel_quality
from kdtransfer.emg.reference import (
    CHANNEL_REFERENCES,
    DEFAULT_CHANNEL_REFERENCE,
    channel_reference,
)
from kdtransfer.emg.streaming import CausalEnvelope

__all__ = [
    "CHANNEL_REFERENCES",
    "DEFAULT_BANDPASS_HZ",
    "DEFAULT_CHANNEL_REFERENCE",
    "DEFAULT_NOTCH_HZ",
    "MYO_RAILS",
    "CausalEnvelope",
    "ChannelQuality",
    "QualityReport",
    "channel_quality",
    "channel_reference",
    "envelope",
    "normalize_channels",
]
