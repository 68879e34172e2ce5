"""The surface frame: where the drawing plane is, as the controller believes it.

``R`` has columns (x̂, ŷ, n̂) in world coordinates: x̂, ŷ span the drawing plane and n̂ is the
outward normal (from the surface towards the pen). ``origin`` is a point of the surface, m.
A world point p has surface coordinates ``Rᵀ (p − origin)``; the pen presses with force f_n
when the surface pushes back on it with ``f_n n̂``.

Two constructors build R from what one usually knows about a plane:

* :meth:`SurfaceFrame.from_normal` — a point and the outward normal (and optionally an in-plane
  direction for x̂): x̂ is the given direction (or world x, see below) with its component along
  n̂ removed (Gram–Schmidt), ŷ = n̂ × x̂;
* :meth:`SurfaceFrame.from_points` — three points of the plane: origin p0, x̂ along p1 − p0,
  n̂ = (p1 − p0) × (p2 − p0) / ‖·‖ (right-hand rule: p0 → p1 → p2 counter-clockwise seen from the
  side the pen is on).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kdtransfer.exceptions import NonFiniteError, ParameterError
from kdtransfer.interface.arrays import FloatArray

# Centre of the drawing surface's top face in the scene, world (= robot base) frame, m.
DEFAULT_SURFACE_ORIGIN = (0.45, 0.0, 0.0)
# from_normal's default x̂ is world x projected on the plane unless |n̂·x_w| exceeds this
# (the plane is within 30° of facing along world x, e.g. a whiteboard): then ±world y.
X_AXIS_MAX_ALIGNMENT = np.cos(np.deg2rad(30.0))
# Relative size below which a vector counts as zero (a degenerate normal, axis or triangle).
DEGENERATE_REL = 1e-9


def _vector3(name: str, value: object) -> FloatArray:
    """``value`` as a finite float (3,) array; ParameterError/NonFiniteError naming ``name``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{name} must be 3 numbers (m), got {value!r}") from exc
    if arr.shape != (3,):
        raise ParameterError(f"{name} must have shape (3,), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NonFiniteError(f"{name} must be finite, got {arr}")
    return arr


@dataclass(frozen=True)
class SurfaceFrame:
    """A plane with an in-plane frame. Default: the MS9717 mat of ``scene_drawing.xml``."""

    origin: FloatArray = field(default_factory=lambda: np.array(DEFAULT_SURFACE_ORIGIN))
    rotation: FloatArray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        o = np.asarray(self.origin, dtype=float)
        r = np.asarray(self.rotation, dtype=float)
        if o.shape != (3,) or r.shape != (3, 3):
            raise ParameterError("SurfaceFrame needs origin shape (3,) and rotation (3, 3)")
        if not (np.all(np.isfinite(o)) and np.all(np.isfinite(r))):
            raise NonFiniteError("SurfaceFrame origin and rotation must be finite")
        if np.abs(r.T @ r - np.eye(3)).max() > 1e-9 or np.linalg.det(r) < 0:
            raise ParameterError("SurfaceFrame.rotation must be a proper rotation matrix")
        object.__setattr__(self, "origin", o)
        object.__setattr__(self, "rotation", r)

    @classmethod
    def from_normal(
        cls, origin: object, normal: object, x_axis: object | None = None
    ) -> SurfaceFrame:
        """The plane through ``origin`` (m, world) with outward normal ``normal`` (any length).

        x̂ = (a − (a·n̂) n̂) / ‖·‖ with a = ``x_axis`` if given, else world x — or, when
        |n̂·x_w| > cos 30° (a plane facing along world x, e.g. a whiteboard in front of the
        robot), a = sign(n̂·x_w) y_w, which makes ŷ = n̂ × x̂ point up for a vertical board.

        Raises ParameterError if ``normal`` is zero or ``x_axis`` is (nearly) parallel to it.
        """
        o = _vector3("origin", origin)
        n = _vector3("normal", normal)
        size = float(np.linalg.norm(n))
        if size <= DEGENERATE_REL:
            raise ParameterError(f"normal must be a non-zero vector, got {n}")
        n = n / size
        if x_axis is None:
            along_x = float(n[0])
            a = (
                np.array([1.0, 0.0, 0.0])
                if abs(along_x) <= X_AXIS_MAX_ALIGNMENT
                else np.array([0.0, np.sign(along_x), 0.0])
            )
        else:
            a = _vector3("x_axis", x_axis)
        a_size = float(np.linalg.norm(a))
        x = a - (a @ n) * n
        x_size = float(np.linalg.norm(x))
        if a_size <= DEGENERATE_REL or x_size <= 1e-6 * a_size:
            raise ParameterError(
                f"x_axis must have a component in the plane (not parallel to the normal "
                f"{n}), got {a}"
            )
        x = x / x_size
        y = np.cross(n, x)
        return cls(origin=o, rotation=np.column_stack([x, y, n]))

    @classmethod
    def from_points(cls, p0: object, p1: object, p2: object) -> SurfaceFrame:
        """The plane through three points (m, world): origin p0, x̂ along p1 − p0.

        n̂ = (p1 − p0) × (p2 − p0) normalised (right-hand rule). Raises ParameterError when
        two points coincide or the three are collinear (the triangle's area is below
        ``DEGENERATE_REL`` × ‖p1 − p0‖ ‖p2 − p0‖).
        """
        a0, a1, a2 = (_vector3(f"p{i}", p) for i, p in enumerate((p0, p1, p2)))
        e1, e2 = a1 - a0, a2 - a0
        l1, l2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
        if l1 == 0.0 or l2 == 0.0 or float(np.linalg.norm(a2 - a1)) == 0.0:
            raise ParameterError(f"from_points needs three distinct points, got {a0}, {a1}, {a2}")
        n = np.cross(e1, e2)
        if float(np.linalg.norm(n)) <= DEGENERATE_REL * l1 * l2:
            raise ParameterError(
                f"from_points needs three points that are not collinear, got {a0}, {a1}, {a2}"
            )
        return cls.from_normal(a0, n, x_axis=e1)

    @property
    def normal(self) -> FloatArray:
        """Outward unit normal n̂ in the world frame."""
        return self.rotation[:, 2]

    def to_surface(self, p_world: FloatArray) -> FloatArray:
        """Surface coordinates (x, y, height above the plane) of a world point, m."""
        return self.rotation.T @ (np.asarray(p_world, dtype=float) - self.origin)

    def to_world(self, p_surface: FloatArray) -> FloatArray:
        """World point of surface coordinates (x, y[, height]), m."""
        p = np.zeros(3)
        ps = np.asarray(p_surface, dtype=float)
        p[: ps.shape[0]] = ps
        return self.origin + self.rotation @ p

    def tool_rotation(self, yaw: float = 0.0, tool_axis: str = "z") -> FloatArray:
        """Tip orientation with the tool's pressing axis along −n̂, pointing into the surface.

        ``tool_axis`` (one of :data:`TOOL_AXES`) is the tip-frame axis that points into the
        surface: ``"z"`` (default) is a pen perpendicular to the surface; ``"x"`` or ``"y"``
        are for a tool frame that points that axis out of the tip. ``yaw`` (rad) rotates the tip
        frame about −n̂. The tip frame's columns are (for yaw = 0, surface axes x̂, ŷ, n̂)::

            "z": (x̂, −ŷ, −n̂)     "x": (−n̂, −ŷ, −x̂)     "y": (x̂, −n̂, ŷ)

        the same tool pose for each: a frame that names its pressing axis x or y is the pen
        frame relabelled (:class:`~kdtransfer.robot.pen.PenTool` ``tool_axis``).
        """
        if tool_axis not in TOOL_AXES:
            raise ParameterError(f"tool_axis must be one of {TOOL_AXES}, got {tool_axis!r}")
        c, s = np.cos(yaw), np.sin(yaw)
        rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return self.rotation @ rz @ _TOOL_COLUMNS[tool_axis]


TOOL_AXES = ("z", "x", "y")  # tip-frame axes a tool may press with
_TOOL_COLUMNS = {  # the tip frame's axes in surface coordinates, by pressing axis
    "z": np.diag([1.0, -1.0, -1.0]),
    "x": np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]]),
    "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}
