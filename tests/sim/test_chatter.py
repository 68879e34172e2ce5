"""Chatter: short contact gaps are counted, long ones are not, the flag needs three."""

from __future__ import annotations

import numpy as np

from kdtransfer.sim.chatter import CHATTER_MIN_GAPS, chatter_metrics, contact_gaps

DT = 1e-3


def _trace(gaps_ms: list[int], n: int = 2000) -> np.ndarray:
    c = np.ones(n, dtype=bool)
    for k, g in enumerate(gaps_ms):
        start = 100 + 150 * k
        c[start : start + g] = False
    return c


def test_gaps_are_measured_inside_the_mask_only():
    c = _trace([1, 5, 40])
    mask = np.ones_like(c)
    np.testing.assert_array_equal(contact_gaps(c, mask), [1, 5, 40])
    mask[:300] = False  # the first two gaps start outside
    np.testing.assert_array_equal(contact_gaps(c, mask), [40])


def test_short_gaps_count_as_chatter_and_three_raise_the_flag():
    c = _trace([1, 3, 14, 15, 100])  # 15 ms and longer: a loss the controller sees
    m = chatter_metrics(c, np.ones_like(c), DT)
    assert m == {"contact_chatter": 3, "chatter": 1.0}
    two = chatter_metrics(_trace([2, 2]), np.ones(2000, dtype=bool), DT)
    assert two == {"contact_chatter": 2, "chatter": 0.0}
    assert CHATTER_MIN_GAPS == 3
    clean = chatter_metrics(np.ones(2000, dtype=bool), np.ones(2000, dtype=bool), DT)
    assert clean == {"contact_chatter": 0, "chatter": 0.0}
