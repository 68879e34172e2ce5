"""Offline pass of the fingertip filter: the forward records of a trial → a
:class:`~kdtransfer.tracking.track.FingertipTrack`, RTS-smoothed per confirmed track.

The Rauch-Tung-Striebel smoother is filterpy's ``KalmanFilter.rts_smoother``, run over each
segment from a track start to the last valid frame before the next start (or the track loss),
with the per-frame transition ``F_k`` and process noise ``Q_k`` the forward pass used
(``F_k``, ``Q_k`` take the state from frame k-1 to frame k, as filterpy expects):

    x̂_k|N = x̂_k + C_k (x̂_{k+1}|N - F_{k+1} x̂_k),
    C_k = P_k F_{k+1}ᵀ (F_{k+1} P_k F_{k+1}ᵀ + Q_{k+1})⁻¹
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from filterpy.kalman import KalmanFilter

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.tracking.track import FingertipTrack, FrameStatus

DIM = 3  # camera-frame axes


@dataclass
class FrameRecord:
    """One frame's forward-filter result (kept for the smoother)."""

    x: FloatArray
    P: FloatArray
    F: FloatArray
    Q: FloatArray
    status: FrameStatus
    mahalanobis: float
    coast_time: float
    valid: bool
    start: bool = False  # first frame of a confirmed track (a smoother segment starts here)


def assemble_track(
    t: FloatArray, recs: list[FrameRecord], smooth: bool, nx: int, coast_budget: float
) -> FingertipTrack:
    """Stack the forward records (one per frame) and, if ``smooth``, RTS-smooth each track."""
    k = t.size
    X = np.stack([r.x for r in recs])
    P = np.stack([r.P for r in recs])
    valid = np.array([r.valid for r in recs])
    Xs, Ps = X.copy(), P.copy()
    if smooth:
        helper = KalmanFilter(dim_x=nx, dim_z=DIM)
        for start in (i for i, r in enumerate(recs) if r.start):
            stop = start + 1
            while stop < k and valid[stop] and not recs[stop].start:
                stop += 1
            if stop - start < 2:
                continue
            seg = range(start, stop)
            xs, ps, _, _ = helper.rts_smoother(
                X[start:stop],
                P[start:stop],
                Fs=[recs[i].F for i in seg],
                Qs=[recs[i].Q for i in seg],
            )
            Xs[start:stop], Ps[start:stop] = xs, ps
    coast = np.array([r.coast_time for r in recs])
    stale = valid & (np.nan_to_num(coast, nan=0.0) > coast_budget)
    std = np.sqrt(np.clip(np.diagonal(Ps[:, :DIM, :DIM], axis1=1, axis2=2), 0.0, None))
    return FingertipTrack(
        t=t.copy(),
        position=Xs[:, :DIM].T.copy(),
        velocity=Xs[:, DIM : 2 * DIM].T.copy(),
        position_std=std.T.copy(),
        filtered_position=X[:, :DIM].T.copy(),
        filtered_velocity=X[:, DIM : 2 * DIM].T.copy(),
        status=np.array([int(r.status) for r in recs], dtype=np.int8),
        mahalanobis=np.array([r.mahalanobis for r in recs]),
        coast_time=coast,
        stale=stale,
        valid=valid,
        smoothed=bool(smooth),
        coast_budget=coast_budget,
    )
