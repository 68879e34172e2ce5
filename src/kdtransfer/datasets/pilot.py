"""The embedded pilot session: a seeded synthetic demonstration of the paper's protocol.

``pilot_session(seed)`` returns a :class:`~kdtransfer.datasets.session.Demonstration` of ten
~3 s left-to-right lines, five pressed weakly (1-2 N) and then five strongly (5-8 N), recorded
by the paper's instruments:

- two Myo armbands, 16 channels at 200 Hz, int8 counts (quantised, clipped at -128/127; the
  loudest channel touches the rails on well under 1 % of strong-trial samples), generated as
  activation-modulated noise from 3 known synergies (see ``_synth_emg``), index 0 being the
  force synergy like the paper's w_1 (``PilotConfig.shuffle_synergies`` permutes them and
  ``Demonstration.force_synergy`` records where it went);
- the 16 × 10-cell mat at ``PilotConfig.mat_rate`` = 50 Hz, 10 mm pitch, newtons per cell, the
  pen footprint spread over a few cells (see ``_synth_mat``);
- the Azure Kinect fingertip at 30 Hz in the *camera* frame with ~1.5 mm jitter, confidence
  flags, dropouts (NaN columns; some trials have one contiguous ~200 ms gap) and 5-15 cm outliers
  whose frame indices are in ``TrialTruth.fingertip_outliers`` (see ``_synth_camera``).

Ground truth: ``Demonstration.synergies`` (16 × 3, unit-norm columns) and
``TrialTruth.activations`` are expressed in the space of the EMG envelope normalised to each
channel's session maximum — the space ``kd.emg.envelope`` works in — so that ``W C`` predicts
that envelope and the electrode gains cancel, up to two things the truth leaves out: each
channel's non-synergistic drive (``PilotConfig.private_level``) and a per-channel factor near 1
(the measured maximum includes envelope noise). The generator's own muscle-space synergies are
in ``meta["synergies_muscle"]``, with ``C_muscle = C / meta["activation_scale"][:, None]``.
The non-synergistic drive is what gives the VAF curve a realistic shape: over seeds 0-19 the
90 % rule picks n = 3 (mean VAF 0.825 / 0.886 / 0.924 / 0.936 for n = 1..4; see
tests/synergy/test_pilot_recovery.py).
``TrialTruth.force`` is the true pressing force (N) and ``TrialTruth.fingertip`` the true path
(camera frame), both on a 1 kHz clock; ``meta["camera_to_surface"]`` is the true 4 × 4 transform
``p_surface = R p_camera + t`` (surface frame: origin at the mat centre, x along the drawing
direction, z the outward normal).

Generating a session takes 60-125 ms on the shared 2-core development machine (mean 89 ms over
seeds 0-9: ``python -m benchmarks.synergy``, table 1).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from kdtransfer.datasets import _synth_camera as cam
from kdtransfer.datasets import _synth_emg as emg
from kdtransfer.datasets import _synth_mat as mat
from kdtransfer.datasets._synth_motion import FINE_RATE, trial_motion
from kdtransfer.datasets.session import (
    MAT_SHAPE,
    N_EMG_CHANNELS,
    Demonstration,
    Trial,
    TrialTruth,
)
from kdtransfer.exceptions import ParameterError


@dataclass(frozen=True)
class PilotConfig:
    """Parameters of the synthetic pilot (units in the names; ranges are uniform draws)."""

    n_weak: int = 5
    n_strong: int = 5
    duration_s: float = 3.1  # about 94 camera frames a trial, as in the paper's 16 × 939
    duration_jitter_s: float = 0.15
    weak_force_n: tuple[float, float] = (1.0, 2.0)
    strong_force_n: tuple[float, float] = (5.0, 8.0)
    emg_rate: float = emg.EMG_RATE
    mat_rate: float = 50.0
    camera_rate: float = 30.0
    # EMG
    peak_counts: tuple[float, float] = (25.0, 40.0)  # envelope-scale amplitude at peak activity
    baseline_std_counts: tuple[float, float] = (1.0, 2.0)
    dc_offset_counts: float = 1.0
    mains_counts: float = 1.5
    emd_s: float = 0.04  # electromechanical delay: EMG leads force
    synergy_overlap: float = 0.3  # weight of each channel's non-dominant synergies (0..1)
    move_gain: float = 0.55
    move_tonic: float = 0.0
    move_progress: float = 0.9
    posture_gain: float = 1.2
    posture_mean: float = 0.4
    posture_std: float = 0.4
    posture_progress: float = 0.8
    posture_trial_spread: float = 0.4
    private_level: float = 0.16  # non-synergistic activity per channel, synergy-activity units
    shuffle_synergies: bool = False
    # mat
    mat_pitch_m: float = 0.010
    footprint_std_m: float = 0.005
    mat_noise_n: float = 0.004
    mat_deadband_n: float = 0.012
    cell_gain_std: float = 0.03
    # drawing
    line_length_m: tuple[float, float] = (0.10, 0.12)
    fingertip_height_m: tuple[float, float] = (0.02, 0.03)
    # camera
    camera_height_m: float = 0.75
    mount_tilt_deg: float = 2.0
    camera_yaw_deg: float = 0.0
    jitter_m: float = 0.0015
    low_conf_rate: float = 0.08
    dropout_rate: float = 0.01
    outlier_rate: float = 0.015
    long_dropout_s: float = 0.2
    long_dropout_trials: int = 3

    def validate(self) -> None:
        """Raise ParameterError when a parameter is outside its valid range."""
        if self.n_weak < 0 or self.n_strong < 0 or self.n_weak + self.n_strong < 1:
            raise ParameterError("n_weak and n_strong must be >= 0 with at least one trial")
        if not 1.0 <= self.duration_s <= 20.0 or not 0 <= self.duration_jitter_s < 0.5:
            raise ParameterError("duration_s must be in [1, 20] s, duration_jitter_s in [0, 0.5)")
        for name in ("emg_rate", "mat_rate", "camera_rate"):
            if not 1.0 <= getattr(self, name) <= 5000.0:
                raise ParameterError(f"{name} must be in [1, 5000] Hz")
        if not 0.0 <= self.mount_tilt_deg <= 30.0:
            raise ParameterError("mount_tilt_deg must be in [0, 30] degrees")
        if not 0.0 <= self.jitter_m <= 0.05:
            raise ParameterError("jitter_m must be in [0, 0.05] m")
        for name in ("low_conf_rate", "dropout_rate", "outlier_rate"):
            if not 0.0 <= getattr(self, name) <= 0.5:
                raise ParameterError(f"{name} must be in [0, 0.5]")
        if not 0.0 < self.line_length_m[0] <= self.line_length_m[1] <= 0.14:
            raise ParameterError("line_length_m must be an increasing pair within (0, 0.14] m")


def pilot_session(
    seed: int = 0,
    config: PilotConfig | None = None,
    *,
    extra_seed: int | None = None,
    extra_forces: str = "fresh",
    **overrides: Any,
) -> Demonstration:
    """Generate the pilot demonstration for ``seed`` (same seed → identical session).

    Args:
        seed: seed of the numpy Generator driving every random draw.
        config: generator parameters; ``PilotConfig()`` by default.
        extra_seed: if given, ``n_weak`` weak and ``n_strong`` strong trials more are appended,
            drawn from ``numpy.random.default_rng(extra_seed)`` with the same subject (synergies,
            electrode gains, camera, line). The first trials are bit-identical to the session
            without ``extra_seed``, so a fit on more trials can be compared trial by trial.
        extra_forces: ``"fresh"`` (the extra trials draw their own press levels) or ``"same"``
            (trial k of the extra block presses at the level of trial k; everything else,
            duration, path, noise, is still drawn afresh).
        **overrides: field overrides of ``config``, e.g. ``mount_tilt_deg=0.0``.

    Returns:
        A Demonstration with ``n_weak`` weak trials then ``n_strong`` strong ones, each with
        ``truth`` filled, and the session-level truth in ``synergies``, ``force_synergy`` and
        ``meta`` (``camera_to_surface``, ``synergies_muscle``, ``activation_scale``, ``seed``,
        ``config``, ``channel_gain``).
    """
    cfg = replace(config or PilotConfig(), **overrides)
    cfg.validate()
    if extra_forces not in ("fresh", "same"):
        raise ParameterError(f"extra_forces must be 'fresh' or 'same', got {extra_forces!r}")
    rng = np.random.default_rng(seed)
    n_trials = cfg.n_weak + cfg.n_strong

    w_muscle = emg.draw_synergies(rng, cfg.synergy_overlap)
    perm = rng.permutation(emg.N_SYNERGIES) if cfg.shuffle_synergies else np.arange(3)
    w_muscle = w_muscle[:, perm]
    force_index = int(np.flatnonzero(perm == emg.FORCE_SYNERGY)[0])

    d = N_EMG_CHANNELS
    peak = rng.uniform(*cfg.peak_counts, d)
    subject = _Subject(
        baseline=rng.uniform(*cfg.baseline_std_counts, d),
        dc=rng.uniform(-cfg.dc_offset_counts, cfg.dc_offset_counts, d),
        mains=rng.uniform(0.0, cfg.mains_counts, d),
        mains_phase=rng.uniform(0.0, 2 * np.pi, d),
        cell_gain=1.0 + cfg.cell_gain_std * rng.standard_normal(MAT_SHAPE),
        t_cs=cam.camera_to_surface(
            rng, height=cfg.camera_height_m, tilt_deg=cfg.mount_tilt_deg, yaw_deg=cfg.camera_yaw_deg
        ),
        perm=perm,
    )
    length = rng.uniform(*cfg.line_length_m)
    x_start = -length / 2 + rng.uniform(-0.01, 0.01)
    y_line = rng.uniform(-0.02, 0.02)
    line = (x_start, y_line, length)
    long_gap = set(rng.choice(n_trials, size=min(cfg.long_dropout_trials, n_trials), replace=False))
    drives, levels = _trial_drives(rng, cfg, line, subject)

    # Electrode gain: the channel's peak envelope over the session reaches `peak` counts.
    activities = [w_muscle @ c + p for _, c, p in drives]
    max_activity = np.max([np.max(a, axis=1) for a in activities], axis=0)
    subject.gain = peak / (max_activity * np.sqrt(2 / np.pi))  # E|N(0, σ²)| = σ √(2/π)
    # Truth in the max-normalised envelope space: W_t C_t = diag(1/max a) W_m C.
    w_scaled = w_muscle / max_activity[:, None]
    act_scale = np.linalg.norm(w_scaled, axis=0)
    w_truth = w_scaled / act_scale

    trials = [
        _record_trial(rng, cfg, subject, k, motion, c, a_fine, k in long_gap, act_scale)
        for k, ((motion, c, _), a_fine) in enumerate(zip(drives, activities, strict=True))
    ]
    if extra_seed is not None:
        rng2 = np.random.default_rng(extra_seed)
        gaps2 = set(
            rng2.choice(n_trials, size=min(cfg.long_dropout_trials, n_trials), replace=False)
        )
        same = levels if extra_forces == "same" else None
        for k, (motion, c, p) in enumerate(_trial_drives(rng2, cfg, line, subject, same)[0]):
            rec = _record_trial(
                rng2, cfg, subject, k, motion, c, w_muscle @ c + p, k in gaps2, act_scale
            )
            trials.append(rec)

    meta: dict[str, Any] = {
        "source": "kdtransfer.datasets.pilot_session",
        "seed": int(seed),
        "extra_seed": None if extra_seed is None else int(extra_seed),
        "config": {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(cfg).items()},
        "camera_to_surface": subject.t_cs,
        "synergies_muscle": w_muscle,
        "activation_scale": act_scale,
        "channel_gain": subject.gain,
        "truth_rate": FINE_RATE,
        "line": {"x_start": float(x_start), "length": float(length), "y": float(y_line)},
        "mat_layout": "mat[k, i, j]: row i along surface x, column j along surface y; "
        "cell centre x=(i-7.5)*pitch, y=(j-4.5)*pitch",
    }
    return Demonstration(
        trials=trials,
        emg_rate=cfg.emg_rate,
        mat_rate=cfg.mat_rate,
        camera_rate=cfg.camera_rate,
        meta=meta,
        synergies=w_truth,
        force_synergy=force_index,
        mat_cell_pitch=cfg.mat_pitch_m,
    )


@dataclass
class _Subject:
    """What stays the same across the trials of one subject and set-up."""

    baseline: np.ndarray
    dc: np.ndarray
    mains: np.ndarray
    mains_phase: np.ndarray
    cell_gain: np.ndarray
    t_cs: np.ndarray
    perm: np.ndarray
    gain: np.ndarray | None = None


def _trial_drives(
    rng: np.random.Generator,
    cfg: PilotConfig,
    line: tuple[float, float, float],
    subject: _Subject,
    levels: list[float] | None = None,
) -> tuple[list[tuple[Any, np.ndarray, np.ndarray]], list[float]]:
    """Motion, true activations and private drive of every trial (weak ones first), and the
    press levels (N) drawn, or those given in ``levels``."""
    x_start, y_line, length = line
    out, used = [], []
    for k in range(cfg.n_weak + cfg.n_strong):
        strong = k >= cfg.n_weak
        if levels is None:
            level = rng.uniform(*(cfg.strong_force_n if strong else cfg.weak_force_n))
        else:
            level = levels[k]
        used.append(float(level))
        duration = cfg.duration_s + rng.uniform(-cfg.duration_jitter_s, cfg.duration_jitter_s)
        motion = trial_motion(
            rng,
            duration=duration,
            force_level=level,
            line_start=(x_start + rng.uniform(-0.003, 0.003), y_line + rng.uniform(-0.003, 0.003)),
            line_length=length + rng.uniform(-0.003, 0.003),
            fingertip_height=rng.uniform(*cfg.fingertip_height_m),
        )
        c = emg.trial_activations(
            rng,
            motion.t,
            motion.force,
            motion.speed,
            motion.progress,
            emd_s=cfg.emd_s,
            move_gain=cfg.move_gain,
            move_tonic=cfg.move_tonic,
            move_progress=cfg.move_progress,
            posture_gain=cfg.posture_gain,
            posture_mean=cfg.posture_mean,
            posture_std=cfg.posture_std,
            posture_progress=cfg.posture_progress,
            posture_trial_spread=cfg.posture_trial_spread,
        )
        private = emg.private_activity(rng, motion.t.size, cfg.private_level)
        out.append((motion, c[subject.perm], private))
    return out, used


def _record_trial(
    rng: np.random.Generator,
    cfg: PilotConfig,
    subject: _Subject,
    k: int,
    motion: Any,
    c: np.ndarray,
    a_fine: np.ndarray,
    long_gap: bool,
    act_scale: np.ndarray,
) -> Trial:
    """The instruments' recording of one trial (EMG, mat, camera) with its truth."""
    assert subject.gain is not None
    duration = float(motion.t[-1])
    emg_t = rng.uniform(0.0, 0.005) + np.arange(0.0, duration, 1.0 / cfg.emg_rate)
    emg_t = emg_t[emg_t <= duration]
    activity = np.vstack([np.interp(emg_t, motion.t, a) for a in a_fine])
    raw = emg.synthesise_raw(
        rng,
        emg_t,
        activity,
        gain=subject.gain,
        baseline_std=subject.baseline,
        dc_offset=subject.dc,
        mains_amplitude=subject.mains,
        mains_phase=subject.mains_phase,
        fs=cfg.emg_rate,
    )
    mat_t = _jittered_clock(rng, cfg.mat_rate, duration, 0.001)
    pen_xy = np.vstack([np.interp(mat_t, motion.t, motion.pen[i]) for i in range(2)])
    frames = mat.mat_frames(
        rng,
        np.interp(mat_t, motion.t, motion.force),
        pen_xy,
        pitch=cfg.mat_pitch_m,
        footprint_std=cfg.footprint_std_m,
        cell_gain=subject.cell_gain,
        noise_n=cfg.mat_noise_n,
        deadband_n=cfg.mat_deadband_n,
    )
    cam_t = _jittered_clock(rng, cfg.camera_rate, duration, 0.0005)
    truth_c = cam.surface_to_camera(motion.pen, subject.t_cs)
    at_frames = np.vstack([np.interp(cam_t, motion.t, p) for p in truth_c])
    meas = cam.measure_fingertip(
        rng,
        at_frames,
        jitter_m=cfg.jitter_m,
        low_conf_rate=cfg.low_conf_rate,
        dropout_rate=cfg.dropout_rate,
        outlier_rate=cfg.outlier_rate,
        long_dropout_frames=round(cfg.long_dropout_s * cfg.camera_rate) if long_gap else 0,
    )
    truth = TrialTruth(
        t=motion.t,
        activations=act_scale[:, None] * c,
        force=motion.force,
        fingertip=truth_c,
        fingertip_outliers=meas.outliers,
        fingertip_dropouts=meas.dropouts,
        fingertip_surface=motion.pen,
    )
    return Trial(
        label="strong" if k >= cfg.n_weak else "weak",
        emg_t=emg_t,
        emg=raw,
        mat_t=mat_t,
        mat=frames,
        fingertip_t=cam_t,
        fingertip=meas.xyz,
        fingertip_confidence=meas.confidence,
        truth=truth,
    )


def _jittered_clock(rng: np.random.Generator, rate: float, duration: float, std: float):
    """Frame times at ``rate`` Hz from a random start offset < 1 frame, with timing jitter."""
    n = int(np.floor(duration * rate))
    t = rng.uniform(0.0, 1.0 / rate) + np.arange(n) / rate
    t = t + np.clip(std * rng.standard_normal(n), -0.2 / rate, 0.2 / rate)
    return t[t <= duration]
