"""SetpointClock: the staleness and time-stamp rules both controllers share."""

from __future__ import annotations

import math

import pytest

from kdtransfer.control.shared.setpoint_clock import SetpointClock
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ControllerStatus


def test_repeated_stamps_hold_then_latch_until_reset():
    clock = SetpointClock(dt=0.01, stale_timeout=0.05, latch_timeout=0.1)
    assert clock.check(0.0) is None
    results = [clock.check(0.0) for _ in range(12)]
    # stale time 0.01 … 0.04: fine; 0.05 … 0.09: hold; 0.10: latched (float sums: ±1 tick)
    first_stale = next(i for i, r in enumerate(results) if r is not None)
    assert first_stale in (3, 4, 5)
    assert results[first_stale][0] is ControllerStatus.STALE_SETPOINT
    latched = next(i for i, r in enumerate(results) if r and r[0] is ControllerStatus.FAULT_LATCHED)
    assert latched in (8, 9, 10)
    assert clock.latched
    # a fresh stamp does not clear the latch by itself; reset does
    clock.check(1.0)
    assert clock.latched
    clock.reset()
    assert not clock.latched and clock.stale_time == 0.0
    assert clock.check(0.5) is None  # no previous stamp after reset


def test_a_new_stamp_resets_the_stale_time():
    clock = SetpointClock(dt=0.01, stale_timeout=0.03, latch_timeout=0.1)
    clock.check(0.0)
    clock.check(0.0)
    clock.check(0.0)
    assert clock.stale_time == pytest.approx(0.02)
    assert clock.check(0.01) is None
    assert clock.stale_time == 0.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "1.0", True, [0.0]])
def test_non_numeric_or_non_finite_stamps_are_invalid(bad):
    clock = SetpointClock(dt=1e-3, stale_timeout=0.05, latch_timeout=0.25)
    status, reason = clock.check(bad)
    assert status is ControllerStatus.INVALID_SETPOINT
    assert "not finite" in reason


def test_time_going_back_is_invalid_and_none_is_untimed():
    clock = SetpointClock(dt=1e-3, stale_timeout=0.05, latch_timeout=0.25)
    assert clock.check(1.0) is None
    status, reason = clock.check(0.5)
    assert status is ControllerStatus.INVALID_SETPOINT and "backwards" in reason
    for _ in range(1000):
        assert clock.check(None) is None  # untimed setpoints are never stale
    assert not clock.latched


@pytest.mark.parametrize("stale, latch", [(0.0, 0.1), (0.2, 0.1), (0.1, 11.0), ("0.1", 0.2)])
def test_bad_timeouts_are_rejected(stale, latch):
    with pytest.raises(ParameterError, match="stale_timeout"):
        SetpointClock(dt=1e-3, stale_timeout=stale, latch_timeout=latch)
