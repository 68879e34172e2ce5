"""Rank rules for n: laws on hand-made curves, early stop, and the true n on known-rank data."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.datasets.known_rank import known_rank_session
from kdtransfer.exceptions import ParameterError
from kdtransfer.synergy.rank_rules import (
    RankRule,
    elbow,
    full_sweep_rank,
    linear_fit_mse,
    noise_floor_rank,
    rank_decision,
)

SWEEP = {"max_synergies": 8, "n_replicates": 3, "tol": 1e-3}  # what the measurements used

# a curve with a knee at n = 4: big steps, then ~0.4 % a synergy (noise), as in known_rank_session
KNEE4 = np.array([0.878, 0.914, 0.942, 0.967, 0.971, 0.975, 0.9785, 0.982])


def _decide(name: str, curve: np.ndarray, **kw) -> int | None:
    rule = RankRule(name=name, **kw)
    if rule.needs_full_sweep:
        return full_sweep_rank(rule, curve, curve.size)
    muscle = np.tile(curve[:, None], (1, 16))
    return rank_decision(rule, curve, muscle, curve - 0.15, curve.size)


def test_rule_laws_on_a_curve_with_a_knee() -> None:
    assert _decide("noise_floor", KNEE4) == 4
    assert _decide("linear_fit", KNEE4) == 4
    assert elbow(KNEE4) == 4
    assert _decide("vaf", KNEE4) == 2  # the paper's 90 %: the noise floor is already near it
    assert _decide("vaf", KNEE4, vaf_threshold=0.95) == 4
    assert _decide("centred", KNEE4) == 4  # R² = curve − 0.15 here: ≥ 0.8 from n = 4
    assert linear_fit_mse(np.array([0.1, 0.2, 0.3, 0.4])) == pytest.approx(0.0, abs=1e-20)
    # the noise-floor rule reads the tail: make the last steps larger and it picks earlier
    steep_tail = KNEE4.copy()
    steep_tail[5:] = KNEE4[4] + 0.02 * np.arange(1, 4)
    assert _decide("noise_floor", steep_tail) < 4


def test_vaf_muscle_floor_and_bad_rules() -> None:
    curve = np.array([0.85, 0.92, 0.95, 0.96])
    muscle = np.array([[0.7] * 16, [0.85] * 16, [0.95] * 16, [0.97] * 16])
    rule = RankRule(name="vaf_muscle")
    assert rank_decision(rule, curve, muscle, curve, 4) == 3  # 0.9 floor reached at n = 3
    assert rank_decision(RankRule(name="vaf"), curve, muscle, curve, 4) == 2
    assert rank_decision(rule, curve, muscle, curve, 2) is None  # not yet: fit more ranks
    with pytest.raises(ParameterError, match="rank_rule must be one of"):
        kd.synergy.SynergyExtractor(rank_rule="aic").fit(np.ones((4, 20)))
    with pytest.raises(ParameterError, match=r"needs max_synergies >= 5.*got 4"):
        kd.synergy.SynergyExtractor(max_synergies=4).fit(np.ones((6, 20)))
    with pytest.raises(ParameterError, match="linear_fit_mse"):
        RankRule(linear_fit_mse=0.0).validate()


def test_early_stop_fits_one_rank_past_the_choice() -> None:
    s = kd.datasets.pilot_session(0)
    m = kd.io.align_session(s).M
    ext = kd.synergy.SynergyExtractor(rank_rule="vaf", **SWEEP).fit(m)
    assert ext.n_synergies_ == 3 and ext.n_fitted_ == 4
    assert np.all(np.isfinite(ext.vaf_curve_[:4])) and np.all(np.isnan(ext.vaf_curve_[4:]))
    full = kd.synergy.SynergyExtractor(rank_rule="vaf", early_stop=False, **SWEEP).fit(m)
    assert full.n_fitted_ == 8 and full.n_synergies_ == 3
    np.testing.assert_allclose(full.vaf_curve_[:4], ext.vaf_curve_[:4])
    np.testing.assert_allclose(full.components_, ext.components_)
    # the default rule reads its noise level off ranks 5 and 8, then stops one past its 3
    default = kd.synergy.SynergyExtractor(**SWEEP).fit(m)
    assert default.ranks_fitted_ == [1, 2, 3, 4, 5, 8] and default.n_synergies_ == 3
    fitted = np.isfinite(default.vaf_curve_)
    assert np.all(default.centred_vaf_curve_[fitted] < default.vaf_curve_[fitted])
    swept = kd.synergy.SynergyExtractor(early_stop=False, **SWEEP).fit(m)
    assert swept.ranks_fitted_ == list(range(1, 9)) and swept.n_synergies_ == 3
    np.testing.assert_array_equal(swept.vaf_curve_[fitted], default.vaf_curve_[fitted])
    np.testing.assert_array_equal(swept.components_, default.components_)


def test_noise_floor_early_stop_gives_the_full_sweeps_choice() -> None:
    """Curves with steps of 0.1 up to n and 0.003 after (noise level 0.003): the choice from
    ranks 1..n + 1 and the noise ranks 5 and 8 alone is the full curve's, n; without rank
    n + 1 the rule does not decide yet (unless rank n + 1 is itself a noise rank)."""
    rule = RankRule()
    for n_true in range(1, 5):
        steps = np.where(np.arange(1, 8) < n_true, 0.1, 0.003)
        curve = np.concatenate([[0.5], 0.5 + np.cumsum(steps)])
        assert noise_floor_rank(rule, curve) == n_true
        partial = np.full(8, np.nan)
        partial[[4, 7]] = curve[[4, 7]]
        partial[: n_true + 1] = curve[: n_true + 1]
        assert noise_floor_rank(rule, partial) == n_true
        partial[n_true] = curve[n_true] if n_true == 4 else np.nan
        assert noise_floor_rank(rule, partial) == (4 if n_true == 4 else None)
    flat_tail = np.array([0.5, 0.6, 0.7, 0.8, 0.9, 0.9, 0.9, 0.9])  # s = 0: nothing is below
    assert noise_floor_rank(rule, flat_tail) is None


@pytest.mark.slow
@pytest.mark.parametrize("n_true", [3, 4, 5])
def test_default_rule_finds_the_true_n_on_known_rank_data(n_true) -> None:
    """Two draws per n here (the full ten per n: ``pytest -m soak``, and
    benchmarks/rank_rules.py prints every rule's count)."""
    for seed in range(2):
        m, _, _ = known_rank_session(n_true, 100 * n_true + seed)
        ext = kd.synergy.SynergyExtractor(**SWEEP).fit(m)
        assert ext.n_synergies_ == n_true, (seed, np.round(ext.vaf_curve_, 4))
        assert _decide("vaf", ext.vaf_curve_) < n_true  # the 90 % rule stops short


@pytest.mark.soak
@pytest.mark.parametrize("n_true", [3, 4, 5])
def test_default_rule_nine_of_ten_draws(n_true) -> None:
    picks = [
        kd.synergy.SynergyExtractor(**SWEEP)
        .fit(known_rank_session(n_true, 100 * n_true + seed)[0])
        .n_synergies_
        for seed in range(10)
    ]
    assert sum(p == n_true for p in picks) >= 9, picks


def test_transfer_reports_force_r_at_n_and_n_plus_1_and_warns() -> None:
    s = kd.datasets.pilot_session(0)
    with pytest.warns(UserWarning, match=r"n = 3 synergies the force synergy follows F_h much"):
        low = kd.KinodynamicTransfer(rank_rule="vaf", vaf_threshold=0.85, n_replicates=3).fit(s)
    assert low.n_synergies_ == 2 and set(low.force_r_) == {2, 3}
    assert low.force_r_[3] > low.force_r_[2] + 0.2
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ok = kd.KinodynamicTransfer(rank_rule="vaf", n_replicates=3).fit(s)
    assert ok.n_synergies_ == 3 and ok.force_r_[3] > 0.9 and 4 in ok.force_r_
