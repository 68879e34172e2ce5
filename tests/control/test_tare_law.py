"""The one tare law both controllers use (``kdtransfer.control.shared.force_tare``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from kdtransfer.control.admittance.force_sensor import TARE_MAX_BIAS, admittance_tare
from kdtransfer.control.shared.force_tare import ForceTare
from kdtransfer.control.shared.tick_monitor import (
    MAX_TARE_N,
    TARE_DEADBAND_N,
    TARE_TIME_S,
    TickMonitor,
)
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ContactPhase

DT = 0.01


def test_running_mean_is_the_mean_of_the_accepted_readings():
    rng = np.random.default_rng(0)
    tare = admittance_tare(DT)
    readings = 1.2 + 0.3 * rng.normal(size=400)
    readings[::37] = 5.0  # outside ±TARE_MAX_BIAS of zero: contacts or faults, not a bias
    accepted = [f for f in readings if tare.sample(float(f))]
    assert len(accepted) == np.count_nonzero(np.abs(readings) <= TARE_MAX_BIAS)
    assert tare.n == len(accepted)
    assert tare.bias == pytest.approx(np.mean(accepted), abs=1e-12)


def test_exponential_average_forgets_with_its_time_constant():
    tare = ForceTare(DT, TARE_TIME_S, MAX_TARE_N, TARE_DEADBAND_N, MAX_TARE_N, centred=True)
    for _ in range(200):
        tare.sample(0.4)
    assert tare.bias == pytest.approx(0.4, abs=1e-12)
    tare.sample(0.9)  # a step of 0.5 N moves the mean by dt/T of it once n > T/dt
    assert tare.mean == pytest.approx(0.4 + DT / TARE_TIME_S * 0.5, abs=1e-12)


def test_window_centred_on_the_mean_or_on_zero():
    centred = ForceTare(DT, math.inf, 3.0, 0.0, window=1.0, centred=True)
    on_zero = ForceTare(DT, math.inf, 3.0, 0.0, window=1.0, centred=False)
    for tare in (centred, on_zero):
        assert tare.sample(0.9)
    # 1.8 N is within 1 N of the mean (0.9) but not of zero
    assert centred.sample(1.8) and not on_zero.sample(1.8)
    assert centred.bias == pytest.approx(1.35) and on_zero.bias == pytest.approx(0.9)
    assert not centred.sample(math.nan) and not on_zero.sample(math.nan)


def test_dead_band_and_limit():
    tare = ForceTare(DT, math.inf, max_bias=0.5, deadband=0.05, window=10.0, centred=True)
    tare.sample(0.04)
    assert tare.mean == pytest.approx(0.04) and tare.bias == 0.0  # inside the dead band
    tare.sample(4.0)
    assert tare.mean == 0.5 and tare.bias == 0.5  # limited to ±max_bias
    tare.reset()
    assert (tare.bias, tare.mean, tare.n) == (0.0, 0.0, 0)


def test_hybrid_monitor_tares_only_in_approach_above_the_tare_height():
    mon = TickMonitor(1e-3, 15.0, math.inf)
    assert mon.tare(0.8, ContactPhase.DRAW, 0.05) == 0.8 and mon.bias == 0.0
    assert mon.tare(0.8, ContactPhase.APPROACH, 0.0) == 0.8 and mon.bias == 0.0
    assert mon.tare(0.8, ContactPhase.APPROACH, 0.05) == 0.0 and mon.bias == 0.8
    assert mon.tare(0.8 + 2 * MAX_TARE_N, ContactPhase.APPROACH, 0.05) == 2 * MAX_TARE_N
    assert mon.tare_outlier and mon.bias == 0.8


def test_bad_time_constant_is_named():
    with pytest.raises(ParameterError, match="time_constant"):
        ForceTare(DT, 0.0, 1.0, 0.0, 1.0, True)
