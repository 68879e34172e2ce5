"""Synthetic Azure Kinect fingertip tracking: camera pose, jitter, confidence, dropouts, outliers.

Frames: the camera looks down on the mat, so its optical (z) axis points *into* the surface,
opposite to the surface frame's outward normal; camera x runs along surface x and camera y
along −surface y (a 180° turn about x), then the mount adds a small tilt about a random
horizontal axis and an optional yaw about the normal. The returned 4 × 4 ``T_cs`` maps camera
coordinates to surface coordinates, ``p_s = R p_c + t``.

Measurement per 30 Hz frame: the true fingertip plus isotropic Gaussian jitter (``jitter_m``,
about 1.5 mm), confidence 2 (medium) normally and 1 (low) on some frames, whose jitter is larger.
Tracking is lost (NaN column, confidence 0) on isolated frames and, in some trials, over one
contiguous ~200 ms stretch. A few frames are outliers: the tracker snaps 5-15 cm away in a random
direction, and their confidence flag is usually still 2 (the flags are not reliable).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from kdtransfer.interface.arrays import FloatArray


def rotation(axis: FloatArray, angle: float) -> FloatArray:
    """Rotation matrix for ``angle`` (rad) about the unit vector ``axis`` (Rodrigues)."""
    a = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return np.asarray(np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k), dtype=float)


def camera_to_surface(
    rng: np.random.Generator, *, height: float, tilt_deg: float, yaw_deg: float
) -> FloatArray:
    """A 4 × 4 camera-to-surface transform for a camera ``height`` m above the mat centre.

    The camera centre is offset by up to 3 cm sideways from the mat centre; its optical axis
    deviates from −z_surface by exactly ``tilt_deg`` about a random horizontal axis.
    """
    look_down = np.diag([1.0, -1.0, -1.0])  # camera axes expressed in the surface frame
    phi = rng.uniform(0.0, 2 * np.pi)
    tilt = rotation(np.array([np.cos(phi), np.sin(phi), 0.0]), np.deg2rad(tilt_deg))
    yaw = rotation(np.array([0.0, 0.0, 1.0]), np.deg2rad(yaw_deg))
    r = yaw @ tilt @ look_down
    t = np.array([rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), height])
    out = np.eye(4)
    out[:3, :3] = r
    out[:3, 3] = t
    return out


def surface_to_camera(points_s: FloatArray, t_cs: FloatArray) -> FloatArray:
    """Map (3, k) surface-frame points into the camera frame: p_c = Rᵀ (p_s − t)."""
    r, t = t_cs[:3, :3], t_cs[:3, 3]
    return np.asarray(r.T @ (points_s - t[:, None]), dtype=float)


@dataclass
class CameraMeasurement:
    """One trial's measured fingertip track and the indices the generator corrupted."""

    xyz: FloatArray
    confidence: NDArray[np.int64]
    outliers: NDArray[np.int64]
    dropouts: NDArray[np.int64]


def measure_fingertip(
    rng: np.random.Generator,
    truth_c: FloatArray,
    *,
    jitter_m: float,
    low_conf_rate: float,
    dropout_rate: float,
    outlier_rate: float,
    long_dropout_frames: int,
) -> CameraMeasurement:
    """Corrupt the true camera-frame track (3, k) as a body tracker would."""
    k = int(truth_c.shape[1])
    xyz = truth_c + jitter_m * rng.standard_normal((3, k))
    confidence = np.full(k, 2, dtype=np.int64)
    low = rng.random(k) < low_conf_rate
    confidence[low] = 1
    # half of the low-confidence frames really are worse (×2.5 jitter); the rest are fine
    worse = low & (rng.random(k) < 0.5)
    xyz[:, worse] += 2.3 * jitter_m * rng.standard_normal((3, int(worse.sum())))

    lost = rng.random(k) < dropout_rate
    if long_dropout_frames > 0:
        start = int(rng.integers(k // 4, 3 * k // 4 - long_dropout_frames))
        lost[start : start + long_dropout_frames] = True
    lost[0] = lost[-1] = False  # keep the ends so every trial has a defined start and end

    candidates = np.flatnonzero(~lost)
    candidates = candidates[(candidates > 0) & (candidates < k - 1)]
    n_out = int(rng.binomial(candidates.size, outlier_rate))
    outliers = np.sort(rng.choice(candidates, size=n_out, replace=False))
    for idx in outliers:
        direction = rng.standard_normal(3)
        direction /= np.linalg.norm(direction)
        xyz[:, idx] += rng.uniform(0.05, 0.15) * direction
    confidence[outliers] = np.where(rng.random(n_out) < 0.7, 2, 1)

    xyz[:, lost] = np.nan
    confidence[lost] = 0
    return CameraMeasurement(
        xyz=xyz,
        confidence=confidence,
        outliers=outliers.astype(np.int64),
        dropouts=np.flatnonzero(lost).astype(np.int64),
    )
