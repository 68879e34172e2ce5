"""Raw Myo EMG synthesised as activation-modulated noise from known muscle synergies.

Model (per channel i, EMG sample time t):

    a(t)   = W_m c(t) + p(t)                 muscle activity, W_m the generator's synergies,
                                             p a non-synergistic drive of each channel
    x_i(t) = g_i a_i(t) n_i(t) + b_i e_i(t) + d_i + h_i sin(2π f_mains t + φ_i)
    raw_i  = clip(round(x_i), -128, 127)      Myo int8 counts

with n_i a unit-variance band-limited Gaussian noise (the motor-unit interference pattern;
20-90 Hz at the Myo's 200 Hz, 20 Hz to min(450 Hz, 0.45 fs) at other rates ``fs``), g_i the
electrode gain (counts per unit activity; loud and quiet channels), b_i the baseline noise
(1-2 counts), d_i a small DC offset and h_i a weak mains pickup.

The three synergies (columns of W_m) follow the paper's placement, ch 1-8 upper arm and ch 9-16
forearm: index 0 presses the pen (finger/wrist flexors, ch 9-13, with some upper-arm support),
index 1 moves the arm left to right (shoulder/elbow, ch 1 and 4-8), index 2 holds the posture
and grip (wrist extensors ch 13-16 and ch 1-3). Each seed perturbs these templates.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import butter, sosfilt

from kdtransfer.datasets._synth_motion import smooth_noise
from kdtransfer.datasets.session import N_EMG_CHANNELS
from kdtransfer.interface.arrays import FloatArray

N_SYNERGIES = 3
FORCE_SYNERGY = 0
FORCE_REF = 8.0  # N, pressing force at which the force synergy's activation is 1
EMG_RATE = 200.0  # Hz, Myo armband
MAINS_HZ = 50.0


def interference_band(fs: float) -> tuple[float, float]:
    """Band of the synthetic interference pattern at ``fs`` Hz: 20 Hz to min(450, 0.45 fs) Hz."""
    return 20.0, min(450.0, 0.45 * fs)


# Templates (rows: channel 1..16, columns: synergy 0..2) before the per-seed perturbation.
_TEMPLATES = np.array(
    [
        # press, move, posture
        [0.10, 0.55, 0.35],
        [0.40, 0.10, 0.40],
        [0.35, 0.05, 0.45],
        [0.05, 0.70, 0.10],
        [0.10, 0.80, 0.05],
        [0.05, 0.65, 0.15],
        [0.15, 0.60, 0.05],
        [0.05, 0.45, 0.20],
        [0.80, 0.05, 0.10],
        [0.90, 0.10, 0.05],
        [0.85, 0.05, 0.15],
        [0.70, 0.15, 0.10],
        [0.60, 0.05, 0.45],
        [0.10, 0.10, 0.80],
        [0.05, 0.15, 0.90],
        [0.15, 0.05, 0.75],
    ]
)


def draw_synergies(rng: np.random.Generator, overlap: float = 1.0) -> FloatArray:
    """The generator's synergies W_m (16 × 3), unit-norm columns, perturbed per seed.

    Each channel's non-dominant template entries are scaled by ``overlap`` (1 = the templates,
    0 = every channel in one synergy only); then each entry is multiplied by a log-normal factor
    (σ = 0.25) and gets a small uniform floor (0-0.05), so the three synergies keep their
    anatomical character while their exact shapes change with the seed.
    """
    dominant = _TEMPLATES == _TEMPLATES.max(axis=1, keepdims=True)
    w = np.where(dominant, _TEMPLATES, overlap * _TEMPLATES)
    w = w * rng.lognormal(0.0, 0.25, _TEMPLATES.shape)
    w += rng.uniform(0.0, 0.05, _TEMPLATES.shape)
    return np.asarray(w / np.linalg.norm(w, axis=0), dtype=float)


def trial_activations(
    rng: np.random.Generator,
    t: FloatArray,
    force: FloatArray,
    speed: FloatArray,
    progress: FloatArray,
    *,
    emd_s: float,
    move_gain: float,
    move_tonic: float,
    move_progress: float,
    posture_gain: float,
    posture_mean: float,
    posture_std: float,
    posture_progress: float,
    posture_trial_spread: float,
) -> FloatArray:
    """True activations C (3 × len(t)) on the fine clock of one trial.

    - c_0 = F(t + emd) / FORCE_REF: the force synergy leads the force by the electromechanical
      delay ``emd_s`` (activation precedes force), no other dependence on the force.
    - c_1 = move_gain · (tonic + (1 − tonic)((1 − q) v/v_max + q s)): the arm reaching right,
      a mix (q = ``move_progress``) of the speed profile v and the drawn fraction s, since
      holding the hand further right takes more shoulder and elbow effort.
    - c_2 = posture_gain · L · (1 − p s) · max(mean + std · n(t), 0.02): the wrist/grip
      stabilisation, strongest near the body at the line's start (p = ``posture_progress``),
      wandering slowly (n a 2 Hz smooth noise) at a per-trial level L ~ U(1 ± spread).
    """
    c0 = np.interp(t + emd_s, t, force) / FORCE_REF
    v = speed / max(float(speed.max()), 1e-9)
    reach = (1.0 - move_progress) * v + move_progress * progress
    c1 = move_gain * (move_tonic + (1.0 - move_tonic) * reach)
    level = rng.uniform(1.0 - posture_trial_spread, 1.0 + posture_trial_spread)
    wander = np.maximum(posture_mean + posture_std * smooth_noise(rng, t.size), 0.02)
    c2 = posture_gain * level * (1.0 - posture_progress * progress) * wander
    return np.vstack([c0, c1, c2])


def private_activity(rng: np.random.Generator, n: int, level: float) -> FloatArray:
    """Non-synergistic activity of each channel (16 × n): ``level · max(0, 0.5 + 0.5 n_i(t))``.

    Every muscle also receives drive not shared with the others (and electrodes pick up
    their own crosstalk); this is what keeps a real VAF curve below 1 at the true rank.
    """
    if level <= 0:
        return np.zeros((N_EMG_CHANNELS, n))
    return level * np.maximum(0.5 + 0.5 * smooth_noise(rng, n, rows=N_EMG_CHANNELS), 0.0)


def synthesise_raw(
    rng: np.random.Generator,
    emg_t: FloatArray,
    activity: FloatArray,
    *,
    gain: FloatArray,
    baseline_std: FloatArray,
    dc_offset: FloatArray,
    mains_amplitude: FloatArray,
    mains_phase: FloatArray,
    fs: float = EMG_RATE,
) -> FloatArray:
    """Raw int8-valued EMG (16 × len(emg_t), float) from muscle activity at the EMG times.

    ``fs`` is the EMG rate (Hz) of ``emg_t``; it sets the band of the interference pattern.
    """
    k = emg_t.size
    pad = 200  # samples discarded while the band-pass filter settles
    sos = butter(4, interference_band(fs), btype="bandpass", fs=fs, output="sos")
    interference = sosfilt(sos, rng.standard_normal((N_EMG_CHANNELS, k + pad)), axis=1)
    interference = interference[:, pad:]
    interference /= interference.std(axis=1, keepdims=True)
    x = gain[:, None] * activity * interference
    x += baseline_std[:, None] * rng.standard_normal((N_EMG_CHANNELS, k))
    x += dc_offset[:, None]
    x += mains_amplitude[:, None] * np.sin(
        2 * np.pi * MAINS_HZ * emg_t[None, :] + mains_phase[:, None]
    )
    return np.asarray(np.clip(np.round(x), -128.0, 127.0), dtype=float)
