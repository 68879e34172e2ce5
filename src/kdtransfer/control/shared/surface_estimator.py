"""Online estimate of the drawing surface (height and normal) from contact points and, where a
wrist F/T sensor is available, the measured contact-force direction.

**Model.** In the *nominal* surface frame (the one the controller is told about; coordinates
x, y, z = height above the nominal plane, m) the real surface near the pen is the plane
z = h + g_x x + g_y y, parameters θ = (h, g_x, g_y) (m, m/m, m/m). Its outward unit normal in
nominal coordinates is n = (−g_x, −g_y, 1)/√(1 + g_x² + g_y²). The plane is the one the pen
tip's reference point (the ``pen_tip`` frame) slides on while in contact: it lies above the
material surface by the tip radius and below it by the contact compliance (the tip is pressed
in); what the controller needs is exactly this plane.

**Estimator**: a regularised recursive least squares (information form), on every update in
contact with a tip position p = (x, y, z) (nominal frame):

    I_k = λ I_{k−1} + (1 − λ) I₀ + φ φᵀ / r_p,        φ = (1, x, y),
    b_k = λ b_{k−1} + (1 − λ) I₀ θ₀ + φ z / r_p,        θ_k = I_k⁻¹ b_k,

with forgetting λ = exp(−dt / memory) per update (time constant ``memory`` s), the prior
θ₀ = 0 (the nominal plane) with information I₀ = diag(1/σ_h², 1/σ_g², 1/σ_g²) and the tip
height noise variance r_p (m²). Forgetting *towards the prior* (not plain exponential
forgetting) keeps a direction the data do not excite at the prior instead of letting its
covariance grow without bound (no wind-up on a straight line). I_k⁻¹ is the covariance of θ.

**Force direction** (optional ``f_dir``: the direction of the surface's force on the pen, world
frame, e.g. from the wrist F/T sensor). Without friction it is the surface normal; sliding
friction adds a component along −(stroke direction). So the component along the stroke is
removed: with u the unit 3-D stroke direction (nominal coordinates, the chord over the last
``DIRECTION_BASELINE`` of contact points; tangent to the surface), f⊥ = f − (f·u) u is along
the normal, and with w the in-plane
unit vector across the stroke (⊥ (u_x, u_y)) the slope across the stroke is
g·w = −(f⊥·w)/(f⊥·ẑ), added as the measurement (0, w_x, w_y)·θ = −(f⊥·w)/(f⊥·ẑ) with
variance r_f (rad²). While the pen does not slide (slower than ``SLIDE_SPEED``) the force
direction is not used: static friction may then point anywhere in its cone (it holds the pen
against the slope, and while the force ramps down it dominates the direction).

**Observability.** From contact points alone the gradient is observed along the directions the
points spread in: a straight stroke along u observes h and g·u but not g·w, the tilt *about*
the stroke direction; that stays at the prior (the nominal surface, zero tilt) unless the force
direction is given. ``SurfaceEstimate.gradient_std`` reports the standard deviation of g along
x and y (the prior's σ_g where unobserved).

**Rate bounds.** The estimate handed out (``SurfaceEstimate``) follows θ_k with its normal
turning by at most ``max_turn_rate`` · dt (rad) and its height moving by at most
``max_height_rate`` · dt (m) per update, so a bad contact point cannot flip the pen.

**How the controller calls it**, once per tick, before it builds its tasks::

    est = SurfaceEstimator(nominal_surface, dt=controller.dt)       # once
    ...
    surf = est.update(p_tip_world, in_contact, f_dir=f_world_unit)  # every tick
    # surf.frame: a SurfaceFrame (origin on the estimated plane below the nominal origin,
    #             z = estimated normal) for the normal-force and pen-axis tasks;
    # surf.height_above(p_tip_world): signed distance to it, for contact-loss decisions
    est.reset()                                                     # with controller.reset()

``in_contact`` should be the controller's own contact state (RAMP_UP/DRAW with a measured force
above its contact threshold); ``f_dir`` None when no F/T direction is available. Between
contacts the estimate is held. The update is a 3 × 3 solve plus rate-bounded rotations in
NumPy (its cost against the controller tick is in README).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame

SLIDE_SPEED = 5e-3  # m/s, slower than this the pen counts as not sliding
DIRECTION_BASELINE = 1e-3  # m, chord length over which the stroke direction is measured


@dataclass(frozen=True)
class SurfaceEstimate:
    """The (rate-bounded) surface estimate.

    Attributes:
        height: m, the plane's height above the nominal origin along the nominal normal.
        normal: (3,) estimated outward unit normal, world frame.
        gradient: (2,) (g_x, g_y) of the handed-out plane in nominal coordinates (tan of the
            tilts).
        origin, rotation: the estimated plane's frame (see :attr:`frame`), world.
        information: (3, 3) the RLS information matrix of θ = (h, g_x, g_y).
        n_points: contact points used since the last reset.
    """

    height: float
    normal: FloatArray
    gradient: FloatArray
    origin: FloatArray
    rotation: FloatArray
    information: FloatArray
    n_points: int

    @cached_property
    def frame(self) -> SurfaceFrame:
        """A :class:`SurfaceFrame` on the estimated plane: origin = the plane's point along the
        nominal normal through the nominal origin, rotation = the nominal one turned by the
        smallest rotation that takes its z to the estimated normal."""
        return SurfaceFrame(origin=self.origin, rotation=self.rotation)

    @property
    def gradient_std(self) -> FloatArray:
        """(2,) standard deviation of g_x, g_y (from the information matrix)."""
        return np.sqrt(np.diag(np.linalg.inv(self.information))[1:])

    @property
    def height_std(self) -> float:
        """m, standard deviation of h."""
        return float(math.sqrt(np.linalg.inv(self.information)[0, 0]))

    @property
    def tilt_deg(self) -> float:
        """Angle between the estimated and the nominal normal, degrees."""
        return math.degrees(math.atan(float(np.hypot(*self.gradient))))

    def height_above(self, p_world: ArrayLike) -> float:
        """Signed distance of a world point from the estimated plane (+ = outside), m."""
        return float(self.normal @ (np.asarray(p_world, dtype=float) - self.origin))


def _positive(name: str, value: float) -> float:
    if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ParameterError(f"SurfaceEstimator: {name} must be a finite number > 0, got {value!r}")
    return float(value)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _axis_angle(axis: FloatArray, s: float, c: float) -> FloatArray:
    """Rotation about the unit ``axis`` by the angle with sine ``s`` and cosine ``c``."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def _rotation_between(a: FloatArray, b: FloatArray) -> FloatArray:
    """The smallest rotation taking unit vector a to unit vector b (Rodrigues)."""
    v = _cross(a, b)
    s = math.sqrt(float(v @ v))
    if s < 1e-15:
        return np.eye(3)  # parallel (the tilt is bounded far below 180°)
    return _axis_angle(v / s, s, float(a @ b))


