"""Kalman filter for the camera's fingertip stream: irregular frames, confidence-weighted noise,
Mahalanobis gating, coasting with a staleness budget, and an RTS smoother for recorded trials.

Model (filterpy's :class:`~filterpy.kalman.KalmanFilter`), per axis of the camera frame:

* ``"cv"``: state ``[p, v]``, white-acceleration noise of spectral density ``q`` (m²/s³);
* ``"ca"``: state ``[p, v, a]``, white-jerk noise of spectral density ``q`` (m²/s⁵).

Each frame is predicted over its own ``dt = t_k - t_{k-1}`` with ``F(dt)`` and
``Q(dt) = q · Q_continuous_white_noise(dt)``, so irregular and dropped frames are handled
exactly. Measurements are ``z = p + e``, ``e ~ N(0, R)``, ``R = σ² I`` with ``σ =
measurement_std`` for confidence 2 and ``σ · low_confidence_factor`` for confidence 1;
confidence 0 and NaN columns give no update (the filter coasts).

A measurement is accepted only if its squared Mahalanobis distance ``d² = yᵀ S⁻¹ y``
(``y = z - H x⁻``, ``S = H P⁻ Hᵀ + R``) is below the χ²(3) quantile at ``gate_probability``.
``coast_time`` is the time since the last accepted measurement; beyond ``coast_budget`` the
output is flagged ``stale``; beyond ``lost_after`` the track is dropped and must be re-confirmed.

Without a track, frames are buffered (for ``coast_budget`` seconds). A track may start at any
buffered measurement (position prior ``R``, velocity prior ``N(0, initial_speed_std²)``) by
replaying the buffer through the gate from there. It is confirmed from the oldest start whose
replay accepts every later measurement (at least one), then extended back to an older start if
that one's replay (gating outliers on the way) accepts the same measurements. So a lone outlier
can neither seed a track nor block one; frames before confirmation are ``UNTRACKED`` online
(NaN estimate, ``valid`` False), and offline the replayed frames get their real status.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.common import Q_continuous_white_noise
from filterpy.kalman import KalmanFilter
from numpy.typing import ArrayLike
from scipy.stats import chi2

from kdtransfer.datasets.session import Trial
from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.tracking.smoothing import DIM as _DIM
from kdtransfer.tracking.smoothing import FrameRecord as _Record
from kdtransfer.tracking.smoothing import assemble_track
from kdtransfer.tracking.track import FilterStep, FingertipTrack, FrameStatus

_MODELS = {"cv": 2, "ca": 3}  # derivatives per axis


def _positive(name: str, value: float) -> float:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ParameterError(f"FingertipFilter: {name} must be a finite number > 0, got {value!r}")
    return float(value)


class FingertipFilter:
    """Fingertip Kalman filter with gating and coasting (online ``step``, offline ``filter``).

    Args:
        model: ``"cv"`` (constant velocity) or ``"ca"`` (constant acceleration).
        process_noise: spectral density ``q`` of the white acceleration (cv, m²/s³) or jerk
            (ca, m²/s⁵) noise.
        measurement_std: position noise of a confident frame, m (per axis).
        low_confidence_factor: noise multiplier for confidence-1 frames, >= 1.
        gate_probability: χ²(3) probability of the Mahalanobis gate, in (0, 1).
        coast_budget: time without an accepted measurement after which output is stale, s.
        lost_after: time without an accepted measurement after which the track is dropped, s
            (>= coast_budget).
        initial_speed_std: prior std of the velocity of a new track, m/s (per axis).
        use_no_confidence: also use confidence-0 frames that carry a position (as low ones).
    """

    def __init__(
        self,
        *,
        model: str = "cv",
        process_noise: float = 0.002,
        measurement_std: float = 1.5e-3,
        low_confidence_factor: float = 3.0,
        gate_probability: float = 0.9999,
        coast_budget: float = 0.25,
        lost_after: float = 1.0,
        initial_speed_std: float = 0.25,
        use_no_confidence: bool = False,
    ) -> None:
        if model not in _MODELS:
            raise ParameterError(f"FingertipFilter: model must be 'cv' or 'ca', got {model!r}")
        self.model = model
        self.process_noise = _positive("process_noise", process_noise)
        self.measurement_std = _positive("measurement_std", measurement_std)
        self.low_confidence_factor = _positive("low_confidence_factor", low_confidence_factor)
        if self.low_confidence_factor < 1.0:
            raise ParameterError(
                f"FingertipFilter: low_confidence_factor must be >= 1, got {low_confidence_factor}"
            )
        if not (0.0 < gate_probability < 1.0):
            raise ParameterError(
                f"FingertipFilter: gate_probability must be in (0, 1), got {gate_probability!r}"
            )
        self.gate_probability = float(gate_probability)
        self.coast_budget = _positive("coast_budget", coast_budget)
        self.lost_after = _positive("lost_after", lost_after)
        if self.lost_after < self.coast_budget:
            raise ParameterError(
                f"FingertipFilter: lost_after ({lost_after} s) must be >= coast_budget "
                f"({coast_budget} s)"
            )
        self.initial_speed_std = _positive("initial_speed_std", initial_speed_std)
        self.use_no_confidence = bool(use_no_confidence)
        self.gate_d2 = float(chi2.ppf(self.gate_probability, df=_DIM))
        self._order = _MODELS[model]
        self._nx = _DIM * self._order
        self._H = np.zeros((_DIM, self._nx))
        self._H[:, :_DIM] = np.eye(_DIM)
        self.reset()

    # ------------------------------------------------------------------ model pieces
    def _F(self, dt: float) -> FloatArray:
        F = np.eye(self._nx)
        F[:_DIM, _DIM : 2 * _DIM] = dt * np.eye(_DIM)
        if self._order == 3:
            F[:_DIM, 2 * _DIM :] = 0.5 * dt * dt * np.eye(_DIM)
            F[_DIM : 2 * _DIM, 2 * _DIM :] = dt * np.eye(_DIM)
        return F

    def _Q(self, dt: float) -> FloatArray:
        return Q_continuous_white_noise(
            self._order,
            dt=dt,
            spectral_density=self.process_noise,
            block_size=_DIM,
            order_by_dim=False,
        )

    def _R(self, confidence: int) -> FloatArray:
        sigma = self.measurement_std * (1.0 if confidence >= 2 else self.low_confidence_factor)
        return sigma * sigma * np.eye(_DIM)

    def _prior(self, z: FloatArray, R: FloatArray) -> tuple[FloatArray, FloatArray]:
        x = np.zeros(self._nx)
        x[:_DIM] = z
        P = np.zeros((self._nx, self._nx))
        P[:_DIM, :_DIM] = R
        P[_DIM : 2 * _DIM, _DIM : 2 * _DIM] = self.initial_speed_std**2 * np.eye(_DIM)
        if self._order == 3:  # acceleration prior: the speed prior reached in 0.5 s
            P[2 * _DIM :, 2 * _DIM :] = (2.0 * self.initial_speed_std) ** 2 * np.eye(_DIM)
        return x, P

    # ------------------------------------------------------------------ online use
    def reset(self) -> None:
        """Forget the track (start of a new trial)."""
        self._kf: KalmanFilter | None = None
        self._t_last: float | None = None
        self._t_accept: float | None = None
        # Frames seen without a track, (t, z or None, R), within coast_budget of the newest:
        # the candidates from which a track may start (replayed when one is confirmed).
        self._buffer: list[tuple[float, FloatArray | None, FloatArray]] = []

    @property
    def tracking(self) -> bool:
        """Whether a confirmed track exists."""
        return self._kf is not None

    def _measurement(self, z: ArrayLike | None, confidence: int) -> FloatArray | None:
        if z is None:
            return None
        zz = np.asarray(z, dtype=float).reshape(-1)
        if zz.shape != (_DIM,):
            raise ShapeError(
                f"FingertipFilter: a measurement has 3 coordinates (m), got {zz.shape}"
            )
        if np.any(np.isinf(zz)):
            raise NonFiniteError(
                f"FingertipFilter: measurement {zz.tolist()} holds infinity; use NaN for a frame "
                "without tracking"
            )
        if np.any(np.isnan(zz)):
            return None
        if confidence == 0 and not self.use_no_confidence:
            return None
        return zz

    def _advance(
        self, t: float, z: ArrayLike | None, confidence: int
    ) -> list[tuple[float, _Record]]:
        """Process one frame; returns the records of this frame and, when a track was just
        confirmed, of the buffered frames it now covers (time order)."""
        t = float(t)
        if not math.isfinite(t):
            raise NonFiniteError(f"FingertipFilter: frame time must be finite, got {t!r}")
        if self._t_last is not None and t <= self._t_last:
            raise ParameterError(
                f"FingertipFilter: time must increase; got t = {t!r} s after {self._t_last!r} s "
                "(reset() before a new trial)"
            )
        if confidence not in (0, 1, 2):
            raise ParameterError(
                f"FingertipFilter: confidence must be 0 (none), 1 (low) or 2 (medium/high), "
                f"got {confidence!r}"
            )
        zz = self._measurement(z, confidence)
        prev_t = self._t_last
        self._t_last = t
        R = self._R(confidence if confidence > 0 else 1)

        if self._kf is not None:
            assert self._t_accept is not None  # set together with _kf when a track is confirmed
            if t - self._t_accept > self.lost_after:
                self._kf = None  # track lost: everything from here on must be re-confirmed
        if self._kf is None:
            return self._advance_untracked(t, zz, R)
        # A confirmed track was started by an earlier frame, which set _t_last and _t_accept.
        assert prev_t is not None and self._t_accept is not None
        status, d, F, Q = self._predict_update(self._kf, t - prev_t, zz, R)
        if status is FrameStatus.ACCEPTED:
            self._t_accept = t
        kf = self._kf
        rec = _Record(kf.x[:, 0].copy(), kf.P.copy(), F, Q, status, d, t - self._t_accept, True)
        return [(t, rec)]

    def _predict_update(
        self, kf: KalmanFilter, dt: float, zz: FloatArray | None, R: FloatArray
    ) -> tuple[FrameStatus, float, FloatArray, FloatArray]:
        """Predict over dt, then gate and (if it passes) apply the measurement."""
        F, Q = self._F(dt), self._Q(dt)
        kf.predict(F=F, Q=Q)
        if zz is None:
            kf.update(None)
            return FrameStatus.MISSING, float("nan"), F, Q
        y = zz - kf.x[:_DIM, 0]
        d2 = float(y @ np.linalg.solve(kf.P[:_DIM, :_DIM] + R, y))
        if d2 <= self.gate_d2:
            kf.update(zz.reshape(-1, 1), R=R)
            return FrameStatus.ACCEPTED, math.sqrt(d2), F, Q
        kf.update(None)
        return FrameStatus.REJECTED, math.sqrt(d2), F, Q

    def _untracked(self, status: FrameStatus = FrameStatus.UNTRACKED) -> _Record:
        nan = float("nan")
        eye = np.eye(self._nx)
        return _Record(
            np.full(self._nx, nan),
            np.full((self._nx, self._nx), nan),
            eye,
            eye,
            status,
            nan,
            nan,
            False,
        )

    def _advance_untracked(
        self, t: float, zz: FloatArray | None, R: FloatArray
    ) -> list[tuple[float, _Record]]:
        """Without a track: buffer the frame; try to start a track at each buffered measurement
        (oldest first) by replaying the buffer through the gate; the first start whose replay
        accepts this frame's measurement is confirmed."""
        self._buffer = [b for b in self._buffer if t - b[0] <= self.coast_budget]
        self._buffer.append((t, zz, R))
        if zz is None:
            return [(t, self._untracked())]
        starts = [c for c, b in enumerate(self._buffer[:-1]) if b[1] is not None]
        # Seed: the oldest start whose replay accepts every later buffered measurement.
        seed = None
        for c in starts:
            run = self._replay(c)
            if run[3] == 0 and run[2][-1] == t:
                seed = (c, run)
                break
        if seed is None:
            return [(t, self._untracked())]
        # Extend backwards: an older start (outliers between allowed) that accepts at least
        # every measurement the seed accepts.
        c_best, best = seed
        for c in starts:
            if c >= c_best:
                break
            run = self._replay(c)
            if set(best[2]) <= set(run[2]):
                c_best, best = c, run
                break
        kf, records, _, _ = best
        self._kf, self._t_accept = kf, t
        # Buffered measurements before the start were never part of the track.
        earlier = [
            (tb, self._untracked(FrameStatus.REJECTED))
            for tb, zb, _ in self._buffer[:c_best]
            if zb is not None
        ]
        self._buffer = []
        return earlier + records

    def _replay(self, c: int) -> tuple[KalmanFilter, list[tuple[float, _Record]], list[float], int]:
        """Start a track at buffered frame c and run the later buffered frames through it.

        Returns the filter, the records, the times of accepted measurements and the number of
        rejected ones.
        """
        tc, zc, Rc = self._buffer[c]
        assert zc is not None  # callers only start a track at a buffered measurement
        kf = KalmanFilter(dim_x=self._nx, dim_z=_DIM)
        kf.H = self._H.copy()
        x0, P0 = self._prior(zc, Rc)
        kf.x, kf.P = x0.reshape(-1, 1), P0
        eye = np.eye(self._nx)
        records = [(tc, _Record(x0, P0, eye, eye, FrameStatus.ACCEPTED, 0.0, 0.0, True, True))]
        accepted, n_rej = [tc], 0
        t_prev = tc
        for tb, zb, Rb in self._buffer[c + 1 :]:
            status, d, F, Q = self._predict_update(kf, tb - t_prev, zb, Rb)
            if status is FrameStatus.ACCEPTED:
                accepted.append(tb)
            n_rej += status is FrameStatus.REJECTED
            rec = _Record(kf.x[:, 0].copy(), kf.P.copy(), F, Q, status, d, tb - accepted[-1], True)
            records.append((tb, rec))
            t_prev = tb
        return kf, records, accepted, n_rej

    def _to_step(self, t: float, rec: _Record) -> FilterStep:
        return FilterStep(
            t=t,
            position=rec.x[:_DIM].copy(),
            velocity=rec.x[_DIM : 2 * _DIM].copy(),
            position_cov=rec.P[:_DIM, :_DIM].copy(),
            status=rec.status,
            mahalanobis=rec.mahalanobis,
            coast_time=rec.coast_time,
            stale=bool(rec.valid and rec.coast_time > self.coast_budget),
            valid=rec.valid,
        )

    def step(self, t: float, z: ArrayLike | None, confidence: int = 2) -> FilterStep:
        """Process one camera frame (online use) and return the current estimate.

        Args:
            t: frame time, s; must increase from call to call (``reset()`` between trials).
            z: measured position, camera frame, m, (3,); None or NaN for a dropped frame.
            confidence: 0 none, 1 low, 2 medium/high.

        Raises:
            ParameterError: time not increasing, or a confidence outside {0, 1, 2}.
            NonFiniteError: infinite time or coordinates.
        """
        records = self._advance(t, z, int(confidence))
        return self._to_step(*records[-1])

    # ------------------------------------------------------------------ offline use
    def filter(
        self,
        t: ArrayLike,
        z: ArrayLike,
        confidence: ArrayLike | None = None,
        *,
        smooth: bool = True,
    ) -> FingertipTrack:
        """Filter (and by default RTS-smooth) a whole recorded trial; resets the filter first.

        Args:
            t: frame times, s, (k,), strictly increasing.
            z: measurements, camera frame, m, (3, k); NaN columns are dropped frames.
            confidence: per-frame confidence (k,) in {0, 1, 2}; None means all 2.
            smooth: run filterpy's Rauch-Tung-Striebel smoother over each confirmed track.

        Raises:
            ShapeError: an empty trial or mismatched shapes.
            ParameterError: time not strictly increasing or confidence outside {0, 1, 2}.
            NonFiniteError: non-finite time stamps or infinite coordinates.
        """
        tt = np.asarray(t, dtype=float)
        zz = np.asarray(z, dtype=float)
        if tt.ndim != 1 or tt.size == 0:
            raise ShapeError(
                f"FingertipFilter.filter: t must be a non-empty (k,) array, got {tt.shape}"
            )
        k = tt.size
        if zz.shape != (_DIM, k):
            raise ShapeError(f"FingertipFilter.filter: z must have shape (3, {k}), got {zz.shape}")
        if not np.all(np.isfinite(tt)):
            raise NonFiniteError("FingertipFilter.filter: time stamps must be finite")
        back = np.flatnonzero(np.diff(tt) <= 0)
        if back.size:
            i = int(back[0])
            raise ParameterError(
                f"FingertipFilter.filter: time must be strictly increasing; t[{i + 1}] = "
                f"{tt[i + 1]!r} s is not after t[{i}] = {tt[i]!r} s"
            )
        conf = np.full(k, 2, dtype=np.int64) if confidence is None else np.asarray(confidence)
        if conf.shape != (k,):
            raise ShapeError(
                f"FingertipFilter.filter: confidence must have shape ({k},), got {conf.shape}"
            )
        bad = ~np.isin(conf, (0, 1, 2))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ParameterError(
                f"FingertipFilter.filter: confidence must be 0, 1 or 2; frame {i} has {conf[i]!r}"
            )
        self.reset()
        index = {float(tk): i for i, tk in enumerate(tt)}
        recs: list[_Record | None] = [None] * k
        try:
            for i in range(k):
                for tr, rec in self._advance(tt[i], zz[:, i], int(conf[i])):
                    recs[index[tr]] = rec
        finally:
            self.reset()
        return assemble_track(tt, recs, smooth, self._nx, self.coast_budget)  # type: ignore[arg-type]

    def filter_trial(self, trial: Trial, *, smooth: bool = True) -> FingertipTrack:
        """:meth:`filter` on a :class:`kdtransfer.datasets.Trial`'s fingertip stream."""
        if trial.fingertip_t is None or len(trial.fingertip_t) == 0:
            raise ShapeError(f"FingertipFilter.filter_trial: trial {trial.label!r} has no frames")
        return self.filter(
            trial.fingertip_t, trial.fingertip, trial.fingertip_confidence, smooth=smooth
        )

    def __repr__(self) -> str:
        return (
            f"FingertipFilter(model={self.model!r}, process_noise={self.process_noise}, "
            f"measurement_std={self.measurement_std}, gate_probability={self.gate_probability}, "
            f"coast_budget={self.coast_budget}, lost_after={self.lost_after})"
        )
