"""The geometry of a drawn path for retiming: arc length, corners, rounding, curvature.

A drawn path (a filtered fingertip track, a letter, a polyline) is turned into *pieces*:
stretches between *stops* that are resampled uniformly in arc length and smoothed, each with
its tangent, curvature and curvature derivative.

* **Stops** are the first and last point, every *corner* — an input vertex where the direction,
  measured over chords of ``scale`` m of arc length on either side, turns by more than
  ``corner_angle`` (see :func:`stop_vertices`) — and every *pause* — a run of input samples that
  do not move (consecutive samples closer than ``POINT_EPS_M``). The motion comes to rest at every
  stop, so a corner is drawn exactly (no rounding) and the pen never leaves the path there.
* **Rounding.** Between stops the path is resampled every ``ds`` m of arc length and smoothed
  by a Gaussian filter along arc length whose standard deviation is the largest of
  ``ROUND_WIDTHS_M`` that keeps every smoothed point within ``tolerance`` of the input polyline
  (end points fixed; jitter loops smaller than the width are smoothed away); vertices that
  turn by less than ``corner_angle`` are so rounded within ``tolerance``. If even the
  narrowest width does not stay within ``tolerance`` the piece is not smoothed (its curvature
  is then that of the polyline, and the speed limits slow it there).
* **Curve.** Each piece is a natural cubic spline p(s) through its resampled points in its own
  arc length s (so p, p' and p'' are exact derivatives of one curve and the retimed p, v and a
  are consistent); tangent T = p'/‖p'‖, curvature κ = (x'y'' − y'x'')/‖p'‖³ (1/m, signed,
  + = turning left), κ' = dκ/ds (1/m², central differences on the resampling).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import cKDTree

from kdtransfer.interface.arrays import FloatArray

DENSE_SPACING_M = 2e-5  # m, point spacing of polyline_distance (error <= 5 µm at 10 µm away)
POINT_EPS_M = 1e-6  # m, consecutive input samples closer than this do not move
ROUND_WIDTHS_M = (4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4)  # Gaussian σ along arc length, widest first


@dataclass(frozen=True)
class PathPiece:
    """A stretch of path between two stops, uniformly resampled in its arc length.

    Attributes:
        s: (n,) arc length from the piece's start, m (uniform steps).
        p: (n, 2) points, m; ``tangent`` (n, 2) unit tangents.
        kappa, dkappa: (n,) curvature 1/m and its derivative along s, 1/m².
        human_s0, human_length: arc length of the piece's start along the whole input
            polyline and its length there, m.
        source: the input vertices of the piece, (k, 2) m.
        curve: the cubic spline p(s) (None for a two-point piece: a straight segment).
    """

    s: FloatArray
    p: FloatArray
    tangent: FloatArray
    kappa: FloatArray
    dkappa: FloatArray
    human_s0: float
    human_length: float
    source: FloatArray
    curve: CubicSpline | None = None

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def evaluate(self, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(p, dp/ds, d²p/ds²) at arc lengths ``s`` (clipped to the piece), each (m, 2)."""
        s = np.clip(s, 0.0, self.length)
        if self.curve is None:  # a straight two-point piece
            d = (self.p[-1] - self.p[0]) / max(self.length, 1e-12)
            return self.p[0] + s[:, None] * d, np.tile(d, (s.size, 1)), np.zeros((s.size, 2))
        return self.curve(s), self.curve(s, 1), self.curve(s, 2)

    def source_arc(self, q: FloatArray) -> FloatArray:
        """Arc length along the input polyline (from the whole path's start) of the projection
        of each point of ``q`` (ordered along the piece) onto the piece's input vertices,
        made non-decreasing, m."""
        dense, arc = densified(self.source)
        k = cKDTree(dense).query(q)[1]
        best_d = np.full(q.shape[0], np.inf)
        best_s = arc[k]
        for a_i, b_i in ((k - 1, k), (k, k + 1)):  # exact projection on the two segments
            a_i = np.clip(a_i, 0, dense.shape[0] - 1)
            b_i = np.clip(b_i, 0, dense.shape[0] - 1)
            ab = dense[b_i] - dense[a_i]
            L2 = np.sum(ab * ab, axis=1)
            u = np.clip(np.sum((q - dense[a_i]) * ab, axis=1) / np.maximum(L2, 1e-30), 0.0, 1.0)
            d = np.linalg.norm(q - dense[a_i] - u[:, None] * ab, axis=1)
            better = d < best_d
            best_d[better] = d[better]
            best_s[better] = (arc[a_i] + u * (arc[b_i] - arc[a_i]))[better]
        return self.human_s0 + np.maximum.accumulate(best_s)


def densified(poly: FloatArray, spacing: float = DENSE_SPACING_M) -> tuple[FloatArray, FloatArray]:
    """Points every <= ``spacing`` along the polyline ``poly`` (its vertices included) and their
    arc length from its start, m."""
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    n = np.maximum(1, np.ceil(seg / spacing).astype(int))
    u = np.concatenate([np.arange(k) / k for k in n] + [[0.0]])
    i = np.concatenate([np.full(k, j) for j, k in enumerate(n)] + [[poly.shape[0] - 1]])
    j = np.minimum(i + 1, poly.shape[0] - 1)
    dense = poly[i] + u[:, None] * (poly[j] - poly[i])
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    return dense, cum[i] + u * np.concatenate([seg, [0.0]])[i]


def polyline_distance(q: FloatArray, poly: FloatArray) -> FloatArray:
    """Distance of each point of ``q`` (m, 2) to the polyline ``poly`` (k, 2), m, from above:
    the distance to the nearest of the :func:`densified` points (a k-d tree query), which
    exceeds the exact distance d by at most √(d² + DENSE_SPACING_M²/4) − d."""
    return cKDTree(densified(poly)[0]).query(q)[0]


