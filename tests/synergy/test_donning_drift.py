"""Re-donning (armband rotation), online VAF / gain-drift monitor, and recalibration.

The model is fitted on the pilot (seed 0); the "new session" is ten more trials of the same
subject (``pilot_session(0, extra_seed=7)``), as recorded on another day.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.pipeline import recalibration
from kdtransfer.synergy import DonningError, SessionMonitor, rotation_order

ORDER = [0, 5, 1, 6, 2, 7, 3, 8, 4, 9]  # weak and strong alternate, as in use


@pytest.fixture(scope="module")
def model() -> kd.KinodynamicTransfer:
    s = kd.datasets.pilot_session(0)
    return kd.KinodynamicTransfer(n_replicates=3, max_synergies=4, rank_rule="vaf").fit(s)


@pytest.fixture(scope="module")
def new_session() -> kd.datasets.Demonstration:
    more = kd.datasets.pilot_session(0, extra_seed=7)
    return dataclasses.replace(more, trials=more.trials[10:])


def _with_emg(session, fn):
    trials = [dataclasses.replace(tr, emg=fn(tr.emg)) for tr in session.trials]
    return dataclasses.replace(session, trials=trials)


def _rotated(session, shifts):
    """Armband b re-donned by k_b electrodes: its channel i now records electrode i + k_b."""
    fwd = np.concatenate([b * 8 + (np.arange(8) + k) % 8 for b, k in enumerate(shifts)])
    return _with_emg(session, lambda x: x[fwd])


def _force_channels(model, k=5):
    return np.argsort(-model.components_[:, model.force_synergy_])[:k]


def _drifted(model, session, gain):
    g = np.ones(16)
    g[_force_channels(model)] = gain
    return _with_emg(session, lambda x: x * g[:, None])


def _f_hat(refs):
    return np.array([[r.force.max(), r.force.mean()] for r in refs])


def _f_hat_direct(model, session, check=True):
    """F̂ per trial (peak, mean) on the model's clock, without retiming the paths."""
    a = recalibration.raw_envelopes(model, session)
    m_raw = a.M
    rep = recalibration.check_donning(model, m_raw) if check else None
    if rep is not None:
        m_raw = m_raw[rep.order]
    c = model.activations(m_raw / model.emg_scale_[:, None])[model.force_synergy_]
    f = model.force_command_(c)
    return np.array(
        [[f[a.trial_slice(j)].max(), f[a.trial_slice(j)].mean()] for j in range(10)]
    ), rep


@pytest.mark.parametrize("shifts", [(1, 1), (2, 2), (3, 3), (1, 3), (3, 2), (0, 1)])
def test_rotated_armbands_are_found_and_compensated(model, new_session, shifts) -> None:
    clean, rep0 = _f_hat_direct(model, new_session)
    assert rep0 is not None and rep0.shifts == (0, 0) and not rep0.rotated
    got, rep = _f_hat_direct(model, _rotated(new_session, shifts))
    assert rep is not None and rep.shifts == shifts and rep.rotated and not rep.ambiguous
    assert rep.vaf > 0.9 > rep.vaf_unrotated
    np.testing.assert_allclose(got, clean, rtol=0.05)  # F̂ within 5 % (here: identical)
    # without the check the force command is off
    off, _ = _f_hat_direct(model, _rotated(new_session, shifts), check=False)
    assert np.max(np.abs(off / clean - 1)) > 0.1


def test_transform_applies_the_rotation_and_reports_it(model, new_session) -> None:
    clean = _f_hat(model.transform(new_session, trials=[9]))
    got = _f_hat(model.transform(_rotated(new_session, (2, 3)), trials=[9]))
    assert model.donning_ is not None and model.donning_.shifts == (2, 3)
    assert "armband rotation +2, +3 electrodes" in model.donning_.summary()
    np.testing.assert_allclose(got, clean, rtol=0.05)


def test_rotation_order_undoes_a_rotation() -> None:
    x = np.arange(16)
    fwd = np.concatenate([b * 8 + (np.arange(8) + k) % 8 for b, k in enumerate((3, 5))])
    np.testing.assert_array_equal(x[fwd][rotation_order((3, 5))], x)


