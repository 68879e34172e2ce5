"""kd.io.align_session: common clock, concatenation, trial boundaries, truth on the same clock."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import ParameterError, SessionFormatError


@pytest.fixture(scope="module")
def session() -> kd.datasets.Demonstration:
    return kd.datasets.pilot_session(seed=1)


@pytest.fixture(scope="module")
def aligned(session) -> kd.io.AlignedSession:
    return kd.io.align_session(session)


def test_paper_sized_matrix_at_the_camera_rate(session, aligned) -> None:
    k = aligned.n_samples
    assert aligned.M.shape == (16, k) and 850 < k < 1050  # the paper: 16 × 939
    assert aligned.force.shape == (k,) and aligned.fingertip.shape == (3, k)
    assert aligned.boundaries[0] == 0 and aligned.boundaries[-1] == k
    assert aligned.labels == session.labels
    for j, tr in enumerate(session.trials):
        sl = aligned.trial_slice(j)
        t = aligned.t[sl]
        assert np.all(aligned.trial_index[sl] == j)
        assert np.allclose(np.diff(t), 1 / 30.0)
        start = max(tr.emg_t[0], tr.mat_t[0], tr.fingertip_t[0])
        end = min(tr.emg_t[-1], tr.mat_t[-1], tr.fingertip_t[-1])
        assert t[0] == pytest.approx(start) and start <= t[-1] <= end


def test_force_is_the_summed_mat_and_envelopes_are_session_normalised(session, aligned) -> None:
    j = 3
    tr, sl = session.trials[j], aligned.trial_slice(j)
    direct = np.interp(aligned.t[sl], tr.mat_t, tr.mat.sum(axis=(1, 2)))
    assert np.allclose(aligned.force[sl], direct)
    # one reference per channel for the whole session: weak trials stay below strong ones
    assert np.all(aligned.M >= 0) and np.all(aligned.M.max(axis=1) <= 1.0 + 1e-12)
    env = [kd.emg.envelope(t.emg, session.emg_rate, normalize=None) for t in session.trials]
    assert np.allclose(aligned.emg_scale, np.max([e.max(axis=1) for e in env], axis=0))
    strong = np.isin(aligned.trial_index, aligned.trials_labelled("strong"))
    force_channels = slice(8, 12)  # forearm flexors carry the force synergy
    assert (
        aligned.M[force_channels, strong].mean() > 1.5 * aligned.M[force_channels, ~strong].mean()
    )
    assert aligned.force[strong].mean() > 3 * aligned.force[~strong].mean()


def test_normalisation_options(session, aligned) -> None:
    raw = kd.io.align_session(session, normalize=None)
    assert np.all(raw.emg_scale == 1.0)
    assert np.allclose(raw.M / aligned.emg_scale[:, None], aligned.M)
    ref = 2.0 * aligned.emg_scale  # e.g. a maximal-contraction reference
    given = kd.io.align_session(session, normalize=ref)
    assert np.allclose(given.M, aligned.M / 2.0) and np.array_equal(given.emg_scale, ref)
    with pytest.raises(ParameterError):
        kd.io.align_session(session, normalize="rms")
    with pytest.raises(kd.exceptions.ShapeError):
        kd.io.align_session(session, normalize=np.ones(3))


def test_truth_on_the_common_clock(session, aligned) -> None:
    assert aligned.truth_activations.shape == (3, aligned.n_samples)
    assert np.corrcoef(aligned.force, aligned.truth_force)[0, 1] > 0.99
    lost = ~aligned.fingertip_valid
    err = np.linalg.norm(aligned.fingertip - aligned.truth_fingertip, axis=0)
    assert np.median(err[~lost]) < 0.004  # raw track: jitter (and unrejected outliers)
    assert np.all(np.isfinite(aligned.fingertip))


def test_fixed_length_and_rate_options(session) -> None:
    a = kd.io.align_session(session, n_samples=94)
    assert a.n_samples == 940 and np.all(np.diff(a.boundaries) == 94)
    b = kd.io.align_session(session, rate=100.0)
    assert 2900 < b.n_samples < 3400
    with pytest.raises(ParameterError):
        kd.io.align_session(session, rate=30.0, n_samples=94)
    with pytest.raises(ParameterError):
        kd.io.align_session(session, n_samples=1)
    with pytest.raises(ParameterError):
        kd.io.align_session(session, rate=-1.0)


def test_fingertip_filter_hook_and_select(session, aligned) -> None:
    seen = []

    def hold_median(t, xyz, conf):
        seen.append(conf.shape == t.shape and xyz.shape == (3, t.size))
        med = np.nanmedian(xyz, axis=1, keepdims=True)
        return np.repeat(med, t.size, axis=1)

    a = kd.io.align_session(session, fingertip_filter=hold_median)
    assert len(seen) == session.n_trials and all(seen)
    sl = a.trial_slice(0)
    assert np.allclose(a.fingertip[:, sl], a.fingertip[:, sl][:, :1])
    with pytest.raises(ParameterError, match="fingertip_filter"):
        kd.io.align_session(session, fingertip_filter=lambda t, x, c: x)  # NaN stays in
    sub = aligned.select([9, 0])
    assert sub.labels == ["strong", "weak"] and sub.n_trials == 2
    assert np.array_equal(sub.M[:, sub.trial_slice(1)], aligned.M[:, aligned.trial_slice(0)])
    assert np.array_equal(
        sub.truth_force[sub.trial_slice(0)], aligned.truth_force[aligned.trial_slice(9)]
    )
    with pytest.raises(ParameterError):
        aligned.trial_slice(10)


def test_streams_without_overlap_are_an_error(session) -> None:
    import copy

    broken = copy.deepcopy(session)
    broken.trials[2].mat_t = broken.trials[2].mat_t + 10.0
    with pytest.raises(SessionFormatError, match="trial 2"):
        kd.io.align_session(broken)
