"""Kinematics and kinetics of one synthetic line-drawing trial (the pilot's hidden truth).

A trial on the fine clock (``FINE_RATE`` Hz) has three phases: the operator presses the pen down
(the force ramps up), draws a left-to-right line at a roughly constant pressing force, and lifts
the pen (the force ramps down). Everything here is in the *surface frame*: origin at the mat
centre, x along the drawing direction, y across it, z the outward surface normal, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import butter, sosfiltfilt

from kdtransfer.interface.arrays import FloatArray

FINE_RATE = 1000.0  # Hz, clock of the ground truth
_LOWPASS_SOS = butter(2, 2.0, fs=FINE_RATE, output="sos")  # 2 Hz smooth random processes


@dataclass
class TrialMotion:
    """Hidden truth of one trial on the fine clock.

    Attributes:
        t: fine-clock time stamps, s, from the trial start.
        force: pressing force F_h, N.
        pen: pen-tip (and fingertip xy) path in the surface frame, m, shape (3, len(t)); z is the
            fingertip height above the mat.
        speed: pen speed along the surface, m/s.
        progress: fraction of the line drawn, 0 → 1.
        t_move: (start, end) of the drawing movement, s.
    """

    t: FloatArray
    force: FloatArray
    pen: FloatArray
    speed: FloatArray
    progress: FloatArray
    t_move: tuple[float, float]


def smooth_noise(rng: np.random.Generator, n: int, rows: int | None = None) -> FloatArray:
    """Zero-mean, unit-std random process(es) band-limited to about 2 Hz.

    Returns shape (n,), or (rows, n) independent processes when ``rows`` is given.
    """
    shape = (n + 400,) if rows is None else (rows, n + 400)
    x = sosfiltfilt(_LOWPASS_SOS, rng.standard_normal(shape), axis=-1)[..., 200:-200]
    x = x - x.mean(axis=-1, keepdims=True)
    return np.asarray(x / (x.std(axis=-1, keepdims=True) + 1e-12), dtype=float)


def smoothstep(u: FloatArray) -> FloatArray:
    """Quintic ramp 0 → 1 on u ∈ [0, 1] (minimum-jerk shape), clamped outside."""
    u = np.clip(u, 0.0, 1.0)
    return np.asarray(u**3 * (10.0 - 15.0 * u + 6.0 * u**2), dtype=float)


def trial_motion(
    rng: np.random.Generator,
    *,
    duration: float,
    force_level: float,
    line_start: tuple[float, float],
    line_length: float,
    fingertip_height: float,
) -> TrialMotion:
    """Draw the truth of one trial.

    The force is ``force_level · ramp_up(t) · ramp_down(t) · (1 + 0.06 n(t))`` with n a 2 Hz
    smooth noise; the pen moves from ``line_start`` by ``line_length`` along +x with a
    minimum-jerk profile between the end of the press ramp and the start of the release ramp,
    with a sideways wobble of about 1 mm and a slow fingertip height wobble of about 2 mm.
    """
    n = round(duration * FINE_RATE) + 1
    t = np.arange(n) / FINE_RATE
    t_on = rng.uniform(0.08, 0.18)
    ramp_up = rng.uniform(0.25, 0.35)
    ramp_down = rng.uniform(0.2, 0.3)
    t_off = duration - rng.uniform(0.05, 0.12) - ramp_down
    envelope = smoothstep((t - t_on) / ramp_up) * (1.0 - smoothstep((t - t_off) / ramp_down))
    force = force_level * envelope * (1.0 + 0.06 * smooth_noise(rng, n))
    force = np.maximum(force, 0.0)

    t0 = t_on + ramp_up * rng.uniform(0.7, 1.0)
    t1 = t_off + ramp_down * rng.uniform(0.0, 0.2)
    progress = smoothstep((t - t0) / (t1 - t0))
    x = line_start[0] + line_length * progress
    y = line_start[1] + 0.001 * smooth_noise(rng, n) + rng.uniform(-0.002, 0.002) * progress
    z = fingertip_height + 0.002 * smooth_noise(rng, n)
    pen = np.vstack([x, y, z])
    speed = np.hypot(np.gradient(x, t), np.gradient(y, t))
    return TrialMotion(
        t=t, force=force, pen=pen, speed=speed, progress=progress, t_move=(float(t0), float(t1))
    )