def test_a_session_that_no_rotation_explains_is_refused(model, new_session) -> None:
    rng = np.random.default_rng(0)
    scrambled = _with_emg(new_session, lambda x: x[rng.permutation(16)])
    with pytest.raises(DonningError, match="no electrode rotation fits"):
        model.transform(scrambled, trials=[9])


def _monitor(model, session, seconds=30.0, **kw) -> SessionMonitor:
    fs = session.emg_rate
    env = kd.emg.CausalEnvelope(16, fs, model.window_s, scale=model.emg_scale_)
    mon = SessionMonitor(model.components_, fs=fs, watch=model.force_synergy_, **kw)
    for j in ORDER:
        raw = session.trials[j].emg
        for k in range(0, raw.shape[1], 20):  # 0.1 s chunks, as a live stream
            mon.update(env.process(raw[:, k : k + 20]))
            if mon.history_ and mon.history_[-1].t >= seconds:
                return mon
    return mon


def test_clean_session_raises_no_flag(model, new_session) -> None:
    mon = _monitor(model, new_session)
    assert mon.flags_ == set(), [(h.t, h.vaf, h.synergy_gains) for h in mon.history_]
    assert min(h.vaf for h in mon.history_) > 0.88
    assert mon.history_[-1].t >= 29.0


def test_thirty_percent_gain_drift_is_flagged_within_ten_seconds(model, new_session) -> None:
    mon = _monitor(model, _drifted(model, new_session, 0.7), seconds=12.0)
    assert "gain_drift" in mon.flags_ and mon.flag_times_["gain_drift"] <= 10.0
    assert "low_vaf" not in mon.flags_
    assert mon.state_ is not None and mon.state_.group_gains is not None
    assert abs(mon.state_.group_gains[model.force_synergy_] - 0.7) < 0.08


@pytest.mark.parametrize("extra_seed", [9, 19, 25])
def test_drift_is_flagged_on_other_sessions(model, extra_seed) -> None:
    more = kd.datasets.pilot_session(0, extra_seed=extra_seed)
    new = dataclasses.replace(more, trials=more.trials[10:])
    mon = _monitor(model, _drifted(model, new, 0.7), seconds=10.0)
    assert mon.flag_times_.get("gain_drift", np.inf) <= 10.0


@pytest.mark.parametrize("extra_seed", [9, 19, 25])
def test_other_clean_sessions_raise_no_drift_flag(model, extra_seed) -> None:
    """The force synergy's main-channel gain γ̂ stays within 1 ± 0.2 over 30 s (19 is the
    session with the lowest γ̂ among 24; 9 dipped to 0.74 while the causal envelope's DC level
    was seeded by the first sample: README)."""
    more = kd.datasets.pilot_session(0, extra_seed=extra_seed)
    mon = _monitor(model, dataclasses.replace(more, trials=more.trials[10:]), seconds=30.0)
    f = model.force_synergy_
    gam = [h.group_gains[f] for h in mon.history_ if np.isfinite(h.group_gains[f])]
    assert len(gam) >= 20 and mon.history_[-1].t >= 29.0
    assert "gain_drift" not in mon.flags_ and min(gam) > 0.8, np.round(gam, 2)


def test_rotation_lowers_the_online_vaf(model, new_session) -> None:
    mon = _monitor(model, _rotated(new_session, (1, 2)), seconds=5.0)
    assert "low_vaf" in mon.flags_ and mon.flag_times_["low_vaf"] <= 5.0


def test_recalibration_restores_the_force_without_refitting_w(model, new_session) -> None:
    import copy

    clean, _ = _f_hat_direct(model, new_session)
    drifted = _drifted(model, new_session, 0.7)
    before, _ = _f_hat_direct(model, drifted)
    m = copy.deepcopy(model)
    w = m.components_.copy()
    rep = m.recalibrate(drifted)
    np.testing.assert_array_equal(m.components_, w)
    assert rep.alpha_after == rep.alpha_before == 20.0  # the paper's α is kept
    top = _force_channels(model)
    assert np.all(np.abs(rep.gains[top] - 0.7) < 0.1), rep.gains.round(2)
    after, _ = _f_hat_direct(m, drifted)
    err_before = np.median(np.abs(before[:, 1] / clean[:, 1] - 1))
    err_after = np.median(np.abs(after[:, 1] / clean[:, 1] - 1))
    assert err_before > 0.15 and err_after < 0.05, (err_before, err_after)
    fitted = copy.deepcopy(model).recalibrate(drifted, fit_alpha=True)
    assert fitted.calibration is not None and fitted.alpha_after == fitted.calibration.alpha


