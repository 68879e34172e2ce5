"""Muscle-synergy extraction by NMF with replicates and the VAF rule (scikit-learn style).

``M ≈ W C`` with M (d × k) non-negative envelopes (channels × time), W (d × n) the synergies and
C (n × k) their activations. For each rank n = 1..``max_synergies`` the factorisation is run
``n_replicates`` times by :func:`sklearn.decomposition.non_negative_factorization` (coordinate
descent; replicate 0 starts from NNDSVDa, the others from random starts drawn from
``random_state``, because scikit-learn's NMF has no restarts of its own), the replicate with the
smallest reconstruction error is kept and, with ``refine=True``, polished from where it stopped
with a 100× tighter tolerance. The rank is chosen by ``rank_rule``
(:mod:`kdtransfer.synergy.rank_rules`: the VAF increment at the noise floor by default, which
needs its top ranks; ``"vaf"`` is the paper's 90 % rule, with the optional per-muscle floor
``muscle_vaf_threshold``). With ``early_stop=True`` (default) a rule that can decide early
(``"vaf"``, ``"vaf_muscle"``, ``"centred"``, ``"linear_fit"``) stops the sweep as soon as it
has, after fitting one rank more than the chosen one (so that n + 1 can be compared);
``"noise_floor"`` first fits the two ranks its noise level needs (the top and the top − 3),
then ranks 1, 2, ... until its choice + 1 is fitted, which gives the full sweep's choice
without the ranks in between. Entries of the curves for ranks not fitted are NaN.
``n_synergies`` fixes the rank instead (then only that rank is fitted).

Scale: NMF leaves ``W D`` and ``D⁻¹ C`` equivalent for any positive diagonal D; the columns of
W are normalised to unit Euclidean norm and C rescaled to compensate (the paper's inter-channel
normalisation), then synergies are sorted by their share of the reconstruction, ||c_i||².
"""

from __future__ import annotations

import warnings

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.decomposition import non_negative_factorization
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils import check_random_state

from kdtransfer.exceptions import NonFiniteError, NotFittedError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.synergy.nnls import FixedNNLS
from kdtransfer.synergy.rank_rules import (
    CENTRED_THRESHOLD,
    DEFAULT_RANK_RULE,
    LINEAR_FIT_MSE,
    LINEAR_FIT_WINDOW,
    NOISE_FACTOR,
    RankRule,
    fallback_rank,
    full_sweep_rank,
    noise_floor_rank,
    rank_decision,
)
from kdtransfer.synergy.vaf import centred_vaf, muscle_vaf, vaf


