"""Synthetic frames of the 16 × 10-cell pressure mat (Kitronyx MS9717 layout).

Geometry: cell (i, j) has its centre at x = (i − 7.5)·pitch, y = (j − 4.5)·pitch in the surface
frame (origin at the mat centre, x along the drawing direction), so row index i runs along x
(16 cells, ±80 mm at 10 mm pitch) and column index j along y (10 cells, ±50 mm).

Per frame the pen's force F is spread over the cells by a Gaussian footprint of std σ (the foam
spreads the point load over a few cells), integrated exactly over each cell's square:

    f_ij = F · P_x(i) · P_y(j),   P_x(i) = Φ((x_i⁺ − x_pen)/σ) − Φ((x_i⁻ − x_pen)/σ)

and measured as ``max(0, g_ij f_ij + ε_ij)`` with a fixed per-cell calibration gain g_ij
(≈ 1 ± 3 %) and additive noise ε (std ``noise_n`` N), with readings below ``deadband_n`` set to
zero as the mat's firmware does.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from kdtransfer.datasets.session import MAT_SHAPE
from kdtransfer.interface.arrays import FloatArray


def cell_edges(pitch: float) -> tuple[FloatArray, FloatArray]:
    """Cell edges along x (17 values) and y (11 values) in the surface frame, m."""
    rows, cols = MAT_SHAPE
    ex = np.asarray((np.arange(rows + 1) - rows / 2) * pitch, dtype=float)
    ey = np.asarray((np.arange(cols + 1) - cols / 2) * pitch, dtype=float)
    return ex, ey


def mat_frames(
    rng: np.random.Generator,
    force: FloatArray,
    pen_xy: FloatArray,
    *,
    pitch: float,
    footprint_std: float,
    cell_gain: FloatArray,
    noise_n: float,
    deadband_n: float,
) -> FloatArray:
    """Mat frames (k, 16, 10), N per cell, for forces (k,) and pen positions (2, k) in metres."""
    ex, ey = cell_edges(pitch)
    px = np.diff(ndtr((ex[None, :] - pen_xy[0][:, None]) / footprint_std), axis=1)
    py = np.diff(ndtr((ey[None, :] - pen_xy[1][:, None]) / footprint_std), axis=1)
    frames = force[:, None, None] * px[:, :, None] * py[:, None, :]
    frames = frames * cell_gain[None] + noise_n * rng.standard_normal(frames.shape)
    frames[frames < deadband_n] = 0.0
    return np.asarray(frames, dtype=float)
