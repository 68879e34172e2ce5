"""Issue 10.3, sensing faults upstream of the controller (no simulator needed).

* Camera: the fingertip is lost for 200 ms, then the first frame back is a 10 cm outlier.
  Pass: the online filter coasts (MISSING, still valid, not stale, error ≤ 5 mm), rejects the
  outlier (REJECTED, estimate not pulled: error ≤ 5 mm, no step > 5 mm between frames) and
  accepts the next real frame; offline the outlier is in ``rejected_indices`` and the smoothed
  path stays within 3 mm of the truth.
* EMG: from 1.5 s into a strong trial the channel carrying the most force-synergy weight lifts
  off (reads a constant) and the second one saturates (gain ×8, clipped at the int8 rails).
  Pass: ``kd.emg.channel_quality`` flags exactly those two (and nothing on the clean trial);
  with the flagged channels dropped (NNLS on the remaining rows of W), F̂ stays within 30 % of
  its peak of the clean F̂ and moves by at most 15 % of its peak per sample (no jump), while
  keeping the bad channels would be off by more than 50 % (the flags matter).
"""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.tracking import FingertipFilter
from kdtransfer.tracking.track import FrameStatus

CAMERA_HZ = 30.0


def _camera_trial(seed: int = 0):
    """3 s of a fingertip drawing a line at 5 cm/s, 30 Hz, 1.5 mm noise; frames 45-50 lost
    (200 ms), frame 51 a 10 cm outlier."""
    rng = np.random.default_rng(seed)
    t = np.arange(90) / CAMERA_HZ
    truth = np.stack([0.05 * t - 0.07, 0.01 * np.sin(t), 0.6 + 0.0 * t])
    z = truth + rng.normal(0.0, 1.5e-3, truth.shape)
    lost = np.arange(45, 51)
    z[:, lost] = np.nan
    z[:, 51] = truth[:, 51] + np.array([0.06, -0.08, 0.0])  # |offset| = 10 cm
    return t, z, truth, lost, 51


def test_tracking_loss_then_outlier_online(reliability_numbers):
    t, z, truth, lost, outlier = _camera_trial()
    flt = FingertipFilter()
    est, steps = [], []
    for k in range(t.size):
        s = flt.step(t[k], z[:, k])
        steps.append(s)
        est.append(s.position)
    est = np.array(est).T
    err = np.linalg.norm(est - truth, axis=0)
    started = next(k for k, s in enumerate(steps) if s.valid)
    assert started <= 3
    for k in lost:
        assert steps[k].status is FrameStatus.MISSING and steps[k].valid and not steps[k].stale
    assert steps[outlier].status is FrameStatus.REJECTED
    assert steps[outlier + 1].status is FrameStatus.ACCEPTED
    window = slice(lost[0], outlier + 4)
    assert err[window].max() <= 5e-3, err[window]
    jumps = np.linalg.norm(np.diff(est[:, started:], axis=1), axis=0)
    assert jumps.max() <= 5e-3, jumps.max()  # 5 cm/s ≈ 1.7 mm a frame: no step
    reliability_numbers["camera.worst_error_mm"] = round(1e3 * float(err[window].max()), 2)


def test_tracking_loss_then_outlier_offline():
    t, z, truth, _, outlier = _camera_trial(seed=1)
    track = FingertipFilter().filter(t, z)
    assert outlier in track.rejected_indices
    assert track.valid[3:].all()
    err = np.linalg.norm(track.position[:, 3:] - truth[:, 3:], axis=0)
    assert err.max() <= 3e-3, err.max()


# ---------------------------------------------------------------------- EMG faults
@pytest.fixture(scope="module")
def transfer():
    session = kd.datasets.pilot_session(seed=0)
    return session, kd.KinodynamicTransfer(n_replicates=2, max_synergies=4, rank_rule="vaf").fit(
        session
    )


def _force_hat(model, raw: np.ndarray, rows: np.ndarray, fs: float) -> np.ndarray:
    """F̂ = α ĉ_F from raw EMG through the causal envelope and NNLS on W[rows]."""
    online = kd.synergy.OnlineActivation(
        model.components_[rows], emg_scale=model.emg_scale_[rows], fs=fs, window_s=model.window_s
    )
    c = online.process_raw(raw[rows]) / model.synergy_scale_[:, None]
    return model.force_command_(c[model.force_synergy_])


def test_lifted_and_saturated_channels_are_flagged_and_force_does_not_jump(
    transfer, reliability_numbers
):
    session, model = transfer
    trial = session.trials[7]  # strong
    fs = session.emg_rate
    raw = trial.emg.astype(float)
    weights = model.components_[:, model.force_synergy_]
    lifted, saturated = (int(i) for i in np.argsort(-weights)[:2])
    i0 = int(1.5 * fs)
    bad = raw.copy()
    bad[lifted, i0:] = 0.0  # electrode off: a constant reading
    bad[saturated, i0:] = np.clip(8.0 * raw[saturated, i0:], -128.0, 127.0)

    assert kd.emg.channel_quality(raw, fs).ok
    report = kd.emg.channel_quality(bad, fs)
    flags = {c.channel: c for c in report.channels if not c.ok}
    assert set(flags) == {lifted, saturated}, report.summary()
    assert flags[lifted].flat and not flags[lifted].saturated
    assert flags[saturated].saturated

    every = np.arange(raw.shape[0])
    good = np.array([c for c in every if c not in flags])
    clean = _force_hat(model, raw, every, fs)
    peak = float(clean.max())
    kept = _force_hat(model, bad, every, fs)
    dropped = _force_hat(model, bad, good, fs)
    dev_kept = float(np.abs(kept - clean).max()) / peak
    dev_dropped = float(np.abs(dropped - clean).max()) / peak
    step = float(np.abs(np.diff(dropped)).max()) / peak
    assert dev_kept > 0.5, dev_kept  # premise: these faults matter if ignored
    assert dev_dropped <= 0.3, dev_dropped
    assert step <= 0.15, step
    reliability_numbers["emg.force_hat"] = {
        "peak_N": round(peak, 3),
        "deviation_bad_channels_kept": round(dev_kept, 3),
        "deviation_flagged_dropped": round(dev_dropped, 3),
        "max_step_over_peak": round(step, 3),
    }
