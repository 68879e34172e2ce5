"""kd.emg.envelope and the streaming CausalEnvelope."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError

FS = 200.0


def noise(amplitudes, k=4000, seed=0):
    rng = np.random.default_rng(seed)
    return np.asarray(amplitudes, float)[:, None] * rng.standard_normal((len(amplitudes), k))


def test_envelope_of_gaussian_noise_is_mean_absolute_value() -> None:
    x = noise([10.0, 40.0]) + np.array([[5.0], [-20.0]])  # with DC offsets
    env = kd.emg.envelope(x, FS, 0.1, normalize=None)
    assert env.shape == x.shape and np.all(env >= 0)
    expected = np.array([10.0, 40.0]) * np.sqrt(2 / np.pi)
    assert np.allclose(env[:, 100:-100].mean(axis=1), expected, rtol=0.03)
    # moving average of 20 samples: relative std of the envelope ≈ 0.755 / sqrt(20)
    rel = env[:, 100:-100].std(axis=1) / env[:, 100:-100].mean(axis=1)
    assert np.allclose(rel, 0.755 / np.sqrt(20), rtol=0.25)


def test_envelope_follows_amplitude_modulation() -> None:
    t = np.arange(2000) / FS
    amp = 5 + 30 * (np.sin(2 * np.pi * 0.5 * t) > 0)
    x = amp * np.random.default_rng(1).standard_normal(t.size)
    env = kd.emg.envelope(x, FS, 0.1, normalize=None)[0]
    assert np.corrcoef(env, amp)[0, 1] > 0.9


def test_max_normalisation_and_reference() -> None:
    x = noise([3.0, 50.0])
    env = kd.emg.envelope(x, FS, normalize="max")
    assert np.allclose(env.max(axis=1), 1.0)
    raw_env = kd.emg.envelope(x, FS, normalize=None)
    ref = np.array([2.0, 4.0])
    assert np.allclose(kd.emg.envelope(x, FS, normalize=ref), raw_env / ref[:, None])
    normed, scale = kd.emg.normalize_channels(np.zeros((2, 5)), "max")
    assert np.all(normed == 0) and np.all(scale == 1)  # dead channel: no NaN


def test_bandpass_removes_motion_artefact_and_notch_removes_mains() -> None:
    t = np.arange(4000) / FS
    emg = noise([5.0])[0]
    artefact = 60 * np.sin(2 * np.pi * 2.0 * t)  # 2 Hz cable/motion artefact
    mains = 40 * np.sin(2 * np.pi * 50.0 * t)
    clean = kd.emg.envelope(emg, FS, normalize=None, bandpass=True)[0]
    with_art = kd.emg.envelope(emg + artefact, FS, normalize=None, bandpass=True)[0]
    no_filter = kd.emg.envelope(emg + artefact, FS, normalize=None)[0]
    assert abs(with_art.mean() / clean.mean() - 1) < 0.05
    assert no_filter.mean() > 5 * clean.mean()
    plain = kd.emg.envelope(emg, FS, normalize=None)[0]
    notched = kd.emg.envelope(emg + mains, FS, normalize=None, notch=True)[0]
    assert abs(notched[200:-200].mean() / plain[200:-200].mean() - 1) < 0.1
    assert kd.emg.envelope(emg + mains, FS, normalize=None)[0].mean() > 3 * plain.mean()
    # 60 Hz mains, and the causal variants run too
    m60 = 40 * np.sin(2 * np.pi * 60.0 * t)
    n60 = kd.emg.envelope(emg + m60, FS, normalize=None, notch=60.0, causal=True)[0]
    assert abs(n60[400:].mean() / plain[400:].mean() - 1) < 0.15


def test_causal_envelope_uses_only_the_past() -> None:
    x = noise([10.0, 20.0], k=600)
    y = x.copy()
    y[:, 300:] = 100 * np.random.default_rng(5).standard_normal((2, 300))
    for kw in ({}, {"bandpass": True, "notch": True}):
        a = kd.emg.envelope(x, FS, causal=True, normalize=None, **kw)
        b = kd.emg.envelope(y, FS, causal=True, normalize=None, **kw)
        assert np.array_equal(a[:, :300], b[:, :300])
        assert not np.allclose(a[:, 300:], b[:, 300:])
    # the offline (zero-phase, centred) envelope does look ahead
    a = kd.emg.envelope(x, FS, normalize=None)
    b = kd.emg.envelope(y, FS, normalize=None)
    assert not np.allclose(a[:, 280:300], b[:, 280:300])


@pytest.mark.parametrize("kw", [{}, {"bandpass": True}, {"bandpass": (30.0, 80.0), "notch": 50.0}])
def test_streaming_equals_offline_causal_for_any_chunking(kw) -> None:
    x = kd.datasets.pilot_session(0).trials[6].emg
    scale = np.linspace(5, 20, 16)
    ref = kd.emg.envelope(x, FS, causal=True, normalize=scale, **kw)
    stream = kd.emg.CausalEnvelope(16, FS, scale=scale, **kw)
    rng = np.random.default_rng(0)
    out, j = [], 0
    while j < x.shape[1]:
        n = int(rng.integers(1, 40))
        out.append(stream.process(x[:, j : j + n]))
        j += n
    assert np.allclose(np.concatenate(out, axis=1), ref, rtol=1e-10, atol=1e-12)
    stream.reset()
    singles = np.column_stack([stream.update(x[:, i]) for i in range(50)])
    assert np.allclose(singles, ref[:, :50], rtol=1e-10, atol=1e-12)


def test_bad_input_and_options_are_rejected() -> None:
    x = noise([1.0, 1.0], k=100)
    bad = x.copy()
    bad[1, 7] = np.nan
    with pytest.raises(NonFiniteError, match="channel 1, sample 7"):
        kd.emg.envelope(bad, FS, normalize=None)
    with pytest.raises(ShapeError):
        kd.emg.envelope(np.zeros((2, 3, 4)), FS, normalize=None)
    with pytest.raises(ParameterError, match="window"):
        kd.emg.envelope(x, FS, window_s=0.0, normalize=None)
    with pytest.raises(ParameterError, match="fs/2"):
        kd.emg.envelope(x, FS, bandpass=(20.0, 120.0), normalize=None)
    with pytest.raises(ParameterError, match="notch"):
        kd.emg.envelope(x, FS, notch=150.0, normalize=None)
    with pytest.raises(ParameterError):
        kd.emg.envelope(x, FS, normalize="rms")
    with pytest.raises(ShapeError):
        kd.emg.envelope(x, FS, normalize=np.ones(3))
    with pytest.raises(ParameterError):
        kd.emg.envelope(x, FS, normalize=np.array([1.0, 0.0]))
    with pytest.raises(ShapeError):
        kd.emg.CausalEnvelope(2, FS, scale=None).process(np.zeros((3, 5)))


def test_causal_dc_estimate_is_not_seeded_by_the_first_sample() -> None:
    """A zero-mean stream whose first sample is a 40σ outlier: the causal DC level is the
    weighted mean of every sample so far, so the envelope is the noise's mean |x| within 15 %
    from 0.5 s on (seeding the DC level with the first sample left ≈ 24σ of offset there)."""
    x = noise([10.0, 20.0], k=1200)
    x[:, 0] = [400.0, -800.0]
    truth = np.sqrt(2 / np.pi) * np.array([10.0, 20.0])
    for env in (
        kd.emg.envelope(x, FS, causal=True, normalize=None),
        kd.emg.CausalEnvelope(2, FS, scale=None).process(x),
    ):
        late = env[:, round(0.5 * FS) :]
        assert np.all(np.abs(late.mean(axis=1) / truth - 1) < 0.15), late.mean(axis=1) / truth
        assert np.all(np.abs(late.max(axis=1) / truth - 1) < 0.6)
    assert np.allclose(kd.emg.CausalEnvelope(2, FS, scale=None).update(x[:, 0]), 0.0)
