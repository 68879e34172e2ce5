"""Per-channel EMG quality checks."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import ParameterError, ShapeError


@pytest.fixture(scope="module")
def raw() -> np.ndarray:
    return kd.datasets.pilot_session(0).trials[7].emg.copy()


def test_pilot_channels_are_ok(raw) -> None:
    report = kd.emg.channel_quality(raw, 200.0)
    assert report.ok, report.summary()
    assert report.summary() == "all 16 channels ok"
    assert all(c.saturation_fraction < 0.01 for c in report.channels)


def test_saturation_flat_line_and_non_finite_are_reported_per_channel(raw) -> None:
    x = raw.copy()
    x[2] = np.clip(x[2] * 8, -128, 127)  # gain far too high: clipped at the rails
    x[5, 100:400] = 0.0  # 1.5 s of lift-off: constant reading
    x[9, 50] = np.nan
    x[12, 200:260] = 3.0  # 0.3 s flat: too short to flag with the 0.5 s default
    report = kd.emg.channel_quality(x, 200.0)
    assert report.bad_channels == [2, 5, 9]
    by = report.channels
    assert by[2].saturated and by[2].saturation_fraction > 0.05
    assert by[5].flat and by[5].longest_flat_s == pytest.approx(1.5, abs=0.15)
    assert by[9].non_finite == 1 and not by[9].flat and not by[9].saturated
    assert not by[12].flat and by[12].longest_flat_s > 0.1
    text = report.summary()
    assert "emg3: saturated" in text and "emg6: flat" in text and "emg10: 1 non-finite" in text
    assert "emg13" not in text


def test_quantisation_flicker_is_still_flat(raw) -> None:
    x = raw.copy()
    x[0, :300] = np.tile([0.0, 0.0, 0.0, 1.0], 75)  # dead electrode toggling one LSB
    assert kd.emg.channel_quality(x, 200.0).channels[0].flat


def test_custom_rails_and_names() -> None:
    x = np.vstack([np.full(400, 2047.0), np.random.default_rng(0).normal(0, 100, 400)])
    report = kd.emg.channel_quality(x, fs=1000.0, rails=(-2048.0, 2047.0), names=["a", "b"])
    assert report.channels[0].saturated and report.channels[0].name == "a"
    assert report.bad_channels == [0]


def test_bad_arguments() -> None:
    with pytest.raises(ShapeError):
        kd.emg.channel_quality(np.zeros((2, 2, 2)), 200.0)
    with pytest.raises(ParameterError):
        kd.emg.channel_quality(np.zeros((2, 10)), fs=-1)
    with pytest.raises(ParameterError):
        kd.emg.channel_quality(np.zeros((2, 10)), 200.0, rails=(5.0, -5.0))
    with pytest.raises(ShapeError):
        kd.emg.channel_quality(np.zeros((2, 10)), 200.0, names=["only one"])
