"""A pure-Pinocchio rigid-contact integrator for controller tests and benchmarks (no MuJoCo).

Unlike :mod:`kdtransfer.sim.rigid_plant` (a spring-damper contact, the compliant plant of the
closed-loop tests), the contact here is a hard constraint: the tip cannot sink into the plane
except by the Baumgarte drift, so the measured force is the constraint force λ.

The pen tip touches the plane z_s = ``surface_height`` (surface frame). While in contact the
normal constraint J_n q̈ + (J̇v)_n = −Kb z − Db ż (Baumgarte stabilisation) is solved together
with the dynamics in one KKT system for (q̈, λ); contact releases when λ would be negative.
Coulomb friction −μ λ v_t/|v_t| (smoothed below max(5 mm/s, 4 μ λ dt) for stability) acts
on the tip in the plane.
Semi-implicit Euler: v ← v + q̈ dt, q ← q + v dt.
"""

from __future__ import annotations

import numpy as np

from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel

KB, DB = 400.0, 40.0


class RigidContactSim:
    """The arm touching the plane ``z_s = surface_height`` of ``surface`` (module docstring).

    ``step(tau)`` advances one period ``dt`` (s) under the joint torques ``tau`` (N·m); the
    state is ``q``, ``v`` (rad, rad/s), the normal contact force ``force`` (N, the constraint
    force λ ≥ 0) and the in-plane friction force ``tangential`` (N, surface x, y) of that step;
    ``mu`` is the Coulomb friction coefficient.
    """

    def __init__(
        self,
        robot: RobotModel,
        q0: np.ndarray,
        surface: SurfaceFrame | None = None,
        surface_height: float = 0.0,
        mu: float = 0.3,
        dt: float = 1e-3,
    ) -> None:
        self.robot, self.dt, self.mu = robot, dt, mu
        self.surface = surface or SurfaceFrame()
        self.h0 = surface_height
        self.q = np.array(q0, dtype=float)
        self.v = np.zeros(robot.nv)
        self.force = 0.0
        self.tangential = np.zeros(2)

    def tip(self) -> np.ndarray:
        """The pen tip in the surface frame (m)."""
        return self.surface.to_surface(self.robot.tip_pose(self.q).translation)

    def step(self, tau: np.ndarray) -> None:
        """One semi-implicit Euler step under ``tau`` (N·m)."""
        r, q, v, dt = self.robot, self.q, self.v, self.dt
        t = r.update(q, v)
        rt = self.surface.rotation.T
        js = rt @ t.J[:3]
        drift = rt @ t.drift[:3]
        p = rt @ (t.p - self.surface.origin)
        vs = js @ v
        z = p[2] - self.h0
        # friction from the last normal force
        vt = vs[:2]
        # regularisation speed: keeps the explicit viscous part stable (c dt / m < 0.5 with
        # c = μ λ / v_eps and an effective tip mass of at least 0.5 kg)
        v_eps = max(5e-3, 4.0 * self.mu * self.force * dt)
        speed = max(float(np.linalg.norm(vt)), v_eps)
        ft = -self.mu * self.force * vt / speed
        rhs = tau - t.h + js[:2].T @ ft
        qdd = np.linalg.solve(t.M, rhs)
        lam = 0.0
        if z <= 0.0:
            jn = js[2]
            kkt = np.zeros((r.nv + 1, r.nv + 1))
            kkt[: r.nv, : r.nv] = t.M
            kkt[: r.nv, r.nv] = -jn
            kkt[r.nv, : r.nv] = jn
            sol = np.linalg.solve(kkt, np.concatenate([rhs, [-drift[2] - KB * z - DB * vs[2]]]))
            if sol[-1] > 0.0:
                qdd, lam = sol[: r.nv], float(sol[-1])
        self.force = lam
        self.tangential = ft if lam > 0 else np.zeros(2)
        self.v = v + qdd * dt
        self.q = q + self.v * dt
