"""The per-channel EMG reference (kd.emg.reference): its law, and why not the maximum."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError


def test_rms_law_is_a_time_average() -> None:
    rng = np.random.default_rng(0)
    e = rng.uniform(0.0, 3.0, (4, 600))
    r = kd.emg.channel_reference(e)
    np.testing.assert_allclose(r, np.sqrt(np.mean(e**2, axis=1)))
    # the same record twice (twice the samples, same content): same reference
    np.testing.assert_allclose(kd.emg.channel_reference(np.tile(e, 3)), r)
    # a smooth envelope read on a 6.6x finer clock: the same reference within 0.5 %
    t30, t200 = np.linspace(0, 3, 91), np.linspace(0, 3, 601)
    curve = lambda t: 1.0 + np.sin(2.0 * t) ** 2  # noqa: E731
    coarse = kd.emg.channel_reference(curve(t30)[None])
    fine = kd.emg.channel_reference(curve(t200)[None])
    np.testing.assert_allclose(fine, coarse, rtol=5e-3)
    np.testing.assert_allclose(kd.emg.channel_reference(e, "max"), e.max(axis=1))
    # a dead channel keeps reference 1 (stays 0 after division)
    e[2] = 0.0
    assert kd.emg.channel_reference(e)[2] == 1.0


def test_bad_input_is_refused() -> None:
    with pytest.raises(ParameterError, match="'rms', 'max'"):
        kd.emg.channel_reference(np.ones((2, 5)), "median")
    with pytest.raises(ShapeError, match="channels, samples"):
        kd.emg.channel_reference(np.ones(5))
    with pytest.raises(NonFiniteError):
        kd.emg.channel_reference(np.array([[1.0, np.nan]]))
    with pytest.raises(ParameterError, match="non-negative"):
        kd.emg.channel_reference(np.array([[1.0, -0.5]]))


def test_the_maximum_moves_with_more_trials_and_the_rms_does_not() -> None:
    """Ten more trials of the same kind: the rms reference moves < 8 % on every channel (6 %
    measured), the channel maximum (an extreme-value statistic) by > 30 % on some (44 %)."""
    a10 = kd.io.align_session(kd.datasets.pilot_session(0), normalize=None)
    more = kd.datasets.pilot_session(0, extra_seed=1002, extra_forces="same")
    a20 = kd.io.align_session(more, normalize=None)
    rms = kd.emg.channel_reference(a20.M) / kd.emg.channel_reference(a10.M)
    peak = kd.emg.channel_reference(a20.M, "max") / kd.emg.channel_reference(a10.M, "max")
    assert np.max(np.abs(rms - 1.0)) < 0.08
    assert np.max(peak) > 1.3
