"""Shapes and poses of the simulated drawing surface that the controller is not told about.

**Pose.** The true surface frame is the *nominal* one — the :class:`SurfaceFrame` the
controller is told about (any robot's ``default_surface()`` or a given one; by default the
Gen2's mat, ``robot/mjcf.py`` ``SURFACE_CENTRE``, z up) — tilted by ``tilt_deg`` about the
in-plane axis at ``tilt_axis_deg`` from the nominal surface's x (90° = its own y axis, the
original ``surface_tilt_deg``, for the default mat the world y axis; 0° = its x axis), through
its origin, then moved by ``offset`` m along the tilted normal (+ = towards the pen). Its
rotation is R = R_nominal R_tilt, with Rodrigues' R_tilt = I + sin α K + (1 − cos α) K² for
the unit axis k = (cos φ, sin φ, 0) of the nominal frame, α = tilt.

**Shape**, tangent to that frame's plane at its origin (the apex):

* ``"plane"`` — the box of the nominal scene;
* ``"cylinder"`` — radius r, its axis parallel to the in-plane direction at ``axis_deg`` from
  the frame's x (90°: along y, so a stroke along x goes over the crown), centre line at
  origin − r n̂: a drum;
* ``"sphere"`` — radius r, centre at origin − r n̂: a globe.

**True-surface coordinates** of a point p (what the path metrics use):
(x, y) = the first two of Rᵀ (p − origin), i.e. the orthographic projection on the tangent plane
at the apex (the drawing as seen along the apex normal), and h = the signed distance from the
shape (+ = outside): n̂·(p − o) for the plane, ‖(p − c)⊥axis‖ − r for the cylinder,
‖p − c‖ − r for the sphere. The outward normal at p is the gradient of that distance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.mjcf import SURFACE_CENTRE, SURFACE_HALF_SIZE

SHAPES = ("plane", "cylinder", "sphere")
MIN_RADIUS_M = 0.1  # m: gentler than the pen's reach over the mat (a 16 × 10 cm mat on r)


def tilt_rotation(tilt_deg: float, axis_deg: float = 90.0) -> FloatArray:
    """Rotation by ``tilt_deg`` about the in-plane unit axis at ``axis_deg`` from x (Rodrigues)."""
    a = math.radians(tilt_deg)
    phi = math.radians(axis_deg)
    kx, ky = math.cos(phi), math.sin(phi)
    K = np.array([[0.0, 0.0, ky], [0.0, 0.0, -kx], [-ky, kx, 0.0]])
    return np.eye(3) + math.sin(a) * K + (1.0 - math.cos(a)) * (K @ K)


def true_frame(
    offset: float = 0.0,
    tilt_deg: float = 0.0,
    tilt_axis_deg: float = 90.0,
    nominal: SurfaceFrame | None = None,
) -> SurfaceFrame:
    """The true surface frame (module docstring): the ``nominal`` surface (None: the Gen2's
    mat) tilted about its origin, then offset along the tilted normal."""
    tilt = tilt_rotation(tilt_deg, tilt_axis_deg)
    if nominal is None:
        rot, centre = tilt, np.asarray(SURFACE_CENTRE, dtype=float)
    else:
        rot, centre = nominal.rotation @ tilt, nominal.origin
    origin = centre + offset * rot[:, 2]
    return SurfaceFrame(origin=origin, rotation=rot)


@dataclass(frozen=True)
class SurfaceShape:
    """The true surface: a frame (pose of the apex) and a shape.

    Attributes:
        frame: the tangent frame at the apex (:func:`true_frame`).
        shape: ``"plane"``, ``"cylinder"`` or ``"sphere"``.
        radius: m, of the cylinder or sphere (ignored for the plane).
        axis_deg: the cylinder axis' in-plane direction from the frame's x, degrees.
    """

    frame: SurfaceFrame
    shape: str = "plane"
    radius: float = math.inf
    axis_deg: float = 90.0

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ParameterError(f"surface_shape must be one of {SHAPES}, got {self.shape!r}")
        if self.shape != "plane" and not (
            math.isfinite(self.radius) and MIN_RADIUS_M <= self.radius <= 1e3
        ):
            raise ParameterError(
                f"surface_radius of a {self.shape} must be in [{MIN_RADIUS_M}, 1000] m, got "
                f"{self.radius!r}"
            )

    @property
    def centre(self) -> FloatArray:
        """Centre (sphere) or a point of the axis (cylinder), world, m."""
        return self.frame.origin - self.radius * self.frame.normal

    @property
    def axis(self) -> FloatArray:
        """Unit cylinder axis, world."""
        a = math.radians(self.axis_deg)
        return self.frame.rotation @ np.array([math.cos(a), math.sin(a), 0.0])

    def _radial(self, p: FloatArray) -> FloatArray:
        d = p - self.centre
        if self.shape == "cylinder":
            ax = self.axis
            d = d - np.outer(d @ ax, ax) if d.ndim == 2 else d - (d @ ax) * ax
        return d

    def distance(self, p_world: FloatArray) -> FloatArray:
        """Signed distance of world points (…, 3) from the surface, + = outside, m."""
        p = np.asarray(p_world, dtype=float)
        if self.shape == "plane":
            return (p - self.frame.origin) @ self.frame.normal
        return np.linalg.norm(self._radial(p), axis=-1) - self.radius

    def normal_at(self, p_world: FloatArray) -> FloatArray:
        """Outward unit normals (…, 3) of the surface at the points closest to ``p_world``."""
        p = np.asarray(p_world, dtype=float)
        if self.shape == "plane":
            return np.broadcast_to(self.frame.normal, p.shape).copy()
        d = self._radial(p)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def coordinates(self, p_world: FloatArray) -> FloatArray:
        """(…, 3) true-surface coordinates (x, y, h) of world points (module docstring)."""
        p = np.asarray(p_world, dtype=float)
        xy = ((p - self.frame.origin) @ self.frame.rotation)[..., :2]
        return np.concatenate([xy, np.asarray(self.distance(p))[..., None]], axis=-1)

    def place(self, spec: mujoco.MjSpec, body: str, geom: str, depth: float) -> None:
        """Set the surface body's pose and its geom's shape in a scene ``spec`` (before
        compiling): the body at the apex frame, the geom a box (plane, ``depth`` thick),
        a cylinder (axis along ``axis_deg``) or a sphere below it."""
        b = spec.body(body)
        b.pos = self.frame.origin.tolist()
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, self.frame.rotation.ravel())
        b.quat = quat.tolist()
        g = spec.geom(geom)
        if self.shape == "plane":
            return
        r = self.radius
        g.pos = [0.0, 0.0, -r]
        if self.shape == "sphere":
            g.type = mujoco.mjtGeom.mjGEOM_SPHERE
            g.size = [r, 0.0, 0.0]
            g.quat = [1.0, 0.0, 0.0, 0.0]
            return
        # cylinder: MuJoCo's axis is the geom's z; turn it to the in-plane axis direction
        a = math.radians(self.axis_deg)
        ax = np.array([math.cos(a), math.sin(a), 0.0])
        q = np.zeros(4)
        mujoco.mju_quatZ2Vec(q, ax)
        g.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        g.size = [r, float(np.hypot(*SURFACE_HALF_SIZE)), 0.0]
        g.quat = q.tolist()