def test_group_gain_recovers_a_known_gain() -> None:
    """Exact data M = diag(g(γ)) W C: γ̂ = γ to the search tolerance, and the main channels
    are the fewest holding 80 % of the column's squared norm."""
    from kdtransfer.synergy.group_gain import GAMMA_TOL, group_gain, main_channels

    rng = np.random.default_rng(3)
    w = rng.uniform(0.0, 0.2, (16, 3))
    w[8:13, 0] = [0.9, 0.8, 0.85, 0.7, 0.6]
    w /= np.linalg.norm(w, axis=0)
    ch = main_channels(w, 0)
    share = np.sum(w[ch, 0] ** 2)
    assert share >= 0.8 and share - np.min(w[ch, 0] ** 2) < 0.8
    c = rng.uniform(0.0, 1.0, (3, 400))
    for gamma in (0.7, 1.0, 1.3):
        g = np.ones(16)
        g[ch] = gamma
        assert abs(group_gain(w, (g[:, None] * w) @ c, ch) - gamma) < GAMMA_TOL


def _gain_data(rng, gamma, k=150, smooth=1):
    from kdtransfer.synergy.group_gain import main_channels

    w = rng.uniform(0.0, 0.2, (16, 3))
    w[8:13, 0] = [0.9, 0.8, 0.85, 0.7, 0.6]
    w /= np.linalg.norm(w, axis=0)
    ch = main_channels(w, 0)
    g = np.ones(16)
    g[ch] = gamma
    e = rng.standard_normal((16, k + smooth - 1))
    e = np.stack([np.convolve(r, np.ones(smooth) / np.sqrt(smooth), "valid") for r in e])
    m = (g[:, None] * w) @ rng.uniform(0.2, 1.0, (3, k)) + 0.02 * e
    return w, np.maximum(m, 0.0), ch


def test_drift_statistic_is_chi_square_without_drift_and_large_with_it() -> None:
    """Λ against γ = 1: about χ²₁ on white noise without drift (mean ≈ 1, ≈ 5 % above 3.84),
    no larger on autocorrelated noise (n_eff, not N, residual samples), far above 3.84 for a
    20 % gain loss."""
    from kdtransfer.synergy import group_gain_test

    rng = np.random.default_rng(5)
    white = np.array([group_gain_test(*_gain_data(rng, 1.0)).statistic for _ in range(60)])
    assert 0.5 < white.mean() < 1.6 and np.mean(white > 3.84) <= 0.12, white.mean()
    coloured = [group_gain_test(*_gain_data(rng, 1.0, smooth=5)) for _ in range(30)]
    assert np.mean([t.statistic for t in coloured]) < 1.6
    assert min(t.rho for t in coloured) > 0.6
    lost = group_gain_test(*_gain_data(rng, 0.8))
    assert abs(lost.gamma - 0.8) < 0.02 and lost.statistic > 30.0


def test_monitor_needs_significance_to_flag(model, new_session) -> None:
    """The drift flag needs Λ above χ²₁(1 − drift_p) as well as |γ̂ − 1| above the tolerance:
    at a near-zero drift_p the 30 % loss is seen (γ̂ ≈ 0.7) but not flagged."""
    drifted = _drifted(model, new_session, 0.7)
    mon = _monitor(model, drifted, seconds=8.0, drift_p=1e-12)
    f = model.force_synergy_
    assert mon.state_ is not None and mon.state_.group_gains[f] < 0.8
    assert mon.state_.drift_statistics[f] > 3.84
    assert "gain_drift" not in mon.flags_
    with pytest.raises(kd.exceptions.ParameterError, match="drift_p"):
        SessionMonitor(model.components_, fs=200.0, drift_p=1.0)
