"""Rules for the number of synergies n, read off the curves of the NMF rank sweep.

All rules look at the goodness-of-fit curves over n = 1, 2, ... (``RankCurves``):

- ``"vaf"`` — the paper's rule: the smallest n whose global (uncentred) VAF reaches
  ``vaf_threshold`` (90 %), and, when ``muscle_vaf_threshold`` is set, whose every per-muscle VAF
  reaches that too. Uncentred VAF credits each channel's mean level, so the tonic baseline and
  the envelope's noise floor alone come close to 90 %: on data made of 3-5 synergies it picks
  n = 2 (README, "Synergy rank rules").
- ``"vaf_muscle"`` — global VAF ≥ ``vaf_threshold`` and every per-muscle VAF ≥
  ``muscle_vaf_threshold`` (default :data:`MUSCLE_FLOOR` = 0.9), the local criterion of
  Torres-Oviedo & Ting (2006) and others.
- ``"centred"`` — the smallest n whose centred VAF (R², ``kd.synergy.centred_vaf``: residual
  against each channel's variance about its mean) reaches ``centred_threshold`` (0.8).
- ``"noise_floor"`` (default) — the VAF increment falls to the noise level: with
  d(n) = VAF(n+1) − VAF(n) and s the mean increment over the sweep's last
  ``noise_ranks`` (3) steps, where every further synergy only fits noise, n is the smallest rank
  with d(n) < ``noise_factor`` · s (3). It needs the top of the sweep, which must lie at least 4
  ranks above the true n (``KinodynamicTransfer`` sweeps to 8); the increment criteria of the
  synergy literature use a fixed increment (e.g. < 1 %) instead, which depends on the noise.
  s telescopes to (VAF(top) − VAF(top − 3)) / 3, so only those two of the noise ranks are
  needed: with early stop the sweep fits them first, then ranks 1, 2, ... up to the choice + 1
  (the full sweep's choice exactly, ranks in between left out).
- ``"linear_fit"`` — the linear-fit criterion of Cheung et al. (2005): the curve of
  VAF against n is a straight line once n has passed the true rank (each further synergy only
  explains noise, about the same amount each). Here it is applied to a window: the smallest n
  such that the VAF at n, n+1, ..., n+``linear_fit_window``−1 (4 ranks) deviates from its
  least-squares line by a mean squared error below ``linear_fit_mse`` (3e-6). The window lets
  the sweep stop at rank n + 3 instead of running to the maximum.
- ``"elbow"`` — the point of the VAF curve farthest from the chord between its first and last
  points (needs the whole sweep).

Choice of the default: measured on the tests' generator of 16-channel envelopes with 3, 4 and 5
known synergies, Myo-like noise, private drive and a tonic baseline
(``kdtransfer.datasets.known_rank``, 10 draws each): ``noise_floor`` picked the true n in 30 of 30
draws and n = 3 on all 20 pilot seeds; ``linear_fit`` in 29 of 30 and 19 of 20; the 90 % VAF
rule in 0 of 30 (README, "Synergy rank rules", gives every rule's count).

Every rule answers "decided" or "not yet" after each rank, so :class:`SynergyExtractor` can
stop the sweep as soon as the answer is known (:func:`rank_decision`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray

RANK_RULES = ("noise_floor", "linear_fit", "vaf", "vaf_muscle", "centred", "elbow")
DEFAULT_RANK_RULE = "noise_floor"
MUSCLE_FLOOR = 0.9  # per-muscle VAF floor of "vaf_muscle" when none is given
CENTRED_THRESHOLD = 0.8
LINEAR_FIT_MSE = 3e-6
LINEAR_FIT_WINDOW = 4
NOISE_FACTOR = 3.0
NOISE_RANKS = 3


@dataclass(frozen=True)
class RankRule:
    """A rank rule and its thresholds (see the module docstring for each rule's law)."""

    name: str = DEFAULT_RANK_RULE
    vaf_threshold: float = 0.90
    muscle_vaf_threshold: float | None = None
    centred_threshold: float = CENTRED_THRESHOLD
    linear_fit_mse: float = LINEAR_FIT_MSE
    linear_fit_window: int = LINEAR_FIT_WINDOW
    noise_factor: float = NOISE_FACTOR
    noise_ranks: int = NOISE_RANKS

    def validate(self) -> None:
        """Raise ParameterError naming the field when a threshold is out of range."""
        if self.name not in RANK_RULES:
            raise ParameterError(f"rank_rule must be one of {RANK_RULES}, got {self.name!r}")
        for field in ("vaf_threshold", "centred_threshold"):
            v = getattr(self, field)
            if not 0.0 < float(v) <= 1.0:
                raise ParameterError(f"{field} must be in (0, 1], got {v}")
        mvt = self.muscle_vaf_threshold
        if mvt is not None and not 0.0 < float(mvt) <= 1.0:
            raise ParameterError(f"muscle_vaf_threshold must be None or in (0, 1], got {mvt}")
        if not (np.isfinite(self.linear_fit_mse) and self.linear_fit_mse > 0):
            raise ParameterError(f"linear_fit_mse must be > 0, got {self.linear_fit_mse}")
        if not (np.isfinite(self.noise_factor) and self.noise_factor > 1.0):
            raise ParameterError(f"noise_factor must be > 1, got {self.noise_factor}")
        if int(self.noise_ranks) < 1:
            raise ParameterError(f"noise_ranks must be >= 1, got {self.noise_ranks}")
        if int(self.linear_fit_window) < 3:
            raise ParameterError(
                f"linear_fit_window must be >= 3 ranks, got {self.linear_fit_window}"
            )

    @property
    def needs_full_sweep(self) -> bool:
        """True for rules that read the top of the curve (``"elbow"``; ``"noise_floor"``, which
        needs only ranks top and top − 3 of it: :func:`noise_level`)."""
        return self.name in ("elbow", "noise_floor")


def linear_fit_mse(curve: FloatArray) -> float:
    """Mean squared deviation of ``curve`` (values at consecutive n) from its least-squares line."""
    x = np.arange(curve.size, dtype=float)
    coef = np.polyfit(x, curve, 1)
    return float(np.mean((np.polyval(coef, x) - curve) ** 2))


def elbow(curve: FloatArray) -> int:
    """n (1-based) of the point farthest from the chord joining the first and last points."""
    y = np.asarray(curve, dtype=float)
    if y.size < 3:
        return int(y.size)
    x = np.arange(1, y.size + 1, dtype=float)
    dx, dy = x[-1] - x[0], y[-1] - y[0]
    dist = np.abs(dy * (x - x[0]) - dx * (y - y[0])) / np.hypot(dx, dy)
    return int(np.argmax(dist)) + 1


def rank_decision(
    rule: RankRule,
    vaf_curve: FloatArray,
    muscle_vaf_curve: FloatArray,
    centred_curve: FloatArray,
    n_fitted: int,
) -> int | None:
    """The rank chosen by ``rule`` from the curves of ranks 1..``n_fitted``, or None if the
    ranks fitted so far cannot decide it yet (the caller fits the next rank)."""
    vaf = vaf_curve[:n_fitted]
    if rule.name in ("vaf", "vaf_muscle"):
        floor = rule.muscle_vaf_threshold
        if rule.name == "vaf_muscle" and floor is None:
            floor = MUSCLE_FLOOR
        for n in range(1, n_fitted + 1):
            ok = vaf[n - 1] >= rule.vaf_threshold
            if ok and floor is not None:
                ok = bool(np.all(muscle_vaf_curve[n - 1] >= floor))
            if ok:
                return n
        return None
    if rule.name == "centred":
        hits = np.flatnonzero(centred_curve[:n_fitted] >= rule.centred_threshold)
        return int(hits[0]) + 1 if hits.size else None
    if rule.name == "linear_fit":
        w = int(rule.linear_fit_window)
        for n in range(1, n_fitted - w + 2):
            if linear_fit_mse(vaf[n - 1 : n - 1 + w]) < rule.linear_fit_mse:
                return n
        return None
    return None  # "elbow": decided on the whole curve by the caller


def noise_level(rule: RankRule, vaf_curve: FloatArray, top: int) -> float:
    """s, the mean VAF increment of the sweep's last ``noise_ranks`` steps.

    The increments telescope, s = (VAF(top) − VAF(top − k)) / k, so s needs only the ranks
    ``top`` and ``top − k``: :class:`SynergyExtractor` fits those two first and then stops
    the sweep from rank 1 up as soon as the rule's n is known, without the ranks between.
    """
    k = int(rule.noise_ranks)
    y = np.asarray(vaf_curve, dtype=float)
    return float((y[top - 1] - y[top - 1 - k]) / k)


def noise_floor_rank(rule: RankRule, vaf_curve: FloatArray) -> int | None:
    """The ``"noise_floor"`` rank of a curve of ranks 1..len (None if too short or undecided).

    Ranks between the choice + 1 and the noise ranks may be NaN (not fitted): the rule reads
    d(n) from n = 1 up and stops at its choice."""
    y = np.asarray(vaf_curve, dtype=float)
    k = int(rule.noise_ranks)
    if y.size < k + 2:
        return None
    level = rule.noise_factor * max(noise_level(rule, y, y.size), 0.0)
    for n in range(1, y.size):
        d = y[n] - y[n - 1]
        if not np.isfinite(d):
            return None
        if d < level:
            return n
    return None


def full_sweep_rank(rule: RankRule, vaf_curve: FloatArray, top: int) -> int | None:
    """The rank of a rule that needs the complete curve of ranks 1..``top``."""
    if rule.name == "noise_floor":
        return noise_floor_rank(rule, vaf_curve[:top])
    return elbow(vaf_curve[:top])


def fallback_rank(rule: RankRule, vaf_curve: FloatArray, top: int) -> int:
    """The rank used when ``rule`` did not decide up to ``top``: the elbow for the shape rules
    (linear fit, noise floor, elbow), ``top`` for the threshold rules."""
    if rule.name in ("elbow", "linear_fit", "noise_floor"):
        return elbow(vaf_curve[:top])
    return top
