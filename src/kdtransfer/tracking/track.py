"""Outputs of the fingertip filter: one :class:`FilterStep` per frame online, a
:class:`FingertipTrack` for a whole trial offline."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from kdtransfer.interface.arrays import FloatArray


class FrameStatus(enum.IntEnum):
    """What the filter did with one camera frame."""

    MISSING = 0  # no usable measurement (NaN column or confidence 0): the filter coasted
    ACCEPTED = 1  # the measurement passed the gate and updated the state
    REJECTED = 2  # the measurement failed the Mahalanobis gate (an outlier): the filter coasted
    UNTRACKED = 3  # no confirmed track yet (start, or after the track was lost): no estimate


@dataclass(frozen=True)
class FilterStep:
    """The filter's estimate after one frame (online use).

    Attributes:
        t: frame time, s.
        position: estimated fingertip position, camera frame, m, (3,); NaN when not ``valid``.
        velocity: estimated velocity, m/s, (3,); NaN when not ``valid``.
        position_cov: covariance of ``position``, m², (3, 3); NaN when not ``valid``.
        status: what happened to this frame's measurement.
        mahalanobis: ``sqrt(yᵀ S⁻¹ y)`` of the innovation (NaN without a measurement or track).
        coast_time: time since the last accepted measurement, s (0 on an accepted frame).
        stale: ``coast_time > coast_budget``: the estimate is an extrapolation past its budget.
        valid: a track exists (confirmed and not lost), so ``position`` is an estimate.
    """

    t: float
    position: FloatArray
    velocity: FloatArray
    position_cov: FloatArray
    status: FrameStatus
    mahalanobis: float
    coast_time: float
    stale: bool
    valid: bool


@dataclass(frozen=True)
class FingertipTrack:
    """The filtered fingertip path of one trial (offline use); arrays are channels × time.

    Attributes:
        t: frame times, s, (k,).
        position: best estimate, camera frame, m, (3, k): RTS-smoothed if ``smoothed`` else the
            forward filter; NaN columns where ``valid`` is False.
        velocity: best velocity estimate, m/s, (3, k).
        position_std: per-axis standard deviation of ``position``, m, (3, k).
        filtered_position: the causal forward-filter estimate, m, (3, k) (what online use gives).
        filtered_velocity: forward-filter velocity, m/s, (3, k).
        status: :class:`FrameStatus` code per frame, (k,).
        mahalanobis: innovation distance per frame (NaN without a measurement), (k,).
        coast_time: time since the last accepted measurement, s, (k,).
        stale: ``coast_time > coast_budget``, (k,).
        valid: a track exists at this frame, (k,).
        smoothed: whether ``position`` is the RTS smoother's output.
        coast_budget: the budget used for ``stale``, s.
    """

    t: FloatArray
    position: FloatArray
    velocity: FloatArray
    position_std: FloatArray
    filtered_position: FloatArray
    filtered_velocity: FloatArray
    status: NDArray[np.int8]
    mahalanobis: FloatArray
    coast_time: FloatArray
    stale: NDArray[np.bool_]
    valid: NDArray[np.bool_]
    smoothed: bool
    coast_budget: float

    @property
    def accepted(self) -> NDArray[np.bool_]:
        """Frames whose measurement updated the state."""
        return self.status == FrameStatus.ACCEPTED

    @property
    def rejected(self) -> NDArray[np.bool_]:
        """Frames whose measurement was gated out as an outlier."""
        return self.status == FrameStatus.REJECTED

    @property
    def missing(self) -> NDArray[np.bool_]:
        """Frames without a usable measurement."""
        return self.status == FrameStatus.MISSING

    @property
    def rejected_indices(self) -> NDArray[np.int64]:
        """Indices of the rejected frames."""
        return np.flatnonzero(self.rejected)

    def __len__(self) -> int:
        return int(self.t.shape[0])
