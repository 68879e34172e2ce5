"""The sEMG linear envelope: DC removal, optional band-pass/notch, rectification, moving average.

For raw EMG ``x`` (channels × samples) at ``fs`` Hz the envelope is

    e_i(t) = (1/N) Σ_{τ ∈ window(t)} | (h * (x_i − m_i))(τ) |,   N = round(window_s · fs)

with ``m_i`` the channel's DC level, ``h`` the optional band-pass (Butterworth, order 4) and
mains notch (IIR notch, Q = 30), and ``window(t)`` either centred on t (offline, zero phase:
filters run forwards and backwards) or the N samples ending at t (``causal=True``: every filter
runs forwards only and the DC level is the exponentially weighted mean, time constant
``DC_TAU_S``, of the samples so far). The paper uses exactly rectification + moving average.

``fs`` is required: an EMG system's rate (Myo 200 Hz, Delsys Trigno ~2 kHz, ...) decides the
window length in samples, the filters and the DC time constant, and a wrong rate silently
changes them all. Every length is given in seconds.

Normalisation must be chosen (``normalize`` has no default): it divides each channel by a
reference amplitude so that loud electrodes do not dominate the factorisation, either a given
per-channel reference (``normalize=array``, e.g. ``AlignedSession.emg_scale`` of the
demonstration, or the envelope peak of a maximal voluntary contraction), the call's own maximum
(``normalize="max"``: only for a whole session at once — a call on one trial, or on a weak-only
recording, puts it at the level of the strongest, so F̂ comes out several times too high) or
None (raw envelope units). ``kd.io.align_session`` normalises a whole session with one
reference per channel.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.ndimage import uniform_filter1d
from scipy.signal import butter, filtfilt, iirnotch, lfilter, sosfilt, sosfiltfilt

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

DEFAULT_BANDPASS_HZ = (20.0, 90.0)  # valid at the Myo's 200 Hz (Nyquist 100 Hz)
DEFAULT_NOTCH_HZ = 50.0  # European mains; pass notch=60.0 for the Americas
NOTCH_Q = 30.0
BANDPASS_ORDER = 4
DC_TAU_S = 1.0  # time constant of the causal DC estimate, s

Normalize = Literal["max"] | None | ArrayLike


def as_emg(raw: ArrayLike, name: str = "raw") -> FloatArray:
    """Validate a (channels, samples) EMG array: 2-D, at least one sample, all finite."""
    x = np.asarray(raw, dtype=float)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[0] < 1 or x.shape[1] < 1:
        raise ShapeError(f"{name} must be (channels, samples) with both >= 1, got {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = np.argwhere(~np.isfinite(x))[0]
        raise NonFiniteError(
            f"{name} holds NaN/inf (first at channel {bad[0]}, sample {bad[1]}); "
            "check kd.emg.channel_quality and drop or repair the channel first"
        )
    return x


def check_rate(fs: object, name: str = "fs") -> float:
    """``fs`` as a float if it is a finite rate > 0 Hz; ParameterError naming it otherwise."""
    try:
        value = float(fs)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        value = float("nan")
    if fs is None or not np.isfinite(value) or value <= 0:
        raise ParameterError(
            f"{name} must be the EMG sampling rate, a finite number > 0 Hz (e.g. 200 for a Myo, "
            f"2000 for a Delsys Trigno), got {fs!r}"
        )
    return value


def window_samples(fs: float, window_s: float) -> int:
    """Moving-average length N = round(window_s · fs), validated to be ≥ 1."""
    if not np.isfinite(fs) or fs <= 0:
        raise ParameterError(f"fs must be a positive sampling rate in Hz, got {fs}")
    if not np.isfinite(window_s) or window_s <= 0:
        raise ParameterError(f"window_s must be > 0 s, got {window_s}")
    n = round(window_s * fs)
    if n < 1:
        raise ParameterError(f"window_s · fs = {window_s * fs:.3g} < 1 sample; use a longer window")
    return n


def bandpass_sos(fs: float, band: tuple[float, float]) -> FloatArray:
    """Second-order sections of the order-4 Butterworth band-pass ``band`` (Hz) at ``fs``."""
    lo, hi = float(band[0]), float(band[1])
    if not 0 < lo < hi < fs / 2:
        raise ParameterError(
            f"bandpass must satisfy 0 < low < high < fs/2 = {fs / 2:g} Hz, got {band}"
        )
    return np.asarray(butter(BANDPASS_ORDER, (lo, hi), btype="bandpass", fs=fs, output="sos"))


def notch_ba(fs: float, f0: float) -> tuple[FloatArray, FloatArray]:
    """Numerator/denominator of the IIR notch at ``f0`` Hz (Q = 30)."""
    if not 0 < f0 < fs / 2:
        raise ParameterError(f"notch frequency must be in (0, fs/2 = {fs / 2:g}) Hz, got {f0}")
    b, a = iirnotch(f0, NOTCH_Q, fs=fs)
    return np.asarray(b), np.asarray(a)


def resolve_filters(
    fs: float, bandpass: bool | tuple[float, float], notch: bool | float
) -> tuple[FloatArray | None, tuple[FloatArray, FloatArray] | None]:
    """Turn the ``bandpass`` / ``notch`` options into filter coefficients (or None)."""
    sos = None
    if bandpass is True:
        sos = bandpass_sos(fs, DEFAULT_BANDPASS_HZ)
    elif bandpass is not False and bandpass is not None:
        sos = bandpass_sos(fs, tuple(bandpass))  # type: ignore[arg-type]
    ba = None
    if notch is True:
        ba = notch_ba(fs, DEFAULT_NOTCH_HZ)
    elif notch is not False and notch is not None:
        ba = notch_ba(fs, float(notch))
    return sos, ba


def envelope(
    raw: ArrayLike,
    fs: float,
    window_s: float = 0.1,
    *,
    normalize: Normalize,
    bandpass: bool | tuple[float, float] = False,
    notch: bool | float = False,
    causal: bool = False,
) -> FloatArray:
    """The linear envelope of raw EMG, same shape (channels, samples), non-negative.

    Args:
        raw: raw EMG, (d, k) (a 1-D array is one channel); any units (Myo: int8 counts).
        fs: sampling rate of ``raw``, Hz (required).
        window_s: moving-average length, s (0.1 s = 20 samples at 200 Hz, 200 at 2 kHz).
        normalize: required; a per-channel reference amplitude (d,) in envelope units (e.g.
            ``AlignedSession.emg_scale``), "max" (each channel divided by its maximum over this
            call) or None (raw units).
        bandpass: False, True (``DEFAULT_BANDPASS_HZ`` = 20-90 Hz) or a (low, high) pair in Hz.
        notch: False, True (``DEFAULT_NOTCH_HZ`` = 50 Hz) or the mains frequency in Hz.
        causal: use only past samples (trailing window, forward filters, running DC estimate),
            as an online system must; the offline default is zero phase.

    Raises:
        ShapeError, NonFiniteError, ParameterError on bad input or options.
    """
    x = as_emg(raw)
    check_rate(fs)
    n = window_samples(fs, window_s)
    sos, ba = resolve_filters(fs, bandpass, notch)
    if causal:
        x = x - _running_dc(x, fs)
        if sos is not None:
            x = sosfilt(sos, x, axis=1)
        if ba is not None:
            x = lfilter(ba[0], ba[1], x, axis=1)
        env = _trailing_mean(np.abs(x), n)
    else:
        x = x - x.mean(axis=1, keepdims=True)
        if sos is not None:  # scipy's default pad, shortened for very short records
            x = sosfiltfilt(sos, x, axis=1, padlen=min(x.shape[1] - 1, 3 * (2 * len(sos) + 1)))
        if ba is not None:
            x = filtfilt(ba[0], ba[1], x, axis=1, padlen=min(x.shape[1] - 1, 9))
        env = uniform_filter1d(np.abs(x), size=n, axis=1, mode="nearest")
    return normalize_channels(env, normalize)[0]


def normalize_channels(env: FloatArray, normalize: Normalize) -> tuple[FloatArray, FloatArray]:
    """Divide each channel of an envelope by its reference amplitude; returns (env, scale).

    ``scale`` (d,) holds the divisors (1 for ``normalize=None``). A channel whose maximum is 0
    (a dead channel) keeps scale 1 and stays 0 rather than becoming NaN.
    """
    env = np.asarray(env, dtype=float)
    d = env.shape[0]
    if normalize is None:
        scale = np.ones(d)
    elif isinstance(normalize, str):
        if normalize != "max":
            raise ParameterError(
                f"normalize must be 'max', None or a ({d},) array, got {normalize!r}"
            )
        scale = env.max(axis=1)
        scale = np.where(scale > 0, scale, 1.0)
    else:
        scale = np.asarray(normalize, dtype=float).reshape(-1)
        if scale.shape != (d,):
            raise ShapeError(f"normalize reference must have shape ({d},), got {scale.shape}")
        if not np.all(np.isfinite(scale)) or np.any(scale <= 0):
            raise ParameterError("normalize reference amplitudes must be finite and > 0")
    return env / scale[:, None], scale


def dc_weight(a: float, n: ArrayLike) -> FloatArray:
    """Total weight 1 − aⁿ of the exponential running mean after n ≥ 1 samples."""
    return np.asarray(-np.expm1(np.asarray(n, dtype=float) * np.log(a)), dtype=float)


def _running_dc(x: FloatArray, fs: float) -> FloatArray:
    """Causal DC estimate: the exponentially weighted mean (τ = DC_TAU_S) of the samples so far.

    m(n) = Σ_{k≤n} aⁿ⁻ᵏ (1 − a) x(k) / (1 − aⁿ⁺¹), a = exp(−1 / (τ fs)): the running mean
    started from zero and divided by its total weight, so the first estimates average every
    sample seen instead of trusting the first one (seeding the mean with x(0) left that one
    noisy sample's offset in the rectified signal for about τ).
    """
    a = float(np.exp(-1.0 / (DC_TAU_S * fs)))
    ema = lfilter([1.0 - a], [1.0, -a], x, axis=1)
    return np.asarray(ema / dc_weight(a, np.arange(1, x.shape[1] + 1)), dtype=float)


def _trailing_mean(x: FloatArray, n: int) -> FloatArray:
    """Mean of the last n samples (fewer at the start), per channel."""
    c = np.cumsum(x, axis=1)
    out = c.copy()
    out[:, n:] = c[:, n:] - c[:, :-n]
    counts = np.minimum(np.arange(1, x.shape[1] + 1), n)
    return np.asarray(out / counts, dtype=float)
