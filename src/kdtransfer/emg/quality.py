"""Per-channel EMG quality checks: saturation at the rails, flat line / lift-off, non-finite.

For each channel of raw EMG (d × k) at ``fs`` Hz (required), in the data's ``units``:

- **saturation**: fraction of samples at or beyond the rails; flagged above ``max_saturation``
  (1 %). With ``units="counts"`` the rails default to the Myo's (−128, 127) counts and a sample
  counts when ``x ≤ lo + rail_margin`` or ``x ≥ hi − rail_margin`` (margin 1 count, so both
  −128/−127 and 126/127 are rail hits). Give ``rails`` (and ``rail_margin``) in the data's units
  for another ADC. Without known rails (volts, mV, µV) the rule is relative: a sample is at a
  rail when it lies within ``1e-6`` of the channel's peak-to-peak range of its own minimum or
  maximum — a clipped channel piles up there, an unclipped one reaches its extremes on a few
  samples only.
- **flat line**: the longest stretch in which the signal's moving standard deviation over
  ``flat_window_s`` seconds stays below a threshold — a lifted or disconnected electrode reads a
  constant (or a tiny quantisation flicker); flagged when it lasts ≥ ``flat_min_s`` seconds,
  and all samples of a quiet window count as flat. The threshold is ``flat_std`` in the data's
  units if given; else 0.5 counts for ``units="counts"`` (a dead Myo input toggling one LSB has
  ≈ 0.43; its baseline noise at rest is 1-2 counts, so relaxed muscles pass); else relative,
  ``flat_fraction`` (5 %) of the median over channels of each channel's standard deviation over
  the recording, which works in any unit and at any gain as long as most channels are alive.
- **non-finite**: count of NaN/inf samples (a real int8 stream has none; they come from
  conversion or gap filling); any is flagged.

The report never raises on bad data; it is how to find out which channel to drop before
``kd.emg.envelope`` (which does reject non-finite input).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import maximum_filter1d, uniform_filter1d

from kdtransfer.emg.envelope import check_rate
from kdtransfer.exceptions import ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

MYO_RAILS = (-128.0, 127.0)  # int8 counts
UNITS = ("counts", "V", "mV", "uV")
COUNTS_FLAT_STD = 0.5  # counts, just above a one-LSB flicker (std 0.43)
RELATIVE_RAIL_TOL = 1e-6  # of the channel's peak-to-peak range


@dataclass(frozen=True)
class ChannelQuality:
    """Quality of one channel (index ``channel``, ``name``)."""

    channel: int
    name: str
    saturation_fraction: float
    longest_flat_s: float
    non_finite: int
    saturated: bool
    flat: bool

    @property
    def ok(self) -> bool:
        return not (self.saturated or self.flat or self.non_finite > 0)

    def problems(self) -> list[str]:
        """Human-readable problems of this channel (empty when ok)."""
        out = []
        if self.non_finite:
            out.append(f"{self.non_finite} non-finite samples")
        if self.saturated:
            out.append(f"saturated on {100 * self.saturation_fraction:.1f}% of samples")
        if self.flat:
            out.append(f"flat for {self.longest_flat_s:.2f} s (electrode lift-off?)")
        return out


@dataclass(frozen=True)
class QualityReport:
    """Per-channel quality of one recording."""

    channels: list[ChannelQuality]

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.channels)

    @property
    def bad_channels(self) -> list[int]:
        return [c.channel for c in self.channels if not c.ok]

    def summary(self) -> str:
        """One line per problem channel, or 'all N channels ok'."""
        lines = [f"{c.name}: " + "; ".join(c.problems()) for c in self.channels if not c.ok]
        return "\n".join(lines) if lines else f"all {len(self.channels)} channels ok"


def channel_quality(
    raw: ArrayLike,
    fs: float,
    *,
    units: str = "counts",
    rails: tuple[float, float] | None = None,
    rail_margin: float | None = None,
    max_saturation: float = 0.01,
    flat_std: float | None = None,
    flat_fraction: float = 0.05,
    flat_window_s: float = 0.25,
    flat_min_s: float = 0.5,
    names: list[str] | None = None,
) -> QualityReport:
    """Check every channel of raw EMG (d, k) sampled at ``fs`` Hz; rules in the module docstring.

    Args:
        raw: raw EMG (d, k) in ``units``.
        fs: sampling rate, Hz (required).
        units: ``"counts"`` (ADC counts; Myo rails by default), ``"V"``, ``"mV"`` or ``"uV"``.
        rails, rail_margin: ADC limits and margin in ``units`` (None: Myo rails and 1 count
            for counts, the relative rule otherwise).
        flat_std: absolute flat-line threshold in ``units`` (None: 0.5 counts, or relative).
        flat_fraction: relative flat-line threshold (fraction of the median channel std).
        flat_window_s, flat_min_s: moving window and minimum flat duration, s.
    """
    x = np.asarray(raw, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] < 1:
        raise ShapeError(f"raw must be (channels, samples), got {x.shape}")
    fs = check_rate(fs)
    if units not in UNITS:
        raise ParameterError(f"units must be one of {UNITS}, got {units!r}")
    if rails is None and units == "counts":
        rails, rail_margin = MYO_RAILS, 1.0 if rail_margin is None else rail_margin
    if rails is not None and not rails[0] < rails[1]:
        raise ParameterError(f"rails must be (low, high) with low < high, got {rails}")
    if not 0.0 < flat_fraction < 1.0:
        raise ParameterError(f"flat_fraction must be in (0, 1), got {flat_fraction}")
    if flat_std is not None and not (np.isfinite(flat_std) and flat_std > 0):
        raise ParameterError(f"flat_std must be None or > 0 in {units}, got {flat_std}")
    for name, value in (("flat_window_s", flat_window_s), ("flat_min_s", flat_min_s)):
        if not (np.isfinite(value) and value > 0):
            raise ParameterError(f"{name} must be a duration > 0 s, got {value}")
    d = x.shape[0]
    names = names or [f"emg{i + 1}" for i in range(d)]
    if len(names) != d:
        raise ShapeError(f"names must have {d} entries, got {len(names)}")
    finite = np.isfinite(x)
    filled = np.where(finite, x, 0.0)
    at_rail = _at_rails(filled, finite, rails, 0.0 if rail_margin is None else rail_margin)
    threshold = _flat_threshold(filled, finite, units, flat_std, flat_fraction)
    win = max(2, round(flat_window_s * fs))
    mean = uniform_filter1d(filled, win, axis=1, mode="nearest")
    var = uniform_filter1d(filled**2, win, axis=1, mode="nearest") - mean**2
    quiet = (np.sqrt(np.maximum(var, 0.0)) < threshold) & finite
    # a quiet window marks every sample it covers (undo the erosion of the moving window)
    quiet = maximum_filter1d(quiet.astype(np.uint8), win, axis=1, mode="constant") > 0
    quiet &= finite
    report = []
    for i in range(d):
        flat_s = _longest_run(quiet[i]) / fs
        sat = float(at_rail[i].mean())
        report.append(
            ChannelQuality(
                channel=i,
                name=names[i],
                saturation_fraction=sat,
                longest_flat_s=flat_s,
                non_finite=int((~finite[i]).sum()),
                saturated=sat > max_saturation,
                flat=flat_s >= flat_min_s,
            )
        )
    return QualityReport(report)


def _at_rails(
    x: FloatArray, finite: NDArray[np.bool_], rails: tuple[float, float] | None, margin: float
) -> NDArray[np.bool_]:
    """Samples at the rails: absolute ``rails`` ± margin, or the relative pile-up rule."""
    if rails is not None:
        return finite & ((x <= rails[0] + margin) | (x >= rails[1] - margin))
    lo = np.where(finite, x, np.inf).min(axis=1, keepdims=True)
    hi = np.where(finite, x, -np.inf).max(axis=1, keepdims=True)
    span = hi - lo
    tol = RELATIVE_RAIL_TOL * np.where(np.isfinite(span), span, 0.0)
    hit = (x <= lo + tol) | (x >= hi - tol)
    return finite & hit & (np.isfinite(span) & (span > 0))


def _flat_threshold(
    x: FloatArray,
    finite: NDArray[np.bool_],
    units: str,
    flat_std: float | None,
    fraction: float,
) -> float:
    """The moving-std threshold below which a window is flat, in the data's units."""
    if flat_std is not None:
        return float(flat_std)
    if units == "counts":
        return COUNTS_FLAT_STD
    stds = [float(np.std(row[ok])) for row, ok in zip(x, finite, strict=True) if ok.sum() > 1]
    ref = float(np.median(stds)) if stds else 0.0
    return fraction * ref if ref > 0 else float(np.finfo(float).tiny)


def _longest_run(mask: NDArray[np.bool_]) -> int:
    """Length of the longest run of True in a 1-D boolean array."""
    if not mask.any():
        return 0
    padded = np.concatenate([[False], mask, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return int((edges[1::2] - edges[::2]).max())
