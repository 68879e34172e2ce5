"""Any EMG system: 200 Hz (Myo), 1 kHz and 2 kHz (e.g. a Delsys), in counts or volts.

One recording is generated at 2 kHz (pilot generator, 20-450 Hz interference pattern) and
decimated (scipy.signal.decimate, zero-phase FIR) to 1 kHz and 200 Hz, so all three are
versions of the same muscle activity.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.signal import decimate

import kdtransfer as kd
from kdtransfer.exceptions import ParameterError

RATES = (200.0, 1000.0, 2000.0)
VOLTS_PER_COUNT = 1e-5  # an arbitrary ADC scale: the checks must not depend on it


def _decimated(session: kd.datasets.Demonstration, factor: int) -> kd.datasets.Demonstration:
    if factor == 1:
        return session
    trials = [
        dataclasses.replace(
            tr,
            emg=decimate(tr.emg, factor, ftype="fir", axis=1, zero_phase=True),
            emg_t=tr.emg_t[::factor],
        )
        for tr in session.trials
    ]
    return dataclasses.replace(session, trials=trials, emg_rate=session.emg_rate / factor)


@pytest.fixture(scope="module")
def sessions() -> dict[float, kd.datasets.Demonstration]:
    base = kd.datasets.pilot_session(0, emg_rate=2000.0)
    return {rate: _decimated(base, round(2000.0 / rate)) for rate in RATES}


def test_the_same_synergies_at_200_hz_1_khz_and_2_khz(sessions) -> None:
    fits = {
        r: kd.KinodynamicTransfer(n_synergies=3, n_replicates=3).fit(s) for r, s in sessions.items()
    }
    w_ref = fits[200.0].components_
    for rate in (1000.0, 2000.0):
        cos = fits[rate].components_.T @ w_ref
        rows, cols = linear_sum_assignment(-cos)
        assert cos[rows, cols].min() >= 0.98, (rate, cos[rows, cols].round(4))
        f_ref, f = fits[200.0], fits[rate]
        assert f.force_synergy_ == rows[cols == f_ref.force_synergy_][0]


@pytest.mark.parametrize("rate", RATES)
@pytest.mark.parametrize("units", ["counts", "V"])
def test_channel_quality_at_any_rate_and_unit(sessions, rate, units) -> None:
    s = sessions[rate]
    raw = s.trials[7].emg * (VOLTS_PER_COUNT if units == "V" else 1.0)
    fs = s.emg_rate
    assert kd.emg.channel_quality(raw, fs, units=units).ok
    bad = raw.copy()
    i0 = int(1.0 * fs)
    bad[4, i0:] = bad[4, i0]  # lift-off after 1 s: a constant reading (~2 s)
    # gain far too high: pinned at the ADC's rails (the Myo's in counts; in volts an ADC range
    # the check is not told about)
    lo, hi = (-128.0, 127.0) if units == "counts" else (-0.3 * np.abs(raw[10]).max(),) * 2
    bad[10] = np.clip(8.0 * raw[10], lo, abs(hi))
    report = kd.emg.channel_quality(bad, fs, units=units)
    assert report.bad_channels == [4, 10], report.summary()
    assert report.channels[4].flat and not report.channels[4].saturated
    assert report.channels[4].longest_flat_s == pytest.approx(s.trials[7].emg_t[-1] - 1.0, abs=0.3)
    assert report.channels[10].saturated


def test_volts_with_count_thresholds_would_mark_everything_flat(sessions) -> None:
    """What the relative rule fixes: 0.5 'counts' is a huge threshold for data in volts."""
    raw = sessions[1000.0].trials[7].emg * VOLTS_PER_COUNT
    assert len(kd.emg.channel_quality(raw, 1000.0, units="counts").bad_channels) == 16
    assert kd.emg.channel_quality(raw, 1000.0, units="V").ok


def _roughness(env: np.ndarray) -> float:
    """Mean over channels of std(first difference) / mean: the envelope's sample-to-sample noise."""
    return float(np.mean(np.std(np.diff(env, axis=1), axis=1) / env.mean(axis=1)))


@pytest.mark.parametrize("rate", [1000.0, 2000.0])
def test_envelope_window_is_in_seconds_at_any_rate(sessions, rate) -> None:
    """The 0.1 s envelope of one recording follows the same curve at 200 Hz, 1 kHz and 2 kHz;
    taking 2 kHz data for 200 Hz (the old silent default) makes the window 10× too short."""
    tr200, tr = sessions[200.0].trials[8], sessions[rate].trials[8]
    ref = kd.emg.envelope(tr200.emg, 200.0, 0.1, normalize="max")

    def on_200(fs: float) -> np.ndarray:
        env = kd.emg.envelope(tr.emg, fs, 0.1, normalize="max")
        return np.vstack([np.interp(tr200.emg_t, tr.emg_t, ch) for ch in env])

    right, wrong = on_200(rate), on_200(200.0)
    r_right = np.mean([np.corrcoef(a, b)[0, 1] for a, b in zip(ref, right, strict=True)])
    r_wrong = np.mean([np.corrcoef(a, b)[0, 1] for a, b in zip(ref, wrong, strict=True)])
    assert r_right > 0.9 and r_wrong < r_right - 0.05
    # measured: 0.5× the 200 Hz envelope's roughness with the right fs, 2.3× (1 kHz) and
    # 4.2× (2 kHz) with fs = 200
    assert _roughness(right) < _roughness(ref) < 0.5 * _roughness(wrong)
    stream = kd.emg.CausalEnvelope(16, rate, 0.1, scale=None)
    assert stream.n_window == round(0.1 * rate)


def test_fs_is_required_for_raw_emg() -> None:
    x = np.random.default_rng(0).standard_normal((2, 400))
    with pytest.raises(TypeError):
        kd.emg.envelope(x, normalize=None)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        kd.emg.channel_quality(x)  # type: ignore[call-arg]
    with pytest.raises(TypeError):
        kd.emg.CausalEnvelope(2, scale=None)  # type: ignore[call-arg]
    for bad in (None, 0.0, -200.0, float("nan")):
        with pytest.raises(ParameterError, match="fs must be the EMG sampling rate"):
            kd.emg.envelope(x, bad, normalize=None)  # type: ignore[arg-type]
        with pytest.raises(ParameterError, match="fs must be the EMG sampling rate"):
            kd.emg.channel_quality(x, bad)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="units"):
        kd.emg.channel_quality(x, 200.0, units="volts")
