"""Re-donning and recalibration of a fitted transfer on a new session, W kept fixed.

:func:`check_donning` finds the circular electrode rotation of each armband that best explains
a new session on the fitted synergies (``kd.synergy.find_rotation``), refusing with
``DonningError`` when none fits (VAF below the fitted session's own VAF at n less 0.04,
:func:`donning_floor`). :func:`recalibrate` runs a short calibration session (a few
weak and strong presses on the mat) through that check and then re-fits, without touching W:

1. the channel scales: the per-channel gains g of the new session relative to the fitted
   model (``kd.synergy.channel_gains``, 100 rounds, median channel 1), so that the new
   reference is ``emg_scale · g`` (a drying electrode with g = 0.7 gets a 30 % smaller
   reference, which restores its envelope);
2. α: the least-squares gain of F̂ = α ĉ_F against the session's F_h (as
   ``ForceCommand.calibrate``), when ``fit_alpha`` is True (default: when the model was fitted
   with ``calibrate_alpha=True``; a model that uses the paper's α = 20 keeps it).

The model's channel order is not changed: the rotation is found again on every session
(``KinodynamicTransfer.transform`` does it by default).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from kdtransfer.datasets.session import Demonstration
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.io import align_session
from kdtransfer.synergy import ForceCalibration, ForceCommand
from kdtransfer.synergy.donning import ARMBAND_SIZE, MIN_VAF, RotationReport, find_rotation
from kdtransfer.synergy.monitor import channel_gains
from kdtransfer.synergy.vaf import vaf

DONNING_VAF_DROP = 0.04  # a new session may fit W this much worse than the demonstration did
GAIN_ROUNDS = 100


@dataclass(frozen=True)
class RecalibrationReport:
    """What :func:`recalibrate` changed.

    Attributes:
        rotation: the re-donning check (None when the channels are not whole armbands).
        gains: (d,) per-channel gains of the session relative to the model (median 1).
        emg_scale_before, emg_scale_after: (d,) the per-channel references.
        alpha_before, alpha_after: α, N per unit activation.
        calibration: the least-squares fit of α (None when α was kept).
        vaf_before, vaf_after: VAF of the session on W with the old and the new references.
    """

    rotation: RotationReport | None
    gains: FloatArray
    emg_scale_before: FloatArray
    emg_scale_after: FloatArray
    alpha_before: float
    alpha_after: float
    calibration: ForceCalibration | None
    vaf_before: float
    vaf_after: float


def raw_envelopes(model: Any, session: Demonstration) -> Any:
    """The session aligned on the model's clock, envelopes in raw units (not normalised)."""
    return align_session(session, rate=model.rate, window_s=model.window_s, normalize=None)


def donning_floor(model: Any) -> float:
    """The lowest VAF on W accepted for a new session: the fitted session's own VAF at n less
    ``DONNING_VAF_DROP``, and never below ``MIN_VAF``.

    A session of the same subject, electrodes in place, fits W about as well as the
    demonstration did, a rotated armband or a wrong channel order clearly worse (README gives
    the pilot's numbers); an absolute floor would depend on the channel reference
    (``emg_reference``) and on n, the fitted VAF does not."""
    curve = np.asarray(model.vaf_curve_, dtype=float)
    fitted = float(curve[int(model.n_synergies_) - 1])
    if not np.isfinite(fitted):
        return MIN_VAF
    return max(MIN_VAF, fitted - DONNING_VAF_DROP)


def check_donning(model: Any, m_raw: FloatArray) -> RotationReport | None:
    """The armband rotation of raw envelopes ``m_raw`` (d, k) for a fitted model, or None
    when its d channels are not whole 8-electrode armbands. Raises DonningError if none fits
    (best VAF below :func:`donning_floor`)."""
    if m_raw.shape[0] % ARMBAND_SIZE:
        return None
    return find_rotation(model.components_, m_raw, model.emg_scale_, min_vaf=donning_floor(model))


def recalibrate(model: Any, session: Demonstration, fit_alpha: bool | None = None) -> Any:
    """Re-fit the channel scales (and α) of ``model`` on ``session``; returns the report."""
    aligned = raw_envelopes(model, session)
    rotation = check_donning(model, aligned.M)
    m_raw = aligned.M if rotation is None else aligned.M[rotation.order]
    w = model.components_
    before = np.asarray(model.emg_scale_, dtype=float).copy()
    m_old = m_raw / before[:, None]
    gains = channel_gains(w, m_old, GAIN_ROUNDS)
    after = before * gains
    m_new = m_raw / after[:, None]
    model.emg_scale_ = after
    if fit_alpha is None:
        fit_alpha = bool(model.calibrate_alpha)
    alpha_before = float(model.alpha_)
    cal = None
    if fit_alpha:
        c = model.activations(m_new)[model.force_synergy_]
        cal = ForceCommand(alpha_before).calibrate(c, aligned.force)
        model.alpha_ = float(cal.alpha)
        model.alpha_calibration_ = cal
        model.force_command_ = ForceCommand(model.alpha_, max_force=model.max_force)
    return RecalibrationReport(
        rotation=rotation,
        gains=gains,
        emg_scale_before=before,
        emg_scale_after=after,
        alpha_before=alpha_before,
        alpha_after=float(model.alpha_),
        calibration=cal,
        vaf_before=_vaf_on(w, m_old),
        vaf_after=_vaf_on(w, m_new),
    )


def _vaf_on(w: FloatArray, m: FloatArray) -> float:
    from kdtransfer.synergy.nnls import FixedNNLS

    return float(vaf(m, w @ FixedNNLS(w).solve_many(np.maximum(m, 0.0))))
