"""The sign rule of the force-synergy selection: the largest *signed* score wins.

An antagonist synergy relaxes as the hand presses (r = −1 with F_h). Choosing by |score| would
pick it, and the robot would then press hardest when the human presses least.
"""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd


@pytest.fixture
def force() -> np.ndarray:
    t = np.linspace(0.0, 3.0, 300)
    return 4.0 + 3.0 * np.sin(2 * np.pi * 0.7 * t) ** 2  # N, always pressing


def test_pearson_prefers_the_follower_over_the_antagonist(force) -> None:
    rng = np.random.default_rng(0)
    antagonist = 10.0 - force  # relaxes exactly as the hand presses: r = −1
    follower = 0.1 * force + 0.02 * rng.standard_normal(force.size)  # r ≈ 0.99
    unrelated = 1.0 + 0.1 * rng.standard_normal(force.size)
    c = np.vstack([antagonist, unrelated, follower])
    r = kd.synergy.force_synergy_scores(c, force, method="pearson")
    assert r[0] == pytest.approx(-1.0) and 0.98 < r[2] < 1.0
    assert abs(r[0]) > abs(r[2])  # so argmax(|r|) would choose the antagonist
    assert kd.synergy.select_force_synergy(c, force, method="pearson") == 2


def test_dot_prefers_the_largest_signed_product(force) -> None:
    """eq. (2) on signed curves (e.g. activations with their session mean removed)."""
    f = force - force.mean()
    antagonist = -3.0 * f  # a large curve moving against the force: F_h cᵀ < 0
    follower = f + 0.05 * np.random.default_rng(1).standard_normal(f.size)
    c = np.vstack([follower, antagonist])
    dot = kd.synergy.force_synergy_scores(c, f, method="dot")
    assert dot[1] < 0 < dot[0] and abs(dot[1]) > abs(dot[0])
    assert kd.synergy.select_force_synergy(c, f, method="dot") == 0
    # and with the antagonist listed first, the rule still returns the follower
    assert kd.synergy.select_force_synergy(c[::-1], f, method="dot") == 1
