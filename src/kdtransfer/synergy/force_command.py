"""The force command, eq. (3): F̂ = α c_F, with saturation, rate limit and gain calibration.

    F̂(t) = clip(α c_F(t), min_force, max_force),  |dF̂/dt| ≤ max_rate

α = 20 N by default, the paper's value, which it calls over-suppressed (safe but too weak); it
is N per unit of the activation scaled by :mod:`kdtransfer.synergy.scaling` (the paper's
unit-norm activation referred to its 939 samples), so it means the same at any clock rate. Its
stated future work is to calibrate α, which :meth:`ForceCommand.calibrate` does by least squares
against the mat force F_h of the demonstration:

    α* = argmin_{α>0} Σ_t (F_h(t) − α c_F(t))² = (c_F · F_h) / (c_F · c_F)

(or, with ``intercept=True``, the slope of an affine fit ``F_h ≈ α c_F + β``). The fit's r,
R², RMSE and the previous α are reported in a :class:`ForceCalibration`.

The rate limit is causal: sample j may move from sample j−1 by at most ``max_rate · dt``, and
the first sample starts from the limiter's state (0 N after construction or ``reset()``) so a
command never jumps onto the robot.

Saturation is always on: ``max_force`` defaults to :data:`DEFAULT_MAX_FORCE` = 10 N, above the
strongest press of the paper's protocol (the pilot's strong trials press 5-8 N) and below the
controllers' default force cap (15 N), so a mis-scaled activation (an unnormalised envelope, a
wrong ``emg_scale``) cannot command more than 10 N. Pass a larger finite value for other tasks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

DEFAULT_ALPHA = 20.0  # the paper's gain, N per unit activation
DEFAULT_MAX_FORCE = 10.0  # N, upper saturation of F̂ unless another finite value is given


@dataclass(frozen=True)
class ForceCalibration:
    """Result of :meth:`ForceCommand.calibrate`.

    Attributes:
        alpha: fitted gain α (> 0), N per unit activation.
        offset: fitted β, N (0 unless ``intercept=True``; not applied by the command).
        r: Pearson correlation of c_F with F_h.
        r2: coefficient of determination of F_h ≈ α c_F + β.
        rmse: root-mean-square residual, N.
        n_samples: number of samples fitted.
        previous_alpha: α before the calibration.
    """

    alpha: float
    offset: float
    r: float
    r2: float
    rmse: float
    n_samples: int
    previous_alpha: float


class ForceCommand:
    """F̂ = clip(α c, min_force, max_force) with an optional rate limit (eq. (3)).

    Args:
        alpha: gain α > 0, N per unit activation (paper: 20).
        max_force: upper saturation, N, finite (default :data:`DEFAULT_MAX_FORCE` = 10 N).
        min_force: lower saturation, N (default 0: a pen cannot pull).
        max_rate: rate limit, N/s (None: none); requires ``dt`` when used.
    """

    def __init__(
        self,
        alpha: float = DEFAULT_ALPHA,
        *,
        max_force: float = DEFAULT_MAX_FORCE,
        min_force: float = 0.0,
        max_rate: float | None = None,
    ) -> None:
        if not np.isfinite(alpha) or alpha <= 0:
            raise ParameterError(f"alpha must be finite and > 0, got {alpha}")
        if not np.isfinite(min_force):
            raise ParameterError(f"min_force must be a finite force in N, got {min_force}")
        if max_force is None or not (np.isfinite(max_force) and max_force > min_force):
            raise ParameterError(
                f"max_force must be a finite force in N above min_force ({min_force} N), got "
                f"{max_force!r}; F̂ always saturates (default {DEFAULT_MAX_FORCE} N)"
            )
        if max_rate is not None and not (np.isfinite(max_rate) and max_rate > 0):
            raise ParameterError(f"max_rate must be None or a finite rate > 0 N/s, got {max_rate}")
        self.alpha = float(alpha)
        self.max_force = float(max_force)
        self.min_force = float(min_force)
        self.max_rate = None if max_rate is None else float(max_rate)
        self.calibration_: ForceCalibration | None = None
        self.reset()

    def reset(self, value: float = 0.0) -> None:
        """Reset the rate limiter's state to ``value`` N."""
        self._last = float(value)

    def _saturate(self, f: FloatArray) -> FloatArray:
        return np.clip(f, self.min_force, self.max_force)

    def __call__(self, activation: ArrayLike, dt: float | None = None) -> FloatArray:
        """F̂ (N) for an activation curve (k,) (or a scalar); rate limited if ``max_rate`` is set.

        With a rate limit, the curve is processed causally from the limiter's state, which is
        left at the last output (so consecutive calls continue one stream).
        """
        c = np.asarray(activation, dtype=float)
        if not np.all(np.isfinite(c)):
            raise NonFiniteError("activation must be finite")
        if c.ndim > 1:
            raise ShapeError(f"activation must be a scalar or 1-D curve, got shape {c.shape}")
        target = self._saturate(self.alpha * np.atleast_1d(c))
        if self.max_rate is None:
            out = target
        else:
            if dt is None or not np.isfinite(dt) or dt <= 0:
                raise ParameterError("dt (s, > 0) is required when max_rate is set")
            step = self.max_rate * float(dt)
            out = np.empty_like(target)
            last = self._last
            for j, value in enumerate(target):
                last = min(max(value, last - step), last + step)
                out[j] = last
            self._last = float(last)
        return out.reshape(c.shape) if c.ndim == 0 else out

    def step(self, activation: float, dt: float) -> float:
        """One causal sample of F̂ (N)."""
        return float(self(np.asarray([activation], dtype=float), dt)[0])

    def calibrate(
        self, activation: ArrayLike, force: ArrayLike, *, intercept: bool = False
    ) -> ForceCalibration:
        """Fit α > 0 by least squares so that α c_F ≈ F_h; sets ``alpha`` and ``calibration_``.

        Raises:
            ShapeError / NonFiniteError for bad input; ParameterError if the best slope is not
            positive (the activation does not rise with the force: wrong synergy?).
        """
        c = np.asarray(activation, dtype=float).reshape(-1)
        f = np.asarray(force, dtype=float).reshape(-1)
        if c.size != f.size or c.size < 2:
            raise ShapeError(
                f"activation and force must have the same length >= 2 ({c.size}, {f.size})"
            )
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(f))):
            raise NonFiniteError("activation and force must be finite")
        if intercept:
            a = np.column_stack([c, np.ones_like(c)])
            (alpha, offset), *_ = np.linalg.lstsq(a, f, rcond=None)
        else:
            cc = float(c @ c)
            alpha, offset = (float(c @ f) / cc if cc > 0 else 0.0), 0.0
        if not alpha > 0:
            raise ParameterError(
                f"least-squares gain is {alpha:.4g} <= 0: the activation does not increase with "
                "the force; check the selected synergy (kd.synergy.select_force_synergy)"
            )
        resid = f - (alpha * c + offset)
        ss_tot = float(np.sum((f - f.mean()) ** 2))
        r = float(np.corrcoef(c, f)[0, 1]) if c.std() > 0 and f.std() > 0 else 0.0
        result = ForceCalibration(
            alpha=float(alpha),
            offset=float(offset),
            r=r,
            r2=1.0 - float(resid @ resid) / ss_tot if ss_tot > 0 else 0.0,
            rmse=float(np.sqrt(np.mean(resid**2))),
            n_samples=int(c.size),
            previous_alpha=self.alpha,
        )
        self.alpha = float(alpha)
        self.calibration_ = result
        return result
