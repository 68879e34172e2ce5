"""SynergyExtractor on data with a known factorisation."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from sklearn.base import clone

import kdtransfer as kd
from kdtransfer.exceptions import NonFiniteError, NotFittedError, ParameterError, ShapeError


def low_rank(n=3, d=12, k=400, noise=0.0, seed=0):
    """W C (+ noise) with W and C sparse enough for NMF to be unique (exclusive channels and
    moments for every synergy), so the true factors are recoverable, not only the product."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(0, 1, (d, n)) ** 2
    w[w < 0.15] = 0.0
    for i in range(n):  # two channels of each synergy only
        w[2 * i : 2 * i + 2] = 0.0
        w[2 * i : 2 * i + 2, i] = rng.uniform(0.5, 1.0, 2)
    w /= np.linalg.norm(w, axis=0)
    phase = np.abs(rng.standard_normal((n, k))).cumsum(axis=1) / 12.0
    c = np.maximum(np.sin(phase), 0.0) * rng.uniform(0.5, 2.0, (n, 1))
    m = w @ c + noise * np.abs(rng.standard_normal((d, k)))
    return m, w, c


def matched_cosines(w_hat, w):
    cs = w_hat.T @ w
    r, c = linear_sum_assignment(-cs)
    return cs[r, c]


def test_exact_low_rank_data_is_recovered_and_rank_chosen() -> None:
    m, w, _ = low_rank()
    ext = kd.synergy.SynergyExtractor(
        n_replicates=3, max_synergies=5, vaf_threshold=0.99, rank_rule="vaf", early_stop=False
    ).fit(m)
    assert ext.n_synergies_ == 3 and ext.threshold_reached_
    assert ext.vaf_curve_[2] > 0.9999 and ext.vaf_curve_[1] < 0.99
    assert np.all(np.diff(ext.vaf_curve_) >= -1e-6)  # more synergies never fit worse (to tol)
    assert np.min(matched_cosines(ext.components_, w)) > 0.999
    assert np.allclose(np.linalg.norm(ext.components_, axis=0), 1.0)
    assert np.allclose(ext.inverse_transform(ext.activations_), m, atol=1e-3 * m.max())
    energy = np.sum(ext.activations_**2, axis=1)
    assert np.all(np.diff(energy) <= 0)  # sorted by share of the reconstruction
    assert ext.muscle_vaf_.shape == (12,) and np.all(ext.muscle_vaf_ > 0.999)
    assert ext.replicate_vaf_.shape == (5, 3)
    assert set(ext.solutions_) == {1, 2, 3, 4, 5}


def test_deterministic_under_random_state_and_clonable() -> None:
    m, _, _ = low_rank(noise=0.05)
    a = kd.synergy.SynergyExtractor(
        n_replicates=3, max_synergies=4, random_state=7, rank_rule="vaf"
    ).fit(m)
    b = clone(a).fit(m)
    assert np.array_equal(a.components_, b.components_)
    assert np.array_equal(a.vaf_curve_, b.vaf_curve_, equal_nan=True)
    c = kd.synergy.SynergyExtractor(
        n_replicates=3, max_synergies=4, random_state=8, rank_rule="vaf"
    ).fit(m)
    assert not np.array_equal(a.replicate_vaf_[:, 1:], c.replicate_vaf_[:, 1:])


def test_best_replicate_is_kept() -> None:
    m, _, _ = low_rank(n=4, noise=0.1, seed=3)
    ext = kd.synergy.SynergyExtractor(n_replicates=6, n_synergies=4).fit(m)
    assert ext.vaf_curve_[3] == pytest.approx(np.max(ext.replicate_vaf_[3]), abs=1e-12)


def test_fixed_rank_and_muscle_vaf_threshold() -> None:
    m, _, _ = low_rank(noise=0.02)
    ext = kd.synergy.SynergyExtractor(n_synergies=2, n_replicates=2).fit(m)
    assert ext.n_synergies_ == 2 and ext.components_.shape == (12, 2)
    assert ext.vaf_curve_.shape == (2,) and np.isnan(ext.vaf_curve_[0])
    assert set(ext.solutions_) == {2}
    loose = kd.synergy.SynergyExtractor(
        vaf_threshold=0.5, n_replicates=2, max_synergies=4, rank_rule="vaf"
    ).fit(m)
    strict = kd.synergy.SynergyExtractor(
        vaf_threshold=0.5,
        muscle_vaf_threshold=0.97,
        n_replicates=2,
        max_synergies=4,
        rank_rule="vaf",
    ).fit(m)
    assert strict.n_synergies_ > loose.n_synergies_
    assert np.all(strict.muscle_vaf_ >= 0.97)


def test_unreachable_threshold_warns_and_uses_the_largest_rank() -> None:
    m, _, _ = low_rank(noise=0.5)
    with pytest.warns(UserWarning, match="'vaf' did not decide up to n = 2"):
        ext = kd.synergy.SynergyExtractor(
            vaf_threshold=1.0, max_synergies=2, n_replicates=1, rank_rule="vaf"
        ).fit(m)
    assert ext.n_synergies_ == 2 and not ext.threshold_reached_


def test_transform_with_fixed_w_matches_fitted_activations_and_scipy() -> None:
    m, _, _ = low_rank(noise=0.01)
    ext = kd.synergy.SynergyExtractor(n_synergies=3, n_replicates=2).fit(m)
    c = ext.transform(m)
    assert c.shape == ext.activations_.shape and np.all(c >= 0)
    from scipy.optimize import nnls

    ref = np.column_stack([nnls(ext.components_, m[:, j])[0] for j in range(m.shape[1])])
    assert np.allclose(c, ref, atol=1e-10)
    # the NNLS activations are at least as good a fit as NMF's own, for the same W
    fit_err = np.sum((m - ext.components_ @ ext.activations_) ** 2)
    assert np.sum((m - ext.components_ @ c) ** 2) <= fit_err + 1e-9
    assert np.corrcoef(c.ravel(), ext.activations_.ravel())[0, 1] > 0.999


def test_bad_input_is_rejected_with_a_clear_message() -> None:
    m, _, _ = low_rank()
    bad = m.copy()
    bad[2, 5] = np.nan
    with pytest.raises(NonFiniteError, match="channel 2, sample 5"):
        kd.synergy.SynergyExtractor().fit(bad)
    bad[2, 5] = -0.1
    with pytest.raises(ParameterError, match="non-negative"):
        kd.synergy.SynergyExtractor().fit(bad)
    with pytest.raises(ShapeError):
        kd.synergy.SynergyExtractor().fit(m[0])
    for kw in (
        {"vaf_threshold": 1.5},
        {"n_replicates": 0},
        {"n_synergies": 13},
        {"max_synergies": 0},
    ):
        with pytest.raises(ParameterError):
            kd.synergy.SynergyExtractor(**kw).fit(m)
    with pytest.raises(NotFittedError):
        kd.synergy.SynergyExtractor().transform(m)
    ext = kd.synergy.SynergyExtractor(n_synergies=2, n_replicates=1).fit(m)
    with pytest.raises(ShapeError):
        ext.transform(m[:5])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ConvergenceWarning leaks out of a normal fit
        kd.synergy.SynergyExtractor(n_synergies=3, n_replicates=2, max_iter=5).fit(m)
