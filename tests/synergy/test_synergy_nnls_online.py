"""Exact NNLS for a fixed W (against scipy) and the causal OnlineActivation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import nnls

import kdtransfer as kd
from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.synergy.nnls import MAX_ENUM, FixedNNLS


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_fixed_nnls_equals_scipy(n) -> None:
    rng = np.random.default_rng(n)
    for _ in range(20):
        w = np.abs(rng.standard_normal((16, n)))
        solver = FixedNNLS(w)
        m = rng.standard_normal((16, 40)) + rng.uniform(-1.0, 2.0)
        m[:, 0] = 0.0  # degenerate: the optimum is c = 0 with g = 0
        m[:, 1] = w[:, 0]  # exactly one synergy: other c are 0 on the boundary
        m[:, 2] = w @ np.r_[1.0, np.zeros(n - 1)] - 0.5 * w[:, -1]
        ref = np.column_stack([nnls(w, m[:, j])[0] for j in range(m.shape[1])])
        many = solver.solve_many(m)
        single = np.column_stack([solver.solve(m[:, j]) for j in range(m.shape[1])])
        assert np.allclose(many, ref, atol=1e-12, rtol=1e-10)
        assert np.allclose(single, ref, atol=1e-12, rtol=1e-10)
        assert np.all(many >= 0)


def test_more_synergies_than_the_enumeration_limit_uses_scipy() -> None:
    rng = np.random.default_rng(0)
    w = np.abs(rng.standard_normal((16, MAX_ENUM + 1)))
    m = np.abs(rng.standard_normal((16, 5)))
    ref = np.column_stack([nnls(w, m[:, j])[0] for j in range(5)])
    assert np.allclose(kd.synergy.nnls_columns(w, m), ref)


def test_rank_deficient_or_bad_w_is_rejected() -> None:
    w = np.ones((16, 2))
    with pytest.raises(ParameterError, match="full column rank"):
        FixedNNLS(w)
    with pytest.raises(ShapeError):
        FixedNNLS(np.ones((2, 3)))
    with pytest.raises(ParameterError, match="non-negative"):
        kd.synergy.OnlineActivation(-np.eye(4)[:, :2])


@pytest.fixture(scope="module")
def fitted():
    s = kd.datasets.pilot_session(4)
    a = kd.io.align_session(s)
    ext = kd.synergy.SynergyExtractor(n_synergies=3, n_replicates=2).fit(a.M)
    return s, a, ext


def test_online_update_and_window_agree_with_scipy(fitted) -> None:
    _, a, ext = fitted
    online = kd.synergy.OnlineActivation(ext.components_)
    block = a.M[:, :200]
    c_win = online.transform(block)
    c_one = np.column_stack([online.update(block[:, j]) for j in range(200)])
    ref = np.column_stack([nnls(ext.components_, block[:, j])[0] for j in range(200)])
    assert np.allclose(c_win, ref, atol=1e-12) and np.allclose(c_one, ref, atol=1e-12)
    assert np.array_equal(online.last_, c_one[:, -1])
    with pytest.raises(ShapeError):
        online.update(block[:5, 0])
    with pytest.raises(NonFiniteError):
        online.update(np.full(16, np.nan))


def test_online_raw_stream_is_causal_and_chunking_invariant(fitted) -> None:
    s, a, ext = fitted
    raw = s.trials[8].emg
    online = kd.synergy.OnlineActivation(ext.components_, emg_scale=a.emg_scale, fs=s.emg_rate)
    whole = online.process_raw(raw)
    online.reset()
    pieces = np.concatenate(
        [online.process_raw(raw[:, j : j + 37]) for j in range(0, raw.shape[1], 37)], axis=1
    )
    assert np.allclose(pieces, whole, atol=1e-12)
    online.reset()
    per_sample = np.column_stack([online.update_raw(raw[:, j]) for j in range(60)])
    assert np.allclose(per_sample, whole[:, :60], atol=1e-12)
    # it equals the offline causal envelope (same normalisation) followed by NNLS
    env = kd.emg.envelope(raw, s.emg_rate, causal=True, normalize=a.emg_scale)
    assert np.allclose(whole, kd.synergy.nnls_columns(ext.components_, env), atol=1e-12)
    # and nothing depends on the future
    online.reset()
    changed = raw.copy()
    changed[:, 300:] = 0.0
    early = online.process_raw(changed)
    assert np.array_equal(early[:, :300], whole[:, :300])


def test_online_force_command_follows_the_offline_one(fitted) -> None:
    """Live activations through the causal chain track the offline fit of the same trial."""
    s, a, ext = fitted
    i = kd.synergy.select_force_synergy(ext.activations_, a.force)
    online = kd.synergy.OnlineActivation(ext.components_, emg_scale=a.emg_scale, fs=s.emg_rate)
    tr, sl = s.trials[7], a.trial_slice(7)
    live = online.process_raw(tr.emg)[i]
    live_on_clock = np.interp(a.t[sl], tr.emg_t, live)
    assert np.corrcoef(live_on_clock, ext.activations_[i, sl])[0, 1] > 0.9
    assert np.corrcoef(live_on_clock, a.truth_force[sl])[0, 1] > 0.85


def test_raw_emg_needs_the_demonstration_scale_and_rate(fitted) -> None:
    """Without emg_scale the activations would be in raw envelope units (65-95× too large)."""
    s, a, ext = fitted
    bare = kd.synergy.OnlineActivation(ext.components_)
    with pytest.raises(ParameterError, match=r"emg_scale.*fs"):
        bare.process_raw(s.trials[0].emg)
    with pytest.raises(ParameterError, match="emg_scale"):
        bare.update_raw(s.trials[0].emg[:, 0])
    with pytest.raises(ParameterError, match=r"fs .*missing"):
        kd.synergy.OnlineActivation(ext.components_, emg_scale=a.emg_scale)
    with pytest.raises(ParameterError, match="emg_scale is missing"):
        kd.synergy.OnlineActivation(ext.components_, fs=200.0)
