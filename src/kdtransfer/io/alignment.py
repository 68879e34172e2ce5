"""Trial alignment: every stream of every trial resampled to one clock and concatenated.

This is the paper's data preparation (Sec. III): the EMG is turned into its moving-average
envelope, the mat's force F_h is the sum of its 16 × 10 calibrated cells, the fingertip track is
(optionally) filtered; then every stream is resampled to a common clock per trial and the trials
are concatenated in recording order — the paper's M (16 × 939), F_h (1 × 939) and p for 10 trials.

Clock of trial j: the span where all three streams have data, ``[max first stamps, min last
stamps]``, sampled at ``rate`` Hz (default: the session's camera rate, 30 Hz, ~94 samples for a
3.1 s trial) or with exactly ``n_samples`` points (the paper's "same length" variant).

Resampling: linear interpolation of each stream's own time stamps. The EMG envelope is computed
at the EMG rate *before* resampling (the moving average is the anti-alias filter) and normalised
per channel by one reference for the whole session (default: the channel's maximum envelope over
all trials), so weak trials stay weaker than strong ones. Fingertip columns that are NaN
(dropouts) are skipped by the interpolation; pass ``fingertip_filter`` (e.g. a wrapper around
``kd.tracking.FingertipFilter``) to reject outliers and smooth jitter before resampling.

Usage::

    aligned = kd.io.align_session(session)            # 30 Hz common clock
    ext = kd.synergy.SynergyExtractor().fit(aligned.M)
    i = kd.synergy.select_force_synergy(ext.activations_, aligned.force)
    weak = aligned.select(aligned.trials_labelled("weak"))
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kdtransfer.datasets.session import Demonstration, Trial
from kdtransfer.emg.envelope import envelope, normalize_channels
from kdtransfer.exceptions import ParameterError, SessionFormatError
from kdtransfer.interface.arrays import FloatArray

FingertipFilter = Callable[[FloatArray, FloatArray, NDArray[np.int64]], FloatArray]
"""``f(t, xyz, confidence) -> xyz_filtered``: camera-frame (3, k_f) in, (3, k_f) finite out."""


@dataclass
class AlignedSession:
    """A session on a common clock, trials concatenated (K samples in all).

    Attributes:
        M: EMG envelopes, (16, K), normalised per channel by ``emg_scale`` (non-negative).
        force: F_h, the summed mat force, N, (K,).
        fingertip: fingertip position in the camera frame, m, (3, K).
        fingertip_valid: (K,) True where a tracked camera frame lies within one camera period.
        t: time from the start of its trial, s, (K,).
        trial_index: the trial each sample belongs to, (K,).
        boundaries: (n_trials + 1,) offsets, trial j is ``slice(boundaries[j], boundaries[j+1])``.
        labels: per-trial labels ("weak", "strong", ...).
        emg_scale: (16,) per-channel divisor applied to the envelopes (raw envelope units).
        truth_force, truth_activations, truth_fingertip: ground truth on the same clock for
            synthetic sessions (N; (n, K) in ``Demonstration.synergies`` space; (3, K) camera
            frame), else None.
    """

    M: FloatArray
    force: FloatArray
    fingertip: FloatArray
    fingertip_valid: NDArray[np.bool_]
    t: FloatArray
    trial_index: NDArray[np.int64]
    boundaries: NDArray[np.int64]
    labels: list[str]
    emg_scale: FloatArray
    truth_force: FloatArray | None = None
    truth_activations: FloatArray | None = None
    truth_fingertip: FloatArray | None = None

    @property
    def n_trials(self) -> int:
        return len(self.labels)

    @property
    def n_samples(self) -> int:
        return int(self.t.size)

    def trial_slice(self, j: int) -> slice:
        """The columns of trial ``j``."""
        if not 0 <= j < self.n_trials:
            raise ParameterError(f"trial index must be in [0, {self.n_trials - 1}], got {j}")
        return slice(int(self.boundaries[j]), int(self.boundaries[j + 1]))

    def trials_labelled(self, label: str) -> list[int]:
        """Indices of the trials with ``label``."""
        return [j for j, lab in enumerate(self.labels) if lab == label]

    def select(self, trials: Sequence[int]) -> AlignedSession:
        """A new AlignedSession with only ``trials`` (in the given order), re-indexed 0..."""
        cols = [np.arange(self.trial_slice(j).start, self.trial_slice(j).stop) for j in trials]
        idx = np.concatenate(cols) if cols else np.zeros(0, dtype=np.int64)
        lengths = [c.size for c in cols]

        def take(a: FloatArray | None) -> FloatArray | None:
            return None if a is None else a[..., idx]

        return replace(
            self,
            M=self.M[:, idx],
            force=self.force[idx],
            fingertip=self.fingertip[:, idx],
            fingertip_valid=self.fingertip_valid[idx],
            t=self.t[idx],
            trial_index=np.repeat(np.arange(len(trials)), lengths),
            boundaries=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
            labels=[self.labels[j] for j in trials],
            truth_force=take(self.truth_force),
            truth_activations=take(self.truth_activations),
            truth_fingertip=take(self.truth_fingertip),
        )


def align_session(
    session: Demonstration,
    rate: float | None = None,
    n_samples: int | None = None,
    window_s: float = 0.1,
    *,
    normalize: str | ArrayLike | None = "max",
    envelope_options: dict[str, Any] | None = None,
    fingertip_filter: FingertipFilter | None = None,
) -> AlignedSession:
    """Resample every stream of every trial to a common clock and concatenate the trials.

    Args:
        session: the demonstration (``kd.datasets.pilot_session`` or ``kd.io.load_session``).
        rate: common clock rate, Hz; default the session's ``camera_rate``. Exclusive with
            ``n_samples``.
        n_samples: resample each trial to exactly this many samples instead (≥ 2).
        window_s: EMG moving-average window, s.
        normalize: session-wide per-channel EMG normalisation: "max" (the channel's maximum
            envelope over all trials), None, or a (16,) reference amplitude in raw envelope units.
        envelope_options: extra keyword arguments for ``kd.emg.envelope`` (bandpass, notch).
        fingertip_filter: optional ``f(t, xyz, confidence) -> xyz`` applied per trial to the
            camera-frame track before resampling (must return finite values).

    Returns:
        AlignedSession (see its attributes).

    Raises:
        ParameterError for bad options; SessionFormatError if a trial has no common time span.
    """
    if not session.trials:
        raise ParameterError("session has no trials")
    if rate is not None and n_samples is not None:
        raise ParameterError("give either rate or n_samples, not both")
    if n_samples is not None and n_samples < 2:
        raise ParameterError(f"n_samples must be >= 2, got {n_samples}")
    clock_rate = float(session.camera_rate if rate is None else rate)
    if not np.isfinite(clock_rate) or clock_rate <= 0:
        raise ParameterError(f"rate must be a positive rate in Hz, got {rate}")
    opts = dict(envelope_options or {})
    opts.pop("normalize", None)

    envs = [
        envelope(tr.emg, session.emg_rate, window_s, normalize=None, **opts)
        for tr in session.trials
    ]
    if isinstance(normalize, str):
        if normalize != "max":
            raise ParameterError(
                f"normalize must be 'max', None or a (16,) array, got {normalize!r}"
            )
        ref = np.max([e.max(axis=1) for e in envs], axis=0)
    else:
        ref = normalize  # None or per-channel reference amplitudes (checked when applied)
    pieces = []
    for j, (tr, env) in enumerate(zip(session.trials, envs, strict=True)):
        t = _trial_clock(j, tr, clock_rate, n_samples)
        pieces.append(_resample_trial(tr, env, t, session.camera_rate, fingertip_filter))
    m_raw = np.concatenate([p["M"] for p in pieces], axis=1)
    m, scale = normalize_channels(m_raw, None if ref is None else np.asarray(ref, dtype=float))
    lengths = [p["t"].size for p in pieces]
    has_truth = all(tr.truth is not None for tr in session.trials)

    def cat(key: str) -> FloatArray:
        return np.concatenate([p[key] for p in pieces], axis=-1)

    return AlignedSession(
        M=np.maximum(m, 0.0),
        force=cat("force"),
        fingertip=cat("fingertip"),
        fingertip_valid=cat("valid").astype(bool),
        t=cat("t"),
        trial_index=np.repeat(np.arange(len(pieces)), lengths).astype(np.int64),
        boundaries=np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64),
        labels=[tr.label for tr in session.trials],
        emg_scale=scale,
        truth_force=cat("truth_force") if has_truth else None,
        truth_activations=cat("truth_activations") if has_truth else None,
        truth_fingertip=cat("truth_fingertip") if has_truth else None,
    )


def _trial_clock(j: int, tr: Trial, rate: float, n_samples: int | None) -> FloatArray:
    """The common clock of one trial over the span all its streams cover."""
    firsts = [tr.emg_t[0], tr.mat_t[0], tr.fingertip_t[0]]
    lasts = [tr.emg_t[-1], tr.mat_t[-1], tr.fingertip_t[-1]]
    t0, t1 = float(max(firsts)), float(min(lasts))
    if not t1 > t0:
        raise SessionFormatError(
            f"trial {j}: the EMG, mat and fingertip streams share no time span "
            f"(latest start {t0:.4f} s, earliest end {t1:.4f} s)"
        )
    if n_samples is not None:
        return np.linspace(t0, t1, n_samples)
    return t0 + np.arange(int(np.floor((t1 - t0) * rate + 1e-9)) + 1) / rate


def _resample_trial(
    tr: Trial,
    env: FloatArray,
    t: FloatArray,
    camera_rate: float,
    fingertip_filter: FingertipFilter | None,
) -> dict[str, FloatArray | NDArray[np.bool_]]:
    out: dict[str, FloatArray | NDArray[np.bool_]] = {
        "t": t,
        "M": np.vstack([np.interp(t, tr.emg_t, ch) for ch in env]),
        "force": np.interp(t, tr.mat_t, tr.force),
    }
    xyz = np.asarray(tr.fingertip, dtype=float)
    tracked = np.all(np.isfinite(xyz), axis=0)
    if fingertip_filter is not None:
        xyz = np.asarray(fingertip_filter(tr.fingertip_t, xyz, tr.fingertip_confidence), float)
        if xyz.shape != tr.fingertip.shape or not np.all(np.isfinite(xyz)):
            raise ParameterError("fingertip_filter must return a finite array of shape (3, k_f)")
        use = np.ones(xyz.shape[1], dtype=bool)
    else:
        use = tracked
    if not np.any(use):
        out["fingertip"] = np.full((3, t.size), np.nan)
    else:
        ft = tr.fingertip_t[use]
        out["fingertip"] = np.vstack([np.interp(t, ft, xyz[i, use]) for i in range(3)])
    tracked_t = tr.fingertip_t[tracked]
    if tracked_t.size:
        i = np.searchsorted(tracked_t, t)
        last = tracked_t.size - 1
        before = tracked_t[np.clip(i - 1, 0, last)]
        after = tracked_t[np.clip(i, 0, last)]
        near = np.minimum(np.abs(t - before), np.abs(after - t))
        out["valid"] = near <= 1.0 / camera_rate + 1e-9
    else:
        out["valid"] = np.zeros(t.size, dtype=bool)
    if tr.truth is not None:
        tt = tr.truth.t
        out["truth_force"] = np.interp(t, tt, tr.truth.force)
        out["truth_activations"] = np.vstack([np.interp(t, tt, c) for c in tr.truth.activations])
        out["truth_fingertip"] = np.vstack([np.interp(t, tt, p) for p in tr.truth.fingertip])
    return out
