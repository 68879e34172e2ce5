"""KinodynamicTransfer: a demonstration → one robot :class:`~kdtransfer.tracking.Reference` a trial.

The paper's procedure (Sec. II-III), built from the library's stages:

1. **Kinetic part.** ``kd.io.align_session`` (moving-average envelope, summed mat force F_h,
   every trial resampled to the camera's clock and concatenated: M is 16 × K; each channel
   divided by its reference, ``emg_reference``, default its rms over the session,
   :mod:`kdtransfer.emg.reference`) →
   ``kd.synergy.SynergyExtractor`` (NMF; n by ``rank_rule``, default the VAF increment at the
   noise floor, ``"vaf"`` the paper's 90 % rule) → the activation curves
   are rescaled (``activation_scaling``, below) → ``kd.synergy.select_force_synergy``, eq. (2)
   ``argmax_i F_h c_iᵀ`` → ``kd.synergy.ForceCommand``, eq. (3) ``F̂ = α c_F`` (α = 20, or
   fitted to F_h by least squares with ``calibrate_alpha=True``, the paper's future work).
2. **Kinematic part.** ``kd.tracking.FingertipFilter`` per trial (Kalman + RTS, outliers gated)
   → ``kd.tracking.SurfaceCalibration`` (camera → surface frame, fitted on all trials, or the
   session's known transform) → ``kd.tracking.retime`` (time-optimal along arc length within
   the drawing limits, sampled at ``reference_rate``), which also carries F̂ through the same
   time warp.

**Activation scale.** NMF fixes W C but not the split of scale between W and C. W keeps
unit-norm columns and each activation curve is divided by a per-synergy scale s_i fixed at fit
time, ĉ_i = c_i / s_i, so that M ≈ W diag(s) Ĉ with s = ``synergy_scale_``. The default law
``activation_scaling="paper"`` is the paper's unit-norm activation referred to its 16 × 939
matrix, s_i = rms(c_i) · √939 (:mod:`kdtransfer.synergy.scaling`): it does not depend on the
clock rate or the number of trials, so α = 20 N keeps the paper's meaning on any recording.
``"max"`` divides by the session maximum instead, ``"none"`` keeps the envelope units of
``SynergyExtractor``. F̂ always saturates at ``max_force`` (default 10 N).

The fitted model is saved as one versioned ``.npz`` (:mod:`kdtransfer.pipeline.model_file`).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.datasets.session import Demonstration
from kdtransfer.emg.reference import CHANNEL_REFERENCES, channel_reference
from kdtransfer.exceptions import NotFittedError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.io import AlignedSession, align_session
from kdtransfer.pipeline import recalibration
from kdtransfer.pipeline.model_file import read_model, write_model
from kdtransfer.synergy import (
    DEFAULT_ALPHA,
    DEFAULT_MAX_FORCE,
    DEFAULT_RANK_RULE,
    SCALING_LAWS,
    ForceCalibration,
    ForceCommand,
    OnlineActivation,
    SynergyExtractor,
    activation_scale,
    select_force_synergy,
)
from kdtransfer.synergy.donning import RotationReport
from kdtransfer.tracking import (
    CartesianLimits,
    FingertipFilter,
    FingertipTrack,
    Reference,
    RetimingReport,
    SurfaceCalibration,
    retime,
)
from kdtransfer.tracking.joint_speed import (
    joint_speed_cap,
)

SCALINGS = SCALING_LAWS
CALIBRATIONS = ("fit", "session")
SELECTIONS = ("dot", "pearson")
POOR_FORCE_CORRELATION = 0.5  # Pearson r of ĉ_F with F_h below which fit warns
FORCE_R_GAIN = 0.05  # fit warns when n + 1 synergies raise the force synergy's r by this much


class KinodynamicTransfer:
    """Fit the force and position commands of a demonstration (scikit-learn style).

    Args:
        n_synergies: fixed number of synergies, or None for ``rank_rule``.
        rank_rule: rule for n (``kd.synergy.RANK_RULES``; default ``"noise_floor"``, ``"vaf"``
            is the paper's 90 % rule).
        vaf_threshold: VAF of the ``"vaf"`` rules, in (0, 1] (paper: 0.90).
        n_replicates: NMF restarts per rank (≥ 1).
        max_synergies: largest rank of the sweep (None: all 16; 8, the default, lets the
            noise-floor rule find up to n = 4-5 and keeps ``fit`` at a few seconds).
        random_state: seed of the NMF restarts.
        selection: force-synergy rule, ``"dot"`` (eq. (2)) or ``"pearson"``.
        alpha: gain α of eq. (3), N per unit (normalised) activation (paper: 20).
        calibrate_alpha: replace α by the least-squares fit of α ĉ_F to F_h.
        activation_scaling: ``"paper"``, ``"max"`` or ``"none"`` (module docstring).
        emg_reference: per-channel EMG reference, ``"rms"`` (default: the envelope's rms over
            the session, stable as trials are added) or ``"max"`` (the paper's channel maximum;
            :mod:`kdtransfer.emg.reference`).
        max_force: saturation of F̂, N, finite (default 10 N).
        window_s: EMG moving-average window, s.
        rate: common clock of the aligned session, Hz (None: the camera rate).
        filter_params: keyword arguments of ``FingertipFilter`` (None: its defaults).
        calibration: ``"fit"`` (plane fitted on the fingertip tracks) or ``"session"`` (the
            session's ``meta["camera_to_surface"]``, e.g. from a checkerboard).
        drawing_offset, drawing_rotation_deg, drawing_scale: where the drawing goes on the
            robot's mat (``SurfaceCalibration`` mapping; m, degrees, ratio).
        limits: Cartesian limits of the retimed path (None: ``CartesianLimits()``).
        reference_rate: sample rate of the references, Hz (the controller's 1 kHz).
        retime_tolerance: allowed deviation of the retimed path from the human one, m.
        joint_speed_margin: the retimed path is slowed where the Kinova Gen2 would need more
            than this fraction of a joint speed limit (pen perpendicular to the default mat;
            ``kd.tracking.joint_speed.joint_speed_cap``; the retiming report's ``status`` says
            when it did); None: no joint-speed check.

    Fitted attributes: ``aligned_`` (AlignedSession), ``extractor_``, ``components_`` (W, 16 × n,
    unit-norm columns), ``synergy_scale_`` (n,), ``activations_`` (Ĉ, n × K), ``n_synergies_``,
    ``vaf_curve_``, ``force_synergy_`` (index), ``force_r_`` ({n: r, n + 1: r}, Pearson r of
    the force synergy's activation with F_h at the chosen n and one more), ``alpha_``,
    ``force_command_``,
    ``alpha_calibration_`` (ForceCalibration of the least-squares α, always computed; None
    only for a loaded model without it),
    ``force_hat_`` (F̂ on the aligned clock, N), ``emg_scale_``, ``emg_rate_``, ``tracks_``,
    ``calibration_`` (SurfaceCalibration), ``labels_``; :meth:`references` and
    :meth:`retiming` give the per-trial outputs.
    """

    def __init__(
        self,
        *,
        n_synergies: int | None = None,
        vaf_threshold: float = 0.90,
        n_replicates: int = 10,
        max_synergies: int | None = 8,
        rank_rule: str = DEFAULT_RANK_RULE,
        random_state: int | None = 0,
        selection: str = "dot",
        alpha: float = DEFAULT_ALPHA,
        calibrate_alpha: bool = False,
        activation_scaling: str = "paper",
        emg_reference: str = "rms",
        max_force: float = DEFAULT_MAX_FORCE,
        window_s: float = 0.1,
        rate: float | None = None,
        filter_params: dict[str, Any] | None = None,
        calibration: str = "fit",
        drawing_offset: tuple[float, float] = (0.0, 0.0),
        drawing_rotation_deg: float = 0.0,
        drawing_scale: float = 1.0,
        limits: CartesianLimits | None = None,
        reference_rate: float = 1000.0,
        retime_tolerance: float = 1e-3,
        joint_speed_margin: float | None = 0.9,
    ) -> None:
        self.n_synergies = n_synergies
        self.vaf_threshold = vaf_threshold
        self.n_replicates = n_replicates
        self.max_synergies = max_synergies
        self.rank_rule = rank_rule
        self.random_state = random_state
        self.selection = selection
        self.alpha = alpha
        self.calibrate_alpha = calibrate_alpha
        self.activation_scaling = activation_scaling
        self.emg_reference = emg_reference
        self.max_force = max_force
        self.window_s = window_s
        self.rate = rate
        self.filter_params = filter_params
        self.calibration = calibration
        self.drawing_offset = drawing_offset
        self.drawing_rotation_deg = drawing_rotation_deg
        self.drawing_scale = drawing_scale
        self.limits = limits
        self.reference_rate = reference_rate
        self.retime_tolerance = retime_tolerance
        self.joint_speed_margin = joint_speed_margin

    # ------------------------------------------------------------------ parameters
    def get_params(self) -> dict[str, Any]:
        """The constructor arguments as JSON-compatible values."""
        lim = self.limits
        return {
            "n_synergies": self.n_synergies,
            "vaf_threshold": float(self.vaf_threshold),
            "n_replicates": int(self.n_replicates),
            "max_synergies": self.max_synergies,
            "rank_rule": self.rank_rule,
            "random_state": self.random_state,
            "selection": self.selection,
            "alpha": float(self.alpha),
            "calibrate_alpha": bool(self.calibrate_alpha),
            "activation_scaling": self.activation_scaling,
            "emg_reference": self.emg_reference,
            "max_force": float(self.max_force),
            "window_s": float(self.window_s),
            "rate": self.rate,
            "filter_params": dict(self.filter_params or {}),
            "calibration": self.calibration,
            "drawing_offset": [float(v) for v in self.drawing_offset],
            "drawing_rotation_deg": float(self.drawing_rotation_deg),
            "drawing_scale": float(self.drawing_scale),
            "limits": None
            if lim is None
            else {k: float(getattr(lim, k)) for k in ("max_speed", "max_acceleration", "max_jerk")},
            "reference_rate": float(self.reference_rate),
            "retime_tolerance": float(self.retime_tolerance),
            "joint_speed_margin": None
            if self.joint_speed_margin is None
            else float(self.joint_speed_margin),
        }

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> KinodynamicTransfer:
        """Inverse of :meth:`get_params` (unknown keys raise ParameterError)."""
        p = dict(params)
        if p.get("limits") is not None:
            p["limits"] = CartesianLimits(**p["limits"])
        if "drawing_offset" in p:
            p["drawing_offset"] = tuple(p["drawing_offset"])
        try:
            return cls(**p)
        except TypeError as exc:
            raise ParameterError(f"KinodynamicTransfer: {exc}") from None

    def _check_params(self) -> None:
        m = self.joint_speed_margin
        if m is not None and not (isinstance(m, int | float) and 0.0 < m <= 1.0):
            raise ParameterError(f"joint_speed_margin must be None or in (0, 1], got {m!r}")
        if self.activation_scaling not in SCALINGS:
            raise ParameterError(
                f"activation_scaling must be one of {SCALINGS}, got {self.activation_scaling!r}"
            )
        if self.emg_reference not in CHANNEL_REFERENCES:
            raise ParameterError(
                f"emg_reference must be one of {CHANNEL_REFERENCES}, got {self.emg_reference!r}"
            )
        if self.selection not in SELECTIONS:
            raise ParameterError(f"selection must be one of {SELECTIONS}, got {self.selection!r}")
        if self.calibration not in CALIBRATIONS:
            raise ParameterError(
                f"calibration must be one of {CALIBRATIONS}, got {self.calibration!r}"
            )
        if self.max_force is None or not (np.isfinite(self.max_force) and self.max_force > 0):
            raise ParameterError(
                f"max_force must be a finite force > 0 N (F̂ always saturates), got "
                f"{self.max_force!r}"
            )
        if not (np.isfinite(self.alpha) and self.alpha > 0):
            raise ParameterError(f"alpha must be finite and > 0 (N per unit), got {self.alpha}")
        if not (np.isfinite(self.reference_rate) and 10.0 <= self.reference_rate <= 10_000.0):
            raise ParameterError(
                f"reference_rate must be in [10, 1e4] Hz, got {self.reference_rate}"
            )

    # ------------------------------------------------------------------ fitting
    def fit(self, session: Demonstration) -> KinodynamicTransfer:
        """Fit synergies, force synergy, α, fingertip tracks and the calibration; returns self.

        The per-trial paths are retimed on first use by :meth:`references` / :meth:`reference`.
        """
        self._check_params()
        if not isinstance(session, Demonstration) or not session.trials:
            raise ParameterError("fit needs a Demonstration with at least one trial")
        _check_channels(session, len(session.channel_names), "its channel_names")
        aligned = self._align(session)
        ext = SynergyExtractor(
            n_synergies=self.n_synergies,
            vaf_threshold=self.vaf_threshold,
            n_replicates=self.n_replicates,
            max_synergies=self._max_rank(aligned),
            random_state=self.random_state,
            rank_rule=self.rank_rule,
        ).fit(aligned.M)
        self.aligned_: AlignedSession = aligned
        self.extractor_ = ext
        self.components_ = np.asarray(ext.components_, dtype=float)
        self.synergy_scale_ = activation_scale(ext.activations_, self.activation_scaling)
        self.activations_ = ext.activations_ / self.synergy_scale_[:, None]
        self.n_synergies_ = int(ext.n_synergies_)
        self.vaf_curve_ = np.asarray(ext.vaf_curve_, dtype=float)
        self.force_synergy_ = select_force_synergy(
            self.activations_,
            aligned.force,
            self.selection,  # type: ignore[arg-type]
        )
        c_f = self.activations_[self.force_synergy_]
        self.force_r_ = self._force_r_by_rank(ext, aligned.force)
        # F_h ≥ 0 and ĉ ≥ 0, so a non-positive least-squares gain means F_h = 0 throughout:
        # eq. (2) cannot tell the force synergy, and calibrate raises (ParameterError).
        cal = ForceCommand(self.alpha).calibrate(c_f, aligned.force)
        self.alpha_calibration_: ForceCalibration | None = cal
        if cal.r < POOR_FORCE_CORRELATION:
            warnings.warn(
                f"the force synergy's activation correlates only r = {cal.r:.2f} with F_h: the "
                "force command is poorly determined (demonstrate weak and strong presses over "
                "several trials)",
                stacklevel=2,
            )
        alpha = cal.alpha if self.calibrate_alpha else float(self.alpha)
        self.force_command_ = ForceCommand(alpha, max_force=self.max_force)
        self.alpha_ = float(alpha)
        self.force_hat_ = self.force_command_(c_f)
        self.emg_scale_ = np.asarray(aligned.emg_scale, dtype=float)
        self.emg_rate_ = float(session.emg_rate)
        self.labels_ = list(aligned.labels)
        self.n_fit_samples_ = int(aligned.n_samples)
        flt = FingertipFilter(**(self.filter_params or {}))
        self.tracks_: list[FingertipTrack] = [flt.filter_trial(tr) for tr in session.trials]
        self.calibration_ = self._fit_calibration(session, self.tracks_)
        self._paths: dict[int, tuple[Reference, RetimingReport]] = {}
        return self

    def _align(self, session: Demonstration) -> AlignedSession:
        """The session on the common clock, each channel divided by its ``emg_reference``."""
        if self.emg_reference == "max":  # the channel maximum at the EMG rate, as align_session
            return align_session(session, rate=self.rate, window_s=self.window_s)
        raw = align_session(session, rate=self.rate, window_s=self.window_s, normalize=None)
        ref = channel_reference(raw.M, self.emg_reference)
        return dataclasses.replace(raw, M=raw.M / ref[:, None], emg_scale=ref)

    def _force_r_by_rank(self, ext: SynergyExtractor, force: FloatArray) -> dict[int, float]:
        """Pearson r of the selected force synergy's activation with F_h at n and n + 1.

        Warns when n + 1 synergies follow the force much better (r higher by
        ``FORCE_R_GAIN``): the rank rule may have merged the force synergy with another.
        """
        n = int(ext.n_synergies_)
        out: dict[int, float] = {}
        for rank in (n, n + 1):
            if rank not in ext.solutions_:
                continue
            c = ext.solutions_[rank][1]
            i = select_force_synergy(c, force, self.selection)  # type: ignore[arg-type]
            ok = c[i].std() > 0 and force.std() > 0
            out[rank] = float(np.corrcoef(c[i], force)[0, 1]) if ok else 0.0
        if n + 1 in out and out[n + 1] >= out[n] + FORCE_R_GAIN:
            warnings.warn(
                f"with n = {n + 1} synergies the force synergy follows F_h much better "
                f"(r = {out[n + 1]:.2f} against {out[n]:.2f} at n = {n}); consider "
                f"n_synergies={n + 1} or another rank_rule",
                stacklevel=3,
            )
        return out

    def _max_rank(self, aligned: AlignedSession) -> int | None:
        if self.max_synergies is None:
            return None
        return int(min(self.max_synergies, aligned.M.shape[0], aligned.M.shape[1]))

    def _mapping(self) -> dict[str, Any]:
        return {
            "offset": tuple(self.drawing_offset),
            "rotation_deg": float(self.drawing_rotation_deg),
            "scale": float(self.drawing_scale),
        }

    def _fit_calibration(
        self, session: Demonstration, tracks: list[FingertipTrack]
    ) -> SurfaceCalibration:
        if self.calibration == "session":
            transform = session.camera_to_surface
            if transform is None:
                raise ParameterError(
                    "calibration='session' needs meta['camera_to_surface'] in the session; "
                    "use calibration='fit'"
                )
            return SurfaceCalibration.from_transform(transform, **self._mapping())
        points = [tr.position[:, tr.valid] for tr in tracks if tr.valid.sum() >= 2]
        if not points:
            raise ParameterError("no trial has a fingertip track of at least 2 valid frames")
        return SurfaceCalibration(**self._mapping()).fit(points)

    def _path(self, track: FingertipTrack, j: int) -> tuple[Reference, RetimingReport]:
        """Retimed surface-frame path of one trial (force 0), with its report."""
        if track.valid.sum() < 2:
            raise ParameterError(f"trial {j}: fewer than 2 valid fingertip frames")
        xy = self.calibration_.to_drawing(track.position[:, track.valid])
        cap = None
        if self.joint_speed_margin is not None:
            from kdtransfer.sim.runner import default_robot

            cap = joint_speed_cap(default_robot(), margin=self.joint_speed_margin)
        return retime(
            track.t[track.valid],
            xy,
            limits=self.limits,
            rate=self.reference_rate,
            tolerance=self.retime_tolerance,
            speed_cap=cap,
        )

    @staticmethod
    def _with_force(
        path: Reference, report: RetimingReport, t: FloatArray, force: FloatArray
    ) -> Reference:
        """The path with F̂ carried through the retiming's time warp: F̂(τ(t)), clipped at 0."""
        return path.with_force(np.clip(np.interp(report.human_t, t, force), 0.0, None))

    def _check_fitted(self, attr: str = "components_") -> None:
        if not hasattr(self, attr):
            raise NotFittedError("KinodynamicTransfer is not fitted; call fit(session) or load()")

    # ------------------------------------------------------------------ outputs
    def force_hat(self, alpha: float | None = None) -> FloatArray:
        """F̂ = α ĉ_F on the aligned clock of the fitted session, N (α: default ``alpha_``)."""
        self._check_fitted("aligned_")
        c_f = self.activations_[self.force_synergy_]
        if alpha is None:
            return self.force_hat_
        return ForceCommand(alpha, max_force=self.max_force)(c_f)

    def retiming(self, j: int) -> RetimingReport:
        """The retiming report of trial ``j`` of the fitted session (retimed on first use)."""
        return self._trial_path(j)[1]

    def _trial_path(self, j: int) -> tuple[Reference, RetimingReport]:
        self._check_fitted("tracks_")
        if not 0 <= j < len(self.tracks_):
            raise ParameterError(f"trial index must be in [0, {len(self.tracks_) - 1}], got {j}")
        if j not in self._paths:
            self._paths[j] = self._path(self.tracks_[j], j)
        return self._paths[j]

    def reference(self, j: int, alpha: float | None = None) -> Reference:
        """The Reference of trial ``j`` of the fitted session (F̂ with ``alpha`` if given)."""
        path, report = self._trial_path(j)
        sl = self.aligned_.trial_slice(j)
        return self._with_force(path, report, self.aligned_.t[sl], self.force_hat(alpha)[sl])

    def references(self, alpha: float | None = None) -> list[Reference]:
        """One Reference per trial of the fitted session: xy path in the surface frame (m) and
        F̂ (N) on the reference clock. Paths are retimed on first use (~0.5 s a trial)."""
        self._check_fitted()
        if not hasattr(self, "tracks_"):
            raise NotFittedError(
                "a loaded model holds no session; call transform(session) for its references"
            )
        return [self.reference(j, alpha) for j in range(len(self.tracks_))]

    def transform(
        self,
        session: Demonstration,
        trials: Sequence[int] | None = None,
        *,
        check_donning: bool = True,
    ) -> list[Reference]:
        """References for a new session with the fitted W, scales, α and calibration.

        ``trials``: indices of the trials to transform (default all), in the order given. Each
        trial is processed on its own (the EMG reference is the fitted one), so a subset gives
        the same references as the whole session.

        ``check_donning``: first find the circular electrode rotation of each 8-channel
        armband that best explains the session on W (:mod:`kdtransfer.synergy.donning`),
        apply it and keep the report in ``donning_``; raises ``DonningError`` when no rotation
        fits (VAF below the fitted VAF less 0.04, ``recalibration.donning_floor``).
        """
        self._check_fitted()
        if trials is not None:
            n = session.n_trials
            if any(not 0 <= int(j) < n for j in trials):
                raise ParameterError(f"trials must be indices in [0, {n - 1}], got {list(trials)}")
            session = dataclasses.replace(session, trials=[session.trials[int(j)] for j in trials])
        _check_channels(session, self.components_.shape[0], "the fitted model")
        # Envelopes in raw units, then the demonstration's per-channel reference. (Passing the
        # array as align_session(normalize=...) trips over `normalize == "max"` in io.)
        aligned = align_session(session, rate=self.rate, window_s=self.window_s, normalize=None)
        m_raw = aligned.M
        self.donning_: RotationReport | None = None
        if check_donning:
            self.donning_ = recalibration.check_donning(self, m_raw)
            if self.donning_ is not None:
                m_raw = m_raw[self.donning_.order]
        c = self.activations(m_raw / self.emg_scale_[:, None])
        force_hat = self.force_command_(c[self.force_synergy_])
        flt = FingertipFilter(**(self.filter_params or {}))
        refs = []
        for j, trial in enumerate(session.trials):
            path, report = self._path(flt.filter_trial(trial), j)
            sl = aligned.trial_slice(j)
            refs.append(self._with_force(path, report, aligned.t[sl], force_hat[sl]))
        return refs

    def activations(self, envelopes: ArrayLike) -> FloatArray:
        """Scaled activations Ĉ (n, k) of normalised envelopes (16, k), exact NNLS on W."""
        self._check_fitted()
        return (
            OnlineActivation(self.components_).transform(envelopes) / self.synergy_scale_[:, None]
        )

    def recalibrate(
        self, session: Demonstration, *, fit_alpha: bool | None = None
    ) -> recalibration.RecalibrationReport:
        """Re-fit the channel scales (and α) on a short session, W unchanged
        (:mod:`kdtransfer.pipeline.recalibration`); returns what changed."""
        self._check_fitted()
        return recalibration.recalibrate(self, session, fit_alpha)

    def online_activation(self) -> OnlineActivation:
        """A causal raw-EMG → activation stream for live use (divide by ``synergy_scale_``)."""
        self._check_fitted()
        return OnlineActivation(
            self.components_, emg_scale=self.emg_scale_, fs=self.emg_rate_, window_s=self.window_s
        )

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path, overwrite: bool = True) -> Path:
        """Write the fitted model to ``path`` (.npz, atomic; see :mod:`.model_file`)."""
        self._check_fitted()
        return write_model(self, Path(path), overwrite)

    @classmethod
    def load(cls, path: str | Path) -> KinodynamicTransfer:
        """Read a model written by :meth:`save`; raises ModelFormatError on a bad file."""
        return read_model(cls, Path(path))

    def __repr__(self) -> str:
        fitted = (
            f", fitted: n={self.n_synergies_}, force synergy {self.force_synergy_}, "
            f"alpha={self.alpha_:.4g}"
            if hasattr(self, "components_")
            else ""
        )
        return (
            f"KinodynamicTransfer(alpha={self.alpha}, calibrate_alpha={self.calibrate_alpha}"
            f"{fitted})"
        )


def _check_channels(session: Demonstration, d: int, what: str) -> None:
    """Every trial's EMG must have ``d`` rows (channels); ShapeError naming the trial if not."""
    for j, tr in enumerate(session.trials):
        rows = np.shape(tr.emg)[0] if np.ndim(tr.emg) == 2 else None
        if rows != d:
            raise ShapeError(
                f"trial {j} ({tr.label}): EMG has {rows} channels (shape {np.shape(tr.emg)}); "
                f"{what} needs {d} channels × samples"
            )