def moving(p: FloatArray) -> NDArray[np.bool_]:
    """(k,) True for the samples of ``p`` that moved from the previous one (the first too)."""
    return np.concatenate([[True], np.linalg.norm(np.diff(p, axis=0), axis=1) > POINT_EPS_M])


def stop_vertices(v: FloatArray, corner_angle: float, scale: float) -> NDArray[np.int64]:
    """Indices of the vertices of ``v`` (no duplicates) that are stops: the ends and every
    corner.

    The turn at vertex i is the angle between the chords from the vertex ``scale`` m of arc
    length before it to i and from i to the vertex ``scale`` m after it (so jitter over less
    than ``scale`` is no corner); a vertex is a corner when its turn exceeds ``corner_angle``
    rad and is the largest within ``scale`` on either side; vertices within ``scale`` of an end
    are not corners (the ends stop anyway). The corner is then placed at the vertex within
    ``scale`` of it whose own turn (between its two segments) is the largest.
    """
    n = v.shape[0]
    stops = [0, n - 1]
    if n > 2:
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(v, axis=0), axis=1))])
        back = np.clip(np.searchsorted(cum, cum - scale, side="right") - 1, 0, n - 1)
        fwd = np.clip(np.searchsorted(cum, cum + scale, side="left"), 0, n - 1)
        d_in = v - v[back]
        d_out = v[fwd] - v
        norm = np.linalg.norm(d_in, axis=1) * np.linalg.norm(d_out, axis=1)
        ok = norm > 0
        cos = np.ones(n)
        cos[ok] = np.sum(d_in[ok] * d_out[ok], axis=1) / norm[ok]
        turn = np.arccos(np.clip(cos, -1.0, 1.0))
        # the turn at each vertex between its own two segments, to place a corner exactly
        d = np.diff(v, axis=0)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        local = np.zeros(n)
        local[1:-1] = np.arccos(np.clip(np.sum(d[:-1] * d[1:], axis=1), -1.0, 1.0))
        inner = (cum >= scale) & (cum <= cum[-1] - scale)
        for i in np.flatnonzero(inner & (turn > corner_angle)):
            near = np.flatnonzero((cum >= cum[i] - scale) & (cum <= cum[i] + scale))
            if turn[i] >= turn[near].max():
                stops.append(int(near[np.argmax(local[near])]))
    return np.unique(np.array(stops, dtype=np.int64))


def _resample(poly: FloatArray, ds: float) -> tuple[FloatArray, FloatArray]:
    """``poly`` resampled every ≈ ``ds`` m of arc length (ends kept): (s, points)."""
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(3, math.ceil(cum[-1] / ds) + 1)  # >= 3: a rest-to-rest profile needs a middle
    s = np.linspace(0.0, cum[-1], n)
    return s, np.stack([np.interp(s, cum, poly[:, c]) for c in range(2)], axis=1)


def _rounded(pts: FloatArray, poly: FloatArray, ds: float, tolerance: float) -> FloatArray:
    """Gaussian-smoothed ``pts`` (ends fixed) within ``tolerance`` of ``poly``, or ``pts``.

    The deviation from the chord is extended beyond both ends by point reflection (odd about
    the end point) before filtering, so the smoothed curve keeps its ends and stays smooth
    there.
    """
    n = pts.shape[0]
    if n < 5:
        return pts
    chord = np.linspace(0.0, 1.0, n)[:, None] * (pts[-1] - pts[0]) + pts[0]
    dev = pts - chord
    for width in ROUND_WIDTHS_M:
        sigma = width / ds
        m = min(n - 1, math.ceil(4 * sigma))
        ext = np.concatenate([-dev[m:0:-1], dev, -dev[-2 : -m - 2 : -1]])
        sm = gaussian_filter1d(ext, sigma, axis=0, mode="nearest")[m : m + n]
        out = chord + sm
        out[0], out[-1] = pts[0], pts[-1]
        if polyline_distance(out, poly).max() <= tolerance:
            return out
    return pts


def _piece(poly: FloatArray, ds: float, tolerance: float, human_s0: float) -> PathPiece:
    human_length = float(np.sum(np.linalg.norm(np.diff(poly, axis=0), axis=1)))
    _, pts = _resample(poly, ds)
    pts = _rounded(pts, poly, ds, tolerance)
    s, pts = _resample(pts, ds)  # uniform in the smoothed curve's own arc length
    curve = CubicSpline(s, pts, axis=0, bc_type="natural") if s.size >= 3 else None
    if curve is None:
        d1 = np.tile((pts[-1] - pts[0]) / max(s[-1], 1e-12), (s.size, 1))
        kappa = np.zeros(s.size)
    else:
        d1, d2 = curve(s, 1), curve(s, 2)
        kappa = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.maximum(
            np.linalg.norm(d1, axis=1) ** 3, 1e-12
        )
    tangent = d1 / np.maximum(np.linalg.norm(d1, axis=1, keepdims=True), 1e-12)
    dkappa = np.gradient(kappa, s) if s.size >= 2 else np.zeros(s.size)
    return PathPiece(s, pts, tangent, kappa, dkappa, human_s0, human_length, poly, curve)


def path_pieces(
    v: FloatArray, stops: NDArray[np.int64], ds: float, tolerance: float
) -> list[PathPiece]:
    """The pieces of the vertices ``v`` (no duplicates) between consecutive ``stops``."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(v, axis=0), axis=1))])
    return [
        _piece(v[a : b + 1], ds, tolerance, float(cum[a])) for a, b in itertools.pairwise(stops)
    ]
