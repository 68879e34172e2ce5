"""The in-memory demonstration: trials of raw EMG, pressure-mat frames and fingertip positions.

Every stream carries its own time stamps (s, from the start of the trial) and its own rate.
Arrays follow the paper's convention for signals: channels × time.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kdtransfer.interface.arrays import FloatArray

N_EMG_CHANNELS = 16  # two Myo armbands: ch 1-8 upper arm, ch 9-16 forearm
MAT_SHAPE = (16, 10)  # Kitronyx MS9717 cells (rows, columns)


@dataclass
class TrialTruth:
    """Ground truth of a synthetic trial (absent for real recordings).

    Attributes:
        t: time stamps of the truth samples, s.
        activations: true synergy activations C, shape (n_synergies, len(t)).
        force: true pressing force F_h, N, shape (len(t),).
        fingertip: true fingertip path in the camera frame, m, shape (3, len(t)).
        fingertip_outliers: indices into the trial's camera frames (``Trial.fingertip_t``)
            that the generator corrupted with a 5-15 cm jump; a tracker should reject them.
        fingertip_dropouts: indices of camera frames lost by the tracker (NaN columns).
        fingertip_surface: the same true path in the surface frame, m, shape (3, len(t)),
            or None.
    """

    t: FloatArray
    activations: FloatArray
    force: FloatArray
    fingertip: FloatArray
    fingertip_outliers: NDArray[np.int64] = field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    fingertip_dropouts: NDArray[np.int64] = field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    fingertip_surface: FloatArray | None = None


@dataclass
class Trial:
    """One demonstration trial.

    Attributes:
        label: "weak" or "strong" (or any user label).
        emg_t: EMG time stamps, s, shape (k_e,).
        emg: raw EMG, shape (16, k_e); Myo int8 counts stored as float.
        mat_t: mat frame time stamps, s, shape (k_m,).
        mat: mat frames, shape (k_m, 16, 10), in newtons per cell after calibration.
        fingertip_t: camera frame time stamps, s, shape (k_f,).
        fingertip: fingertip position in the camera frame, m, shape (3, k_f); NaN columns are
            frames where tracking was lost.
        fingertip_confidence: per-frame confidence, shape (k_f,): 0 none, 1 low, 2 medium/high.
        truth: ground truth for synthetic sessions, else None.
    """

    label: str
    emg_t: FloatArray
    emg: FloatArray
    mat_t: FloatArray
    mat: FloatArray
    fingertip_t: FloatArray
    fingertip: FloatArray
    fingertip_confidence: NDArray[np.int64]
    truth: TrialTruth | None = None

    @property
    def force_t(self) -> FloatArray:
        """Time stamps of the summed mat force, s."""
        return self.mat_t

    @property
    def force(self) -> FloatArray:
        """F_h: the sum of the mat's 16 × 10 cells per frame, N."""
        return np.asarray(self.mat.reshape(self.mat.shape[0], -1).sum(axis=1), dtype=float)


@dataclass
class Demonstration:
    """A recorded (or synthetic) demonstration session.

    Attributes:
        trials: the trials in recording order (the pilot: 5 weak, then 5 strong).
        emg_rate: nominal EMG rate, Hz (Myo: 200; required, no default).
        mat_rate: nominal mat frame rate, Hz.
        camera_rate: nominal camera rate, Hz (Azure Kinect body tracking: 30).
        channel_names: names of the 16 EMG channels.
        meta: free-form metadata (subject, date, generator parameters, ...).
        synergies: ground-truth W, shape (16, n), unit-norm columns, for synthetic sessions.
        force_synergy: index of the true force synergy in ``synergies``, or None.
        mat_cell_pitch: centre-to-centre spacing of the mat cells, m (MS9717: 10 mm).
    """

    trials: list[Trial]
    emg_rate: float  # required: no EMG system's rate is safe to assume
    mat_rate: float = 100.0
    camera_rate: float = 30.0
    channel_names: list[str] = field(
        default_factory=lambda: [f"emg{i + 1}" for i in range(N_EMG_CHANNELS)]
    )
    meta: dict[str, Any] = field(default_factory=dict)
    synergies: FloatArray | None = None
    force_synergy: int | None = None
    mat_cell_pitch: float = 0.010

    @property
    def n_trials(self) -> int:
        return len(self.trials)

    @property
    def labels(self) -> list[str]:
        """The trial labels in recording order."""
        return [trial.label for trial in self.trials]

    @property
    def camera_to_surface(self) -> FloatArray | None:
        """The 4 × 4 camera-to-surface transform from ``meta`` (ground truth), or None."""
        value = self.meta.get("camera_to_surface")
        return None if value is None else np.asarray(value, dtype=float)