def check_envelopes(M: ArrayLike, name: str = "M") -> FloatArray:
    """Validate non-negative, finite (d, k) data; raise with what is valid otherwise."""
    m = np.asarray(M, dtype=float)
    if m.ndim != 2 or m.shape[0] < 1 or m.shape[1] < 1:
        raise ShapeError(f"{name} must be (channels, samples), got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        i, j = np.argwhere(~np.isfinite(m))[0]
        raise NonFiniteError(f"{name} holds NaN/inf (first at channel {i}, sample {j})")
    if np.any(m < 0):
        i, j = np.argwhere(m < 0)[0]
        raise ParameterError(
            f"{name} must be non-negative (EMG envelopes); found {m[i, j]:.3g} at channel {i}, "
            f"sample {j}. Rectify first (kd.emg.envelope) or clip tiny negatives with np.maximum"
        )
    return m


def normalise_synergies(W: FloatArray, C: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit-norm columns of W with C rescaled (W C unchanged), sorted by ||c_i|| descending."""
    norms = np.linalg.norm(W, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    W, C = W / norms, C * norms[:, None]
    order = np.argsort(-np.sum(C * C, axis=1), kind="stable")
    return W[:, order], C[order]


class SynergyExtractor(BaseEstimator):
    """NMF synergy extraction with replicates, the VAF curves and a rank rule.

    Args:
        n_synergies: fixed rank, or None to choose it by ``rank_rule``.
        rank_rule: ``"noise_floor"`` (default), ``"linear_fit"``, ``"vaf"``, ``"vaf_muscle"``,
            ``"centred"`` or ``"elbow"`` (:mod:`kdtransfer.synergy.rank_rules`).
        vaf_threshold: global VAF of the ``"vaf"`` rules, in (0, 1] (paper: 0.90).
        n_replicates: NMF runs per rank (≥ 1); the best reconstruction is kept.
        max_synergies: largest rank tried when choosing (default: d, the channel count).
        muscle_vaf_threshold: per-muscle VAF floor of the ``"vaf"`` rules (None: none for
            ``"vaf"``, 0.9 for ``"vaf_muscle"``).
        centred_threshold: centred VAF (R²) of the ``"centred"`` rule (0.8).
        linear_fit_mse, linear_fit_window: the ``"linear_fit"`` rule's threshold and window.
        noise_factor: the ``"noise_floor"`` rule's factor k (d(n) < k · tail increment).
        early_stop: stop the sweep once the rule has decided (plus one rank).
        random_state: seed of the replicate starts (int → deterministic).
        tol, max_iter: coordinate-descent tolerance and iteration cap of each replicate.
        refine: polish the best replicate with tolerance ``tol / 100`` and ``5 · max_iter``.

    Attributes (after ``fit``):
        components_: W, (d, n) unit-norm columns.  activations_: C, (n, k).
        n_synergies_: the rank used.  vaf_: its global VAF.  muscle_vaf_: (d,) its per-muscle VAF.
        vaf_curve_: (max_rank,) best VAF for n = 1..max_rank (NaN where not fitted).
        centred_vaf_curve_: (max_rank,) centred VAF (R²).
        muscle_vaf_curve_: (max_rank, d).  replicate_vaf_: (max_rank, n_replicates).
        n_fitted_: the highest rank fitted.  ranks_fitted_: the ranks fitted, sorted.
        solutions_: {n: (W, C)} for every rank tried.  threshold_reached_: bool.
        n_features_in_: d.
    """

    def __init__(
        self,
        n_synergies: int | None = None,
        vaf_threshold: float = 0.90,
        n_replicates: int = 10,
        max_synergies: int | None = None,
        muscle_vaf_threshold: float | None = None,
        random_state: int | None = 0,
        tol: float = 1e-4,
        max_iter: int = 400,
        refine: bool = False,
        rank_rule: str = DEFAULT_RANK_RULE,
        centred_threshold: float = CENTRED_THRESHOLD,
        linear_fit_mse: float = LINEAR_FIT_MSE,
        linear_fit_window: int = LINEAR_FIT_WINDOW,
        noise_factor: float = NOISE_FACTOR,
        early_stop: bool = True,
    ) -> None:
        self.noise_factor = noise_factor
        self.n_synergies = n_synergies
        self.rank_rule = rank_rule
        self.centred_threshold = centred_threshold
        self.linear_fit_mse = linear_fit_mse
        self.linear_fit_window = linear_fit_window
        self.early_stop = early_stop
        self.vaf_threshold = vaf_threshold
        self.n_replicates = n_replicates
        self.max_synergies = max_synergies
        self.muscle_vaf_threshold = muscle_vaf_threshold
        self.random_state = random_state
        self.tol = tol
        self.max_iter = max_iter
        self.refine = refine

    def _check_params(self, d: int, k: int) -> int:
        """Validate the parameters for data (d, k); return the largest rank to try."""
        limit = min(d, k)
        self._rule().validate()
        if int(self.n_replicates) < 1:
            raise ParameterError(f"n_replicates must be >= 1, got {self.n_replicates}")
        if self.tol <= 0 or self.max_iter < 1:
            raise ParameterError("tol must be > 0 and max_iter >= 1")
        if self.n_synergies is not None:
            if not 1 <= int(self.n_synergies) <= limit:
                raise ParameterError(f"n_synergies must be in [1, {limit}], got {self.n_synergies}")
            return int(self.n_synergies)
        top = limit if self.max_synergies is None else int(self.max_synergies)
        if not 1 <= top <= limit:
            raise ParameterError(f"max_synergies must be in [1, {limit}], got {self.max_synergies}")
        rule = self._rule()
        if rule.name == "noise_floor" and top < rule.noise_ranks + 2:
            raise ParameterError(
                f"rank_rule 'noise_floor' reads the noise level off the last {rule.noise_ranks} "
                f"steps of the sweep, so it needs max_synergies >= {rule.noise_ranks + 2} (and at "
                f"least the expected n + 4); got {top}. Raise max_synergies or use "
                "rank_rule='vaf' or 'linear_fit'"
            )
        return top

    def _rule(self) -> RankRule:
        return RankRule(
            name=self.rank_rule,
            vaf_threshold=self.vaf_threshold,
            muscle_vaf_threshold=self.muscle_vaf_threshold,
            centred_threshold=self.centred_threshold,
            linear_fit_mse=self.linear_fit_mse,
            linear_fit_window=self.linear_fit_window,
            noise_factor=self.noise_factor,
        )

    def fit(self, M: ArrayLike, y: None = None) -> SynergyExtractor:
        """Fit the synergies of M (d × k, non-negative); returns self."""
        m = check_envelopes(M)
        d, k = m.shape
        top = self._check_params(d, k)
        seeds = check_random_state(self.random_state).randint(0, 2**31 - 1, self.n_replicates)
        x = m.T  # scikit-learn's orientation: samples × features
        self.vaf_curve_ = np.full(top, np.nan)
        self.centred_vaf_curve_ = np.full(top, np.nan)
        self.muscle_vaf_curve_ = np.full((top, d), np.nan)
        self.replicate_vaf_ = np.full((top, self.n_replicates), np.nan)
        self.solutions_: dict[int, tuple[FloatArray, FloatArray]] = {}
        rule = self._rule()
        chosen = None
        noise_first = self.n_synergies is None and rule.name == "noise_floor" and self.early_stop
        if noise_first:  # the noise level s needs only these two ranks (rank_rules)
            for n in (top - rule.noise_ranks, top):
                self._record(x, m, n, seeds)
        first = top if self.n_synergies is not None else 1  # a fixed rank is fitted alone
        for n in range(first, top + 1):
            if n not in self.solutions_:
                self._record(x, m, n, seeds)
            if self.n_synergies is not None or (rule.needs_full_sweep and not noise_first):
                continue
            if noise_first:
                chosen = noise_floor_rank(rule, self.vaf_curve_[:top]) if n >= 2 else None
                if chosen is not None:
                    break
                continue
            if chosen is None:
                chosen = rank_decision(
                    rule, self.vaf_curve_, self.muscle_vaf_curve_, self.centred_vaf_curve_, n
                )
            if chosen is not None and self.early_stop and n >= chosen + 1:
                break
        self.ranks_fitted_ = sorted(self.solutions_)
        self.n_fitted_ = self.ranks_fitted_[-1]
        if self.n_synergies is not None:
            chosen = int(self.n_synergies)
        elif rule.needs_full_sweep and not noise_first:
            chosen = full_sweep_rank(rule, self.vaf_curve_, top)
        self.threshold_reached_ = chosen is not None
        if chosen is None:
            chosen = fallback_rank(rule, self.vaf_curve_, top)
            warnings.warn(
                f"rank rule {rule.name!r} did not decide up to n = {top}; using n = {chosen} "
                f"(VAF curve: {np.round(self.vaf_curve_, 3).tolist()}); raise max_synergies",
                stacklevel=2,
            )
        self.n_synergies_ = chosen
        self.components_, self.activations_ = self.solutions_[chosen]
        self.vaf_ = float(self.vaf_curve_[chosen - 1])
        self.muscle_vaf_ = self.muscle_vaf_curve_[chosen - 1].copy()
        self.n_features_in_ = d
        self._solver = FixedNNLS(self.components_)
        return self

    def _record(self, x: FloatArray, m: FloatArray, n: int, seeds: NDArray[np.int64]) -> None:
        """Fit rank n and store its solution and curve entries."""
        w, c = self._fit_rank(x, n, seeds)
        recon = w @ c
        self.solutions_[n] = (w, c)
        self.vaf_curve_[n - 1] = vaf(m, recon)
        self.centred_vaf_curve_[n - 1] = centred_vaf(m, recon)
        self.muscle_vaf_curve_[n - 1] = muscle_vaf(m, recon)

    def _fit_rank(
        self, x: FloatArray, n: int, seeds: NDArray[np.int64]
    ) -> tuple[FloatArray, FloatArray]:
        """Best of the replicates at rank n (then refined); returns unit-norm (W, C)."""
        total = float(np.sum(x * x)) or 1.0
        best = None
        for r, seed in enumerate(seeds):
            ct, wt = self._nmf(x, n, "nndsvda" if r == 0 else "random", int(seed))
            err = float(np.sum((x - ct @ wt) ** 2))
            self.replicate_vaf_[n - 1, r] = 1.0 - err / total
            if best is None or err < best[0]:
                best = (err, ct, wt)
        assert best is not None
        _, ct, wt = best
        if self.refine:
            ct, wt = self._nmf(x, n, "custom", 0, ct, wt, self.tol * 1e-2, 5 * self.max_iter)
        return normalise_synergies(wt.T, ct.T)

    def _nmf(self, x, n, init, seed, w0=None, h0=None, tol=None, max_iter=None):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            ct, wt, _ = non_negative_factorization(
                x,
                W=w0,
                H=h0,
                n_components=n,
                init=init,
                solver="cd",
                beta_loss="frobenius",
                tol=self.tol if tol is None else tol,
                max_iter=self.max_iter if max_iter is None else max_iter,
                random_state=seed,
            )
        return ct, wt

    def _check_fitted(self) -> None:
        if not hasattr(self, "components_"):
            raise NotFittedError("SynergyExtractor is not fitted; call fit(M) first")

    def transform(self, M: ArrayLike) -> FloatArray:
        """Activations (n, k') of new envelopes M (d, k') for the fitted W, by exact NNLS."""
        self._check_fitted()
        m = check_envelopes(M)
        if m.shape[0] != self.n_features_in_:
            raise ShapeError(f"M must have {self.n_features_in_} channels, got {m.shape[0]}")
        return self._solver.solve_many(m)

    def fit_transform(self, M: ArrayLike, y: None = None) -> FloatArray:
        """Fit and return ``activations_``."""
        return self.fit(M).activations_

    def inverse_transform(self, C: ArrayLike) -> FloatArray:
        """Reconstruction W C (d, k) of activations C (n, k)."""
        self._check_fitted()
        c = np.asarray(C, dtype=float)
        if c.ndim != 2 or c.shape[0] != self.n_synergies_:
            raise ShapeError(f"C must be ({self.n_synergies_}, k), got {c.shape}")
        return np.asarray(self.components_ @ c)
