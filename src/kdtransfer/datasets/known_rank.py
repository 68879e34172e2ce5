"""EMG envelopes made of a known number of synergies, with realistic noise: the ground truth
for checking a rank rule (``kd.synergy`` picks n without knowing it; here n is known).

``known_rank_session(n, seed)`` returns (M, W, C): M (16 × ~940) the max-normalised 0.1 s
envelope on a 30 Hz clock, as ``kd.io.align_session`` makes it, of raw EMG synthesised like a
Myo recording:

    a(t)  = W_m c(t) + p(t) + b                      muscle activity (16 channels)
    raw_i = clip(round(g_i a_i(t) n_i(t) + σ_i e_i(t) + d_i), −128, 127)   int8 counts

- W_m (16 × n): the 16 channels are dealt out at random into n groups of near-equal size
  (every muscle belongs to one synergy), a synergy's own channels get U(0.6, 1) and every
  other entry U(0, 0.25) (overlap, crosstalk); columns unit-norm.
- c_j(t): ten 3 s "trials" at 1 kHz, each activation a smooth ~2 Hz random process passed
  through a soft rectifier, with a per-trial level U(0.4, 1.2) and a tonic floor of 0.05
  (muscles rarely fall silent while drawing); the processes are independent across
  synergies.
- p(t) = 0.12 · max(0, 0.5 + 0.5 n_i(t)): each channel's own, non-synergistic drive; b = 0.05
  a tonic baseline shared by every channel (the posture of the whole arm).
- n_i: unit-variance 20-90 Hz band-limited Gaussian noise (the interference pattern), g_i such
  that the channel's peak envelope is 25-40 counts, σ_i = 1-2 counts of baseline noise, d_i a
  DC offset within ±1 count — the pilot's Myo settings (``kd.datasets.PilotConfig``).

The envelope noise, the private drive and the tonic baseline are what make the uncentred VAF
curve flatten early: together they come close to 90 % with fewer synergies than were used.
"""

from __future__ import annotations

import numpy as np

from kdtransfer.datasets import _synth_emg as synth
from kdtransfer.datasets._synth_motion import smooth_noise
from kdtransfer.emg.envelope import envelope

D = 16
FS = 200.0
TRIAL_S = 3.1
N_TRIALS = 10
CLOCK = 30.0


def draw_w(rng: np.random.Generator, n: int) -> np.ndarray:
    """W_m (16 × n), unit-norm columns, each channel dominant in exactly one synergy."""
    w = rng.uniform(0.0, 0.25, (D, n))
    for j, own in enumerate(np.array_split(rng.permutation(D), n)):
        w[own, j] = rng.uniform(0.6, 1.0, own.size)
    return w / np.linalg.norm(w, axis=0)


def activations(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    """n independent smooth non-negative activation curves on k samples (one trial)."""
    x = smooth_noise(rng, k, rows=n)
    c = np.log1p(np.exp(2.0 * x)) / 2.0  # soft rectifier, mean ≈ 0.4
    level = rng.uniform(0.4, 1.2, (n, 1))
    return np.asarray(0.05 + level * c, dtype=float)


def known_rank_session(n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, W_m, C_fine) for a session of ``n`` synergies (see the module docstring)."""
    rng = np.random.default_rng(seed)
    w = draw_w(rng, n)
    peak = rng.uniform(25.0, 40.0, D)
    baseline = rng.uniform(1.0, 2.0, D)
    dc = rng.uniform(-1.0, 1.0, D)
    k_fine = int(TRIAL_S * 1000)
    t_fine = np.arange(k_fine) / 1000.0
    trials_c = [activations(rng, n, k_fine) for _ in range(N_TRIALS)]
    acts = [
        w @ c + 0.12 * np.maximum(0.5 + 0.5 * smooth_noise(rng, k_fine, rows=D), 0.0) + 0.05
        for c in trials_c
    ]
    top = np.max([a.max(axis=1) for a in acts], axis=0)
    gain = peak / (top * np.sqrt(2 / np.pi))
    emg_t = np.arange(0.0, TRIAL_S, 1.0 / FS)
    clock = np.arange(0.0, TRIAL_S - 1e-9, 1.0 / CLOCK)
    pieces = []
    for a in acts:
        activity = np.vstack([np.interp(emg_t, t_fine, row) for row in a])
        raw = synth.synthesise_raw(
            rng,
            emg_t,
            activity,
            gain=gain,
            baseline_std=baseline,
            dc_offset=dc,
            mains_amplitude=np.zeros(D),
            mains_phase=np.zeros(D),
            fs=FS,
        )
        env = envelope(raw, FS, 0.1, normalize=None)
        pieces.append(np.vstack([np.interp(clock, emg_t, ch) for ch in env]))
    m = np.concatenate(pieces, axis=1)
    m = m / m.max(axis=1, keepdims=True)
    return m, w, np.concatenate(trials_c, axis=1)
