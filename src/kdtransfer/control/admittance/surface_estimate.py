"""The admittance controller on the surface it estimates: the slope estimate and what it feeds.

The slope g of the surface under the pen is estimated by the hybrid controller's own law
(:mod:`kdtransfer.control.shared.surface_law`, compiled for Python callers in
:mod:`kdtransfer.control.shared.surface_law_function`), from the measured tip velocity
v_s = Rᵀ J v (told frame) and the force reading, in the kernel's order: before the contact
phase machine the normal force it sees (f·n̂ with a tangential reading) and the predicted rise
g·v_xy dt its contact height follows (so contact loss is decided against the estimated
surface); after it the estimate's step. What the estimate feeds, with n̂ = n̂(g_act) the
estimated normal (told frame) and R_s the told surface's rotation (world from told):

* **the tip velocity in contact** (:meth:`EstimatedSurface.tip_velocity`): the in-plane
  command (v_x, v_y) lifted onto the estimated plane, (v_x, v_y, κ g_act·v_xy) (κ = 1 with
  ``feed_forward``, the surface's rise under the sliding pen), plus the admittance law's
  normal speed along n̂: v = (v_x, v_y, κ g_act·v_xy) + v_n n̂ (the two are orthogonal for
  κ = 1). Out of contact (approach, lift) v_n is along the told normal, as before;
* **the pen-axis target** (:meth:`EstimatedSurface.pen_goal`, with ``pen_follows``): the
  pen-perpendicular rotation over the told surface turned by R_s R(n̂) R_sᵀ, R(n̂) the smallest
  rotation taking ẑ to n̂; the pen's tilt for the pre-contact stage is then measured from n̂
  too. Off by default: at 100 Hz on the Gen2 turning the pen while it slides costs more
  (joint 3 at its QP speed bound on a 15° slope, the stroke aborted; a noisier force on the
  told plane) than a pen up to 15° off the normal does (README, "untold surfaces");
* **the reference** (:meth:`EstimatedSurface.reference`): with ``map_reference`` the setpoint's
  (x, y) and in-plane velocity laid on the estimated plane (:func:`~kdtransfer.control.shared.
  surface_law.reference_map`), else as given;
* **the force direction**: the normal force the admittance law and the phase machine act on
  is f·n̂ (with ``project_force`` and a tangential reading), and the rate bound of the tip
  command spares the part of the velocity along n̂ (the admittance law's speed).

With ``SurfaceEstimateSettings(enabled=False)`` g stays 0 and every item is the told
surface's: the controller as it was before the estimate.
"""

from __future__ import annotations

import numpy as np

from kdtransfer.control.admittance.ik import PenTipIK
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.control.shared.surface_law_function import SurfaceLaws
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame


class EstimatedSurface:
    """The slope estimate of one admittance controller over the told ``surface`` (module
    docstring), stepped at ``dt`` (s) with the phase machine's ``contact_floor`` (N);
    ``pen_follows``: the pen-axis target follows the estimated normal.

    Attributes (after :meth:`step`): ``g_act``; ``normal_s``, ``normal_w`` n̂(g_act) in the
    told frame and in world axes; ``pen_normal_w`` the normal the pen is aimed along (world).
    """

    def __init__(
        self,
        surface: SurfaceFrame,
        settings: SurfaceEstimateSettings,
        dt: float,
        contact_floor: float,
        pen_follows: bool = False,
    ) -> None:
        self.settings = settings
        self.pen_follows = pen_follows
        self.laws = SurfaceLaws(settings, dt, contact_floor)
        self._rs = surface.rotation.copy()
        self._rt = np.ascontiguousarray(self._rs.T)
        self._told_normal = surface.normal.copy()
        self._ff = 1.0 if settings.feed_forward else 0.0
        self._map = settings.map_reference
        self._force = np.zeros(3)
        self.reset()

    def reset(self) -> None:
        """Back to the told surface (g = 0)."""
        self.laws.reset()
        self._update()

    def _update(self) -> None:
        laws = self.laws
        self.g_act = laws.g_act
        self.normal_s = laws.normal  # told frame
        self.normal_w = self._rs @ self.normal_s  # world
        self._turn = self._rs @ laws.rotation @ self._rt  # world: told normal → n̂
        self.pen_normal_w = self.normal_w if self.pen_follows else self._told_normal

    @property
    def slope(self) -> tuple[float, float]:
        """(g_x, g_y), the estimate (told frame, m/m)."""
        return self.laws.g

    def tip_velocity_measured(self, ik: PenTipIK, v: FloatArray) -> FloatArray:
        """The tip velocity Rᵀ J v (told frame, m/s) at the IK's last update, joint speeds
        ``v`` (rad/s)."""
        return self._rt @ (ik.jacobian()[:3] @ v)

    def measure(
        self, v_s: FloatArray, f_meas: float, tangential: FloatArray | None
    ) -> tuple[float, float]:
        """Before the phase step: the tip velocity ``v_s`` (told frame, m/s), the tared normal
        reading ``f_meas`` (N) and the tangential reading (told x, y, N; None: none). Returns
        (the normal force the laws act on, N; the predicted rise of the surface this tick, m)."""
        force = self._force
        has_tan = tangential is not None
        if tangential is not None:
            force[0], force[1] = float(tangential[0]), float(tangential[1])
        else:
            force[0] = force[1] = 0.0
        force[2] = f_meas
        f_n = self.laws.measure(v_s, force, has_tan)
        return f_n, self.laws.advance

    def step(self, contact: bool, f_ref_prev: float, f_ref: float) -> None:
        """After the phase step: advance the estimate (``contact``: the new phase is a contact
        phase; the force reference before and after it, N)."""
        self.laws.step(contact, f_ref_prev, f_ref)
        self._update()

    def reference(self, p: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The setpoint's in-plane position (m) and velocity (m/s) on the estimated plane
        (``map_reference``), else as given (told frame, the first two components)."""
        p2, v2 = np.asarray(p, dtype=float)[:2], np.asarray(v, dtype=float)[:2]
        if not self._map:
            return p2, v2
        m = self.laws.rotation[:2, :2]  # reference_map's block (module docstring)
        return m @ p2, m @ v2

    def tip_velocity(self, vx: float, vy: float, v_n: float, contact: bool) -> FloatArray:
        """The wanted tip velocity (told frame, m/s) of the module docstring."""
        if not contact:
            return np.array([vx, vy, v_n])
        g = self.g_act
        rise = self._ff * (float(g[0]) * vx + float(g[1]) * vy)
        return np.array([vx, vy, rise]) + v_n * self.normal_s

    def pen_goal(self, told_goal: FloatArray) -> FloatArray:
        """The pen's orientation target (world from tip) from the pen-perpendicular rotation
        over the told surface ``told_goal``: turned onto the estimated normal with
        ``pen_follows``, else ``told_goal`` itself."""
        return self._turn @ told_goal if self.pen_follows else told_goal