class SurfaceEstimator:
    """Recursive least-squares estimate of the surface plane (see the module docstring).

    Args:
        nominal: the surface the controller is told about (the prior).
        dt: s between updates (the controller period).
        memory: s, forgetting time constant (λ = exp(−dt/memory)).
        height_prior_std: m, σ_h of the prior on the height.
        tilt_prior_std: σ_g of the prior on each gradient component (≈ rad for small tilts).
        position_noise: m, standard deviation of a contact point's height (√r_p).
        force_direction_noise: rad, standard deviation of the force-direction slope (√r_f).
        max_turn_rate: rad/s, fastest turn of the handed-out normal.
        max_height_rate: m/s, fastest change of the handed-out height.
    """

    def __init__(
        self,
        nominal: SurfaceFrame | None = None,
        dt: float = 1e-3,
        memory: float = 0.5,
        height_prior_std: float = 0.01,
        tilt_prior_std: float = 0.05,
        position_noise: float = 2e-4,
        force_direction_noise: float = 0.05,
        max_turn_rate: float = 1.0,
        max_height_rate: float = 0.05,
    ) -> None:
        self.nominal = SurfaceFrame() if nominal is None else nominal
        if not isinstance(self.nominal, SurfaceFrame):
            raise ParameterError("SurfaceEstimator: nominal must be a SurfaceFrame")
        self.dt = _positive("dt", dt)
        self.memory = _positive("memory", memory)
        self.forgetting = math.exp(-self.dt / self.memory)
        self.info0 = np.diag(
            [
                1.0 / _positive("height_prior_std", height_prior_std) ** 2,
                1.0 / _positive("tilt_prior_std", tilt_prior_std) ** 2,
                1.0 / tilt_prior_std**2,
            ]
        )
        self.r_p = _positive("position_noise", position_noise) ** 2
        self.r_f = _positive("force_direction_noise", force_direction_noise) ** 2
        self.max_turn = _positive("max_turn_rate", max_turn_rate) * self.dt
        self.max_dh = _positive("max_height_rate", max_height_rate) * self.dt
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the nominal surface: the prior, no contact points, no stroke direction."""
        self.info = self.info0.copy()
        self.b = np.zeros(3)
        self.theta: FloatArray = np.zeros(3)
        self._normal_nom = np.array([0.0, 0.0, 1.0])  # handed-out normal, nominal coordinates
        self._height = 0.0
        self._anchor: FloatArray | None = None
        self._anchor_ticks = 0
        self._direction: FloatArray | None = None
        self._sliding = False
        self.n_points = 0
        self._estimate = self._make_estimate()

    @property
    def estimate(self) -> SurfaceEstimate:
        """The current (rate-bounded) estimate."""
        return self._estimate

    # ------------------------------------------------------------------ update
    def update(
        self, p_tip_world: ArrayLike, in_contact: bool, f_dir: ArrayLike | None = None
    ) -> SurfaceEstimate:
        """One update (one controller tick); returns the estimate (held while not in contact).

        Args:
            p_tip_world: (3,) pen-tip position, world frame, m.
            in_contact: whether the pen is on the surface this tick.
            f_dir: (3,) direction of the surface's force on the pen, world frame (any length
                > 0), or None.

        Raises:
            ShapeError, NonFiniteError: a malformed position or force direction.
        """
        p = np.asarray(p_tip_world, dtype=float)
        if p.shape != (3,):
            raise ShapeError(f"SurfaceEstimator.update: p_tip_world must be (3,), got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise NonFiniteError("SurfaceEstimator.update: p_tip_world must be finite")
        if not in_contact:
            self._anchor = None
            return self._estimate
        x, y, z = self.nominal.to_surface(p)
        lam = self.forgetting
        regress = (1.0 - lam) * self.info0  # forgetting towards the prior (θ₀ = 0)
        phi = np.array([1.0, x, y])
        self.info = lam * self.info + regress + np.outer(phi, phi) / self.r_p
        self.b = lam * self.b + phi * z / self.r_p
        self._track_direction(np.array([x, y, z]))
        if f_dir is not None:
            self._add_force_direction(f_dir)
        self.theta = np.asarray(np.linalg.solve(self.info, self.b), dtype=float)
        self.n_points += 1
        self._advance_output()
        self._estimate = self._make_estimate()
        return self._estimate

    def _track_direction(self, p: FloatArray) -> None:
        """The 3-D stroke direction (nominal coordinates): the chord from an anchor point to
        the first contact point ``DIRECTION_BASELINE`` m away (then the anchor moves there).
        The pen slides while the last chord took at most BASELINE / SLIDE_SPEED and less than
        that has passed since."""
        if self._anchor is None:
            self._anchor, self._anchor_ticks = p, 0
            self._sliding = False
            return
        self._anchor_ticks += 1
        step = p - self._anchor
        d = math.sqrt(float(step @ step))
        elapsed = self._anchor_ticks * self.dt
        window = DIRECTION_BASELINE / SLIDE_SPEED
        if d >= DIRECTION_BASELINE:
            self._direction = step / d
            self._sliding = elapsed <= window
            self._anchor, self._anchor_ticks = p, 0
        elif elapsed > window:
            self._sliding = False

    def _add_force_direction(self, f_dir: ArrayLike) -> None:
        f = np.asarray(f_dir, dtype=float)
        if f.shape != (3,):
            raise ShapeError(f"SurfaceEstimator.update: f_dir must be (3,) or None, got {f.shape}")
        if not np.all(np.isfinite(f)):
            raise NonFiniteError("SurfaceEstimator.update: f_dir must be finite")
        fn = self.nominal.rotation.T @ f
        if fn[2] <= 0.1 * float(np.linalg.norm(fn)):  # not a pushing contact force
            return
        if self._direction is None or not self._sliding:
            return  # static friction may point anywhere in its cone: no information
        u = self._direction
        fn = fn - float(fn @ u) * u  # kinetic friction acts along the (3-D) stroke direction
        w = np.array([-u[1], u[0]])
        w /= max(math.sqrt(float(w @ w)), 1e-12)
        phi = np.array([0.0, w[0], w[1]])
        slope = -float(fn[:2] @ w) / float(fn[2])
        self.info += np.outer(phi, phi) / self.r_f
        self.b += phi * slope / self.r_f

    def _advance_output(self) -> None:
        """Move the handed-out normal and height towards θ within the rate bounds."""
        h, gx, gy = self.theta
        target = np.array([-gx, -gy, 1.0]) / math.sqrt(1.0 + gx * gx + gy * gy)
        n = self._normal_nom
        angle = math.acos(max(-1.0, min(1.0, float(n @ target))))
        if angle > self.max_turn:
            axis = _cross(n, target)
            axis /= math.sqrt(float(axis @ axis))
            target = _axis_angle(axis, math.sin(self.max_turn), math.cos(self.max_turn)) @ n
        self._normal_nom = target / math.sqrt(float(target @ target))
        self._height += float(np.clip(h - self._height, -self.max_dh, self.max_dh))

    def _make_estimate(self) -> SurfaceEstimate:
        nom = self.nominal
        n_nom = self._normal_nom
        rotation = nom.rotation @ _rotation_between(np.array([0.0, 0.0, 1.0]), n_nom)
        return SurfaceEstimate(
            height=self._height,
            normal=rotation[:, 2].copy(),
            gradient=-n_nom[:2] / n_nom[2],
            origin=nom.origin + self._height * nom.normal,
            rotation=rotation,
            information=self.info.copy(),
            n_points=self.n_points,
        )
