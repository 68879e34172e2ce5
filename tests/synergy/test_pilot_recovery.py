"""Issue 3's done-when checks on the pilot session over 20 seeds.

One pass per seed: pilot → align (30 Hz) → SynergyExtractor (VAF rule, n = 1..4, 2 replicates
and tol 1e-3 to keep the suite fast — the VAF curve agrees with the default settings to 1e-4;
the benchmark runs the full 10 replicates) → match to the truth → select the force
synergy → F̂ = 20 ĉ_F (ĉ on the paper's scale, ``kd.synergy.activation_scale``). The
individual tests read the collected numbers.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import kdtransfer as kd

SEEDS = range(20)


def one_seed(seed: int) -> dict:
    s = kd.datasets.pilot_session(seed)
    a = kd.io.align_session(s)
    ext = kd.synergy.SynergyExtractor(
        n_replicates=2,
        max_synergies=4,
        tol=1e-3,
        random_state=seed,
        rank_rule="vaf",
        early_stop=False,
    ).fit(a.M)
    w, c = ext.components_, ext.activations_
    cos = w.T @ s.synergies if w.shape[1] == 3 else (ext.solutions_[3][0].T @ s.synergies)
    rows, cols = linear_sum_assignment(-cos)
    to_truth = dict(zip(rows.tolist(), cols.tolist(), strict=True))
    i_dot = kd.synergy.select_force_synergy(c, a.force, method="dot")
    i_pearson = kd.synergy.select_force_synergy(c, a.force, method="pearson")
    c_hat = c[i_dot] / kd.synergy.activation_scale(c[i_dot : i_dot + 1])[0]  # the paper's scale
    f_hat = kd.synergy.ForceCommand(alpha=20.0)(c_hat)
    per_trial = [f_hat[a.trial_slice(j)].mean() for j in range(a.n_trials)]
    return {
        "n": ext.n_synergies_,
        "vaf": ext.vaf_curve_,
        "cos": cos[rows, cols],
        "dot_ok": to_truth.get(i_dot) == s.force_synergy,
        "pearson_ok": to_truth.get(i_pearson) == s.force_synergy,
        "r": np.corrcoef(f_hat, a.truth_force)[0, 1],
        "weak": [m for m, lab in zip(per_trial, a.labels, strict=True) if lab == "weak"],
        "strong": [m for m, lab in zip(per_trial, a.labels, strict=True) if lab == "strong"],
    }


@pytest.fixture(scope="module")
def results() -> list[dict]:
    return [one_seed(seed) for seed in SEEDS]


def test_vaf_rule_finds_the_three_generator_synergies(results) -> None:
    assert [r["n"] for r in results] == [3] * len(SEEDS)
    curves = np.array([r["vaf"] for r in results])
    assert np.all(curves[:, 1] < 0.90) and np.all(curves[:, 2] >= 0.90)
    assert np.all(np.diff(curves, axis=1) > 0)


def test_recovered_synergies_match_the_truth(results) -> None:
    mean_cos = np.array([r["cos"].mean() for r in results])
    assert np.all(mean_cos >= 0.95), mean_cos.round(3)


def test_force_synergy_is_selected_in_every_seed(results) -> None:
    assert sum(r["dot_ok"] for r in results) == len(SEEDS)
    assert sum(r["pearson_ok"] for r in results) == len(SEEDS)


def test_force_command_correlates_with_the_true_force(results) -> None:
    r = np.array([res["r"] for res in results])
    assert np.all(r >= 0.9), r.round(3)


def test_strong_trials_command_clearly_more_force_than_weak(results) -> None:
    """As in the paper's Fig. 5: with α = 20, F̂_strong is clearly above F̂_weak."""
    for res in results:
        assert min(res["strong"]) > max(res["weak"])
        assert np.mean(res["strong"]) > 1.8 * np.mean(res["weak"])


@pytest.mark.parametrize("seed", [0, 5, 11])
def test_transform_on_held_out_trials_keeps_the_force_correlation(seed) -> None:
    s = kd.datasets.pilot_session(seed)
    a = kd.io.align_session(s)
    held_out = [4, 9]  # the last weak and the last strong trial
    train = a.select([j for j in range(a.n_trials) if j not in held_out])
    test = a.select(held_out)
    ext = kd.synergy.SynergyExtractor(n_synergies=3, n_replicates=2, random_state=seed).fit(train.M)
    i = kd.synergy.select_force_synergy(ext.activations_, train.force)
    r_fit = np.corrcoef(ext.activations_[i], train.truth_force)[0, 1]
    c_new = ext.transform(test.M)[i]
    r_new = np.corrcoef(c_new, test.truth_force)[0, 1]
    assert r_fit >= 0.9 and r_new >= 0.9
    assert abs(r_new - r_fit) < 0.05
    # the strong held-out trial gets the larger command
    f_hat = kd.synergy.ForceCommand()(c_new / kd.synergy.activation_scale(ext.activations_)[i])
    assert f_hat[test.trial_slice(1)].mean() > 1.8 * f_hat[test.trial_slice(0)].mean()
