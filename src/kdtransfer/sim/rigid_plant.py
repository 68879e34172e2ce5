"""A Pinocchio plant for closed-loop tests without MuJoCo: arm + pen tip on a spring-damper plane.

Dynamics: forward dynamics by the articulated-body algorithm (``pin.aba``, with the model's
rotor inertias) under τ + τ_ext − D v, where D is the joint viscous damping of the robot model
(``RobotModel.damping``, the same as the MJCF's) and τ_ext = J_pᵀ F the joint torque of the
contact force F at the pen tip (J_p the tip's position Jacobian, world axes). Semi-implicit
Euler at ``dt`` (default 1 ms): v ← v + q̈ dt, q ← q ⊕ v dt (``pin.integrate``).

Contact (:class:`SpringContact`) against the plane through ``surface.origin`` with normal n̂:
with penetration δ = −(p − o)·n̂ > 0 and normal tip speed ż = ṗ·n̂, the normal force is
f_n = max(0, k δ − c ż) (a spring-damper that only pushes); Coulomb friction
F_t = −μ f_n v_t / max(‖v_t‖, v_ε) opposes the tangential tip velocity v_t, regularised below
v_ε = max(5 mm/s, 4 μ f_n dt) so that the explicit friction stays stable (viscous coefficient
μ f_n / v_ε times dt over an effective tip mass ≥ 0.25 kg stays below 1). F = f_n n̂ + F_t.
The force is computed from the state at the start of the step and held through it. A stiffness
k sinks the tip by f / k (6 N: 1.2 mm at 5 kN/m, 0.2 mm at 30 kN/m).

The sensor hands the controller this step's contact force projected on the frame the
controller believes in (``measured``: normal part clipped at 0, in-plane part), one step old
when read before the next step, like the simulator's wrist sensor without noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
V_EPS_MIN = 5e-3  # m/s, friction regularisation speed floor


@dataclass(frozen=True)
class SpringContact:
    """Spring-damper pen-tip contact with Coulomb friction (module docstring).

    Attributes:
        stiffness: k, N/m, in [100, 1e6].
        damping: c, N·s/m, >= 0.
        friction: μ, in [0, 2].
    """

    stiffness: float = 5000.0
    damping: float = 100.0
    friction: float = 0.3

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("stiffness", 100.0, 1e6),
            ("damping", 0.0, 1e5),
            ("friction", 0.0, 2.0),
        ):
            val = getattr(self, name)
            if not (isinstance(val, int | float) and math.isfinite(val) and lo <= val <= hi):
                raise ParameterError(f"SpringContact.{name} must be in [{lo}, {hi}], got {val!r}")

    @classmethod
    def with_sink(cls, sink: float, force: float = 6.0, **fields: float) -> SpringContact:
        """The contact whose tip sinks ``sink`` m under ``force`` N (k = force / sink)."""
        if not (math.isfinite(sink) and sink > 0.0):
            raise ParameterError(f"sink must be a positive length in m, got {sink!r}")
        return cls(stiffness=force / sink, **fields)


class RigidPlant:
    """The arm of ``robot`` (own Pinocchio data) pressing its pen tip on a spring-damper plane.

    Attributes:
        q, v: joint state, rad and rad/s (updated by :meth:`step`).
        force_world: (3,) contact force of the plane on the tip during the last step, N.
        normal_force: its normal part f_n, N.
        tip_position_at_step: (3,) world tip position at the start of the last step, m.
    """

    def __init__(
        self,
        robot: RobotModel,
        q0: FloatArray,
        surface: SurfaceFrame,
        contact: SpringContact | None = None,
        dt: float = 1e-3,
    ) -> None:
        q0 = np.asarray(q0, dtype=float)
        if q0.shape != (robot.nq,) or not np.all(np.isfinite(q0)):
            raise ParameterError(f"q0 must be {robot.nq} finite angles, got shape {q0.shape}")
        if not (math.isfinite(dt) and 1e-5 <= dt <= 1e-2):
            raise ParameterError(f"dt must be in [1e-5, 1e-2] s, got {dt!r}")
        self.robot, self.surface, self.dt = robot, surface, float(dt)
        self.contact = SpringContact() if contact is None else contact
        self.model = robot.model
        self.data = robot.model.createData()
        self.q = q0.copy()
        self.v = np.zeros(robot.nv)
        self.force_world = np.zeros(3)
        self.normal_force = 0.0
        self.tip_position_at_step = np.full(3, np.nan)
        self._fid = robot.tip_frame_id

    def tip(self) -> tuple[FloatArray, FloatArray]:
        """(position, position Jacobian) of the pen tip at the current q, world axes."""
        m, d = self.model, self.data
        pin.forwardKinematics(m, d, self.q)
        pose = pin.updateFramePlacement(m, d, self._fid)
        jac = pin.computeFrameJacobian(m, d, self.q, self._fid, LWA)[:3]
        return pose.translation.copy(), jac

    def tip_position(self) -> FloatArray:
        """World position of the pen tip at the current q, m."""
        return self.tip()[0]

    def contact_force(self, p: FloatArray, jac: FloatArray) -> FloatArray:
        """World force of the plane on the tip at tip position ``p`` (module docstring)."""
        c, n = self.contact, self.surface.normal
        depth = -float((p - self.surface.origin) @ n)
        if depth <= 0.0:
            return np.zeros(3)
        vel = jac @ self.v
        vn = float(vel @ n)
        fn = max(0.0, c.stiffness * depth - c.damping * vn)
        vt = vel - vn * n
        v_eps = max(V_EPS_MIN, 4.0 * c.friction * fn * self.dt)
        return fn * n - c.friction * fn * vt / max(float(np.linalg.norm(vt)), v_eps)

    def step(self, tau: FloatArray) -> None:
        """Advance one step ``dt`` under joint torque ``tau`` (N·m)."""
        p, jac = self.tip()
        self.tip_position_at_step = p
        f = self.contact_force(p, jac)
        self.force_world = f
        self.normal_force = float(f @ self.surface.normal)
        tau_total = np.asarray(tau, dtype=float) + jac.T @ f - self.robot.damping * self.v
        qdd = pin.aba(self.model, self.data, self.q, self.v, tau_total)
        self.v = self.v + qdd * self.dt
        self.q = pin.integrate(self.model, self.q, self.v * self.dt)

    def measured(self, frame: SurfaceFrame) -> tuple[float, FloatArray]:
        """(normal force clipped at 0, in-plane force) of the last step in ``frame``, N."""
        local = frame.rotation.T @ self.force_world
        return max(0.0, float(local[2])), local[:2].copy()
