"""Camera frame → surface frame of the robot: a plane fit plus the user's drawing mapping.

Two steps, both rigid or similarity maps:

1. **Plane frame** (``transform_``, 4 × 4, camera → surface): fitted from fingertip points by
   SVD. With centroid ``c`` and ``U Σ Vᵀ = [p_i - c]``, the normal ``n`` is the right singular
   vector of the smallest singular value, oriented towards the camera (``n · (0 - c) > 0``:
   the outward normal, from the table towards the pen). In-plane x is chosen by ``x_axis``
   (drawing direction by default), y = n × x. The origin is ``origin`` (the mat centre in
   camera coordinates, if known) or the centroid, moved along ``-n`` by ``fingertip_height``
   so that the fingertip sits at ``z = fingertip_height``.
2. **Drawing mapping** (the user's placement of the drawing on the robot's mat):
   ``p_robot = offset + scale · Rot(rotation_deg) · p_xy``, then a check against the
   :class:`~kdtransfer.tracking.workspace.DrawingArea`.

If the points hardly spread across the stroke (a straight line: RMS spread of the second
singular direction below ``min_spread``), or the SVD normal is more than ``max_tilt_deg`` away
from the camera's optical axis (a camera looking at the mat cannot be that far off; this happens
when out-of-plane jitter exceeds the sideways spread), the plane's roll about the stroke is
unobservable: the normal is then the camera's ``-z`` axis made orthogonal to the principal
(stroke) direction, and ``degenerate_`` is True. Tilt along the stroke is still recovered.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import cast

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, NotFittedError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.tracking.workspace import DrawingArea

_X_AXES = ("stroke", "principal", "camera")


def _points(x: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(x, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != 3:
        raise ShapeError(f"SurfaceCalibration: {name} must have shape (3, k) (m), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(
            f"SurfaceCalibration: {name} holds NaN/inf; drop lost frames first, e.g. "
            "points[:, np.isfinite(points).all(axis=0)]"
        )
    return arr


def _unit(v: FloatArray) -> FloatArray:
    return v / np.linalg.norm(v)


class SurfaceCalibration:
    """Maps fingertip positions from the camera frame to xy in the robot's surface frame.

    Args:
        offset: (x, y) translation of the drawing on the robot's mat, m.
        rotation_deg: rotation of the drawing about the surface normal, degrees.
        scale: uniform scale of the drawing, > 0.
        area: the reachable drawing area (default: the MS9717 mat).
        x_axis: in-plane x of the plane frame: ``"stroke"`` (mean start → end direction of
            the strokes), ``"principal"`` (largest singular direction, sign along the stroke),
            ``"camera"`` (camera x projected on the plane) or a 3-vector in the camera frame.
        fingertip_height: height of the fingertip above the surface while drawing, m.
        min_spread: RMS spread across the stroke below which the fit is degenerate, m.
        max_tilt_deg: largest plausible angle between the normal and the camera axis, degrees.

    Fitted attributes: ``transform_`` (4 × 4 camera → surface), ``normal_`` and ``origin_``
    (camera frame), ``tilt_deg_`` (angle between ``normal_`` and the camera's -z axis),
    ``rms_residual_`` (m, distance of the points to the plane), ``degenerate_``.
    """

    def __init__(
        self,
        *,
        offset: ArrayLike = (0.0, 0.0),
        rotation_deg: float = 0.0,
        scale: float = 1.0,
        area: DrawingArea | None = None,
        x_axis: str | ArrayLike = "stroke",
        fingertip_height: float = 0.0,
        min_spread: float = 0.005,
        max_tilt_deg: float = 20.0,
    ) -> None:
        off = np.asarray(offset, dtype=float)
        if off.shape != (2,) or not np.all(np.isfinite(off)):
            raise ParameterError(
                f"SurfaceCalibration: offset must be 2 finite numbers (m), got {offset!r}"
            )
        for name, val in (("rotation_deg", rotation_deg), ("fingertip_height", fingertip_height)):
            if not (isinstance(val, int | float) and math.isfinite(val)):
                raise ParameterError(
                    f"SurfaceCalibration: {name} must be a finite number, got {val!r}"
                )
        if not (isinstance(scale, int | float) and math.isfinite(scale) and scale > 0):
            raise ParameterError(
                f"SurfaceCalibration: scale must be a finite number > 0, got {scale!r}"
            )
        if not (isinstance(min_spread, int | float) and min_spread >= 0):
            raise ParameterError(
                f"SurfaceCalibration: min_spread must be >= 0 m, got {min_spread!r}"
            )
        if not (isinstance(max_tilt_deg, int | float) and 0 < max_tilt_deg <= 90):
            raise ParameterError(
                f"SurfaceCalibration: max_tilt_deg must be in (0, 90], got {max_tilt_deg!r}"
            )
        if isinstance(x_axis, str):
            if x_axis not in _X_AXES:
                raise ParameterError(
                    f"SurfaceCalibration: x_axis must be one of {_X_AXES} or a 3-vector, "
                    f"got {x_axis!r}"
                )
        else:
            xv = np.asarray(x_axis, dtype=float)
            if xv.shape != (3,) or not np.all(np.isfinite(xv)) or np.linalg.norm(xv) == 0:
                raise ParameterError(
                    f"SurfaceCalibration: x_axis vector must be a non-zero 3-vector, got {x_axis!r}"
                )
            x_axis = xv
        self.offset = off
        self.rotation_deg = float(rotation_deg)
        self.scale = float(scale)
        self.area = area if area is not None else DrawingArea()
        self.x_axis = x_axis
        self.fingertip_height = float(fingertip_height)
        self.min_spread = float(min_spread)
        self.max_tilt_deg = float(max_tilt_deg)

    # ------------------------------------------------------------------ fitting
    def fit(
        self, points: ArrayLike | Sequence[ArrayLike], origin: ArrayLike | None = None
    ) -> SurfaceCalibration:
        """Fit the plane frame from fingertip points in the camera frame; returns ``self``.

        Args:
            points: (3, k) array, or a list of (3, k_i) arrays (one per stroke/trial), m.
            origin: the surface-frame origin (mat centre) in camera coordinates, m, (3,);
                None uses the centroid of the points.
        """
        raw: list[ArrayLike] = (
            [points]
            if isinstance(points, np.ndarray)
            else list(cast("Sequence[ArrayLike]", points))
        )
        if not raw:
            raise ShapeError("SurfaceCalibration.fit: no points given")
        strokes = [_points(s, "points") for s in raw]
        P = np.concatenate(strokes, axis=1)
        if P.shape[1] < 3:
            raise ShapeError(f"SurfaceCalibration.fit: need at least 3 points, got {P.shape[1]}")
        c = P.mean(axis=1)
        _, sv, vt = np.linalg.svd((P - c[:, None]).T, full_matrices=False)
        if sv[0] <= 0.0:
            raise ParameterError("SurfaceCalibration.fit: all points coincide; no plane to fit")
        travel = sum((s[:, -1] - s[:, 0] for s in strokes), start=np.zeros(3))  # start -> end
        principal = vt[0] if float(vt[0] @ travel) >= 0 else -vt[0]
        spread = sv[1] / math.sqrt(P.shape[1])
        n = vt[2]
        off_axis = math.degrees(math.acos(min(1.0, abs(float(n[2])))))
        self.degenerate_ = bool(spread < self.min_spread or off_axis > self.max_tilt_deg)
        if self.degenerate_:  # roll about the stroke unobservable: take it from the camera
            cam = np.array([0.0, 0.0, -1.0])
            n = _unit(cam - (cam @ principal) * principal)
        if float(n @ (-c)) < 0.0:  # towards the camera (the camera sits on the pen's side)
            n = -n
        x = self._x_direction(principal, travel)
        x = x - (x @ n) * n
        if np.linalg.norm(x) < 1e-9:
            raise ParameterError("SurfaceCalibration.fit: x_axis is parallel to the surface normal")
        x = _unit(x)
        y = np.cross(n, x)
        o = c if origin is None else np.asarray(origin, dtype=float).reshape(3)
        if not np.all(np.isfinite(o)):
            raise NonFiniteError("SurfaceCalibration.fit: origin must be finite")
        o = o - (o - c) @ n * n - self.fingertip_height * n  # onto the plane, then down to the mat
        self._set_frame(np.vstack([x, y, n]), o)
        self.rms_residual_ = float(sv[2] / math.sqrt(P.shape[1]))
        return self

    def _x_direction(self, principal: FloatArray, travel: FloatArray) -> FloatArray:
        if isinstance(self.x_axis, np.ndarray):
            return _unit(self.x_axis)
        if self.x_axis == "camera":
            return np.array([1.0, 0.0, 0.0])
        if self.x_axis == "principal":
            return principal
        if np.linalg.norm(travel) < 1e-9:
            raise ParameterError(
                "SurfaceCalibration.fit: x_axis='stroke' needs strokes with distinct start and "
                "end; use x_axis='principal' or 'camera'"
            )
        return _unit(travel)

    def _set_frame(self, R_sc: FloatArray, origin_cam: FloatArray) -> None:
        """R_sc rows are the surface axes in camera coordinates; origin in camera frame."""
        T = np.eye(4)
        T[:3, :3] = R_sc
        T[:3, 3] = -R_sc @ origin_cam
        self.transform_ = T
        self.normal_ = R_sc[2].copy()
        self.origin_ = np.asarray(origin_cam, dtype=float).copy()
        self.tilt_deg_ = float(np.degrees(np.arccos(np.clip(-self.normal_[2], -1.0, 1.0))))

    @classmethod
    def from_transform(cls, transform: ArrayLike, **mapping: object) -> SurfaceCalibration:
        """A calibration from a known 4 × 4 camera → surface transform (rigid).

        ``mapping`` takes the constructor's keyword arguments (offset, rotation_deg, ...).
        """
        T = np.asarray(transform, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ShapeError(
                f"SurfaceCalibration.from_transform: need a finite 4x4 matrix, got {T.shape}"
            )
        R = T[:3, :3]
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise ParameterError(
                "SurfaceCalibration.from_transform: rotation part is not a proper rotation"
            )
        cal = cls(**mapping)  # type: ignore[arg-type]
        cal._set_frame(R.copy(), -R.T @ T[:3, 3])
        cal.transform_ = T.copy()
        cal.rms_residual_ = float("nan")
        cal.degenerate_ = False
        return cal

    def _check_fitted(self) -> None:
        if not hasattr(self, "transform_"):
            raise NotFittedError("SurfaceCalibration: call fit(points) or from_transform(T) first")

    # ------------------------------------------------------------------ mapping
    def to_surface(self, points: ArrayLike) -> FloatArray:
        """Camera-frame points (3, k) → surface-frame points (3, k), m (before the mapping)."""
        self._check_fitted()
        P = _points(points, "points")
        return self.transform_[:3, :3] @ P + self.transform_[:3, 3:4]

    def from_surface(self, points: ArrayLike) -> FloatArray:
        """Surface-frame points (3, k) → camera-frame points (3, k), m."""
        self._check_fitted()
        P = _points(points, "points")
        R = self.transform_[:3, :3]
        return R.T @ (P - self.transform_[:3, 3:4])

    @property
    def mapping_matrix(self) -> FloatArray:
        """The drawing mapping as a 3 × 3 homogeneous 2-D matrix."""
        th = math.radians(self.rotation_deg)
        c, s = math.cos(th), math.sin(th)
        M = np.eye(3)
        M[:2, :2] = self.scale * np.array([[c, -s], [s, c]])
        M[:2, 2] = self.offset
        return M

    def apply_mapping(self, xy: ArrayLike) -> FloatArray:
        """Plane-frame xy (k, 2) → robot surface-frame xy (k, 2): offset + scale·Rot·xy."""
        p = np.asarray(xy, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ShapeError(f"SurfaceCalibration: xy must have shape (k, 2), got {p.shape}")
        M = self.mapping_matrix
        return p @ M[:2, :2].T + M[:2, 2]

    def invert_mapping(self, xy: ArrayLike) -> FloatArray:
        """Inverse of :meth:`apply_mapping`."""
        p = np.asarray(xy, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ShapeError(f"SurfaceCalibration: xy must have shape (k, 2), got {p.shape}")
        M = self.mapping_matrix
        return np.asarray(np.linalg.solve(M[:2, :2], (p - M[:2, 2]).T).T, dtype=float)

    def to_drawing(self, points: ArrayLike, *, check: bool = True) -> FloatArray:
        """Camera-frame fingertip points (3, k) → robot surface-frame xy (k, 2), m.

        Raises:
            WorkspaceError: (with ``check``) some point lands outside ``area``; the message says
                by how many mm on which side.
        """
        xy = self.apply_mapping(self.to_surface(points)[:2].T)
        if check:
            self.area.check(xy)
        return xy

    def __repr__(self) -> str:
        fitted = f", tilt={self.tilt_deg_:.2f} deg" if hasattr(self, "tilt_deg_") else ""
        return (
            f"SurfaceCalibration(offset={self.offset.tolist()}, rotation_deg={self.rotation_deg}, "
            f"scale={self.scale}{fitted})"
        )
