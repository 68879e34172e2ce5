"""The robot model the controller uses every tick: Pinocchio dynamics plus limits and a tool tip.

Convention (used everywhere in kdtransfer): the three continuous joints of the Gen2 are treated
as revolute joints with the URDF's ±2π range, so ``nq == nv == 6`` and q is a plain angle vector
in rad (no cos/sin pairs). Dynamics follow Pinocchio:

    M(q) q̈ + h(q, v) = τ + Jᵀ(q) f,   with M including the reflected rotor inertia (armature)

Frames: the tip Jacobian is expressed in ``LOCAL_WORLD_ALIGNED`` (origin at the tip, axes of
the world), rows (vx, vy, vz, ωx, ωy, ωz); ``tip_drift`` is J̇(q, v) v, the classical
acceleration of the tip when q̈ = 0, in the same frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from kdtransfer.exceptions import NonFiniteError, ShapeError, UnknownNameError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.robot.limits import JointLimits
from kdtransfer.robot.pen import PenTool
from kdtransfer.robot.tool import ToolBody

if TYPE_CHECKING:
    from kdtransfer.interface.surface import SurfaceFrame

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
# default_surface() without a given origin: this fraction of the summed joint-to-joint and
# last-joint-to-tip distances ahead of the base (0.34 puts the Gen2's at its 0.45 m).
SURFACE_REACH_FRACTION = 0.34


@dataclass
class DynamicsTerms:
    """Preallocated buffers filled by :meth:`RobotModel.update` (read, don't keep references).

    Attributes:
        M: joint-space inertia matrix (nv, nv), kg·m², symmetric, armature included.
        h: bias forces C(q, v) v + g(q), (nv,), N·m.
        J: tip Jacobian (6, nv), LOCAL_WORLD_ALIGNED.
        drift: J̇ v (6,), m/s² and rad/s².
        p: tip position in the world, m.
        R: tip orientation (3, 3), world from tip.
    """

    M: FloatArray
    h: FloatArray
    J: FloatArray
    drift: FloatArray
    p: FloatArray
    R: FloatArray


class RobotModel:
    """A fixed-base arm with a tool-tip frame, limits and the per-tick dynamics accessors.

    Optional attributes, set by the constructors that know them (``kinova_gen2``,
    ``arm_from_urdf``) and read by the MuJoCo model generator and the start-posture IK:
    ``arm_inertias`` (link inertias without the tool, joint frames), ``tool``
    (:class:`ToolBody`), ``urdf_path`` and ``package_dirs`` (collision meshes),
    ``surface_origin`` (centre of :meth:`default_surface`, m) and ``ik_seed`` (rad).
    ``tool_axis`` is the tip-frame axis the tool points along, out of its tip (default "z"; a
    :class:`PenTool` with another ``tool_axis`` sets it): the start posture, the MuJoCo pen and
    the hybrid controller's default tool-axis task press with it.
    """

    arm_inertias: list[pin.Inertia] | None = None
    tool: ToolBody | None = None
    urdf_path: Path | None = None
    package_dirs: tuple[str, ...] = ()
    surface_origin: tuple[float, ...] | None = None
    ik_seed: FloatArray | None = None
    tool_axis: str = "z"

    def __init__(
        self,
        model: pin.Model,
        tip_frame: str,
        limits: JointLimits,
        damping: FloatArray,
        friction: FloatArray,
        pen: PenTool | None = None,
        name: str = "robot",
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.name = name
        self.limits = limits
        self.pen = pen
        self.damping = np.asarray(damping, dtype=float)
        self.friction = np.asarray(friction, dtype=float)
        self.nq = int(model.nq)
        self.nv = int(model.nv)
        self.joint_names = [model.names[i] for i in range(1, model.njoints)]
        self.tip_frame = tip_frame
        self.tip_frame_id = self.frame_id(tip_frame)
        nv = self.nv
        self.terms = DynamicsTerms(
            M=np.zeros((nv, nv)),
            h=np.zeros(nv),
            J=np.zeros((6, nv)),
            drift=np.zeros(6),
            p=np.zeros(3),
            R=np.eye(3),
        )
        self._a0 = np.zeros(nv)
        self._lower = np.tril_indices(nv, -1)
        # Pinocchio 3 fills only M's upper triangle in computeAllTerms, newer versions all of it.
        q_probe = np.linspace(0.1, 0.6, nv)
        pin.computeAllTerms(model, self.data, q_probe, np.zeros(nv))
        self._mass_is_full = bool(np.array_equal(self.data.M, self.data.M.T))

    # ----------------------------------------------------------------- names and checks
    @property
    def armature(self) -> FloatArray:
        """Reflected rotor inertia added to M's diagonal, kg·m²."""
        return np.asarray(self.model.armature, dtype=float)

    @property
    def frame_names(self) -> list[str]:
        return [f.name for f in self.model.frames]

    def frame_id(self, name: str) -> int:
        """Pinocchio frame index of ``name``; raises UnknownNameError listing the valid names."""
        if not self.model.existFrame(name):
            raise UnknownNameError(
                f"unknown frame {name!r}; valid frames: {', '.join(self.frame_names)}"
            )
        return int(self.model.getFrameId(name))

    def _check(self, x: object, what: str) -> FloatArray:
        arr = np.asarray(x, dtype=float)
        if arr.shape != (self.nv,):
            raise ShapeError(f"{what} must have shape ({self.nv},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise NonFiniteError(f"{what} must be finite, got {arr}")
        return arr

    # ----------------------------------------------------------------- single quantities
    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """M(q), (nv, nv), kg·m², symmetric, including armature."""
        q = self._check(q, "q")
        m = pin.crba(self.model, self.data, q)
        return np.triu(m) + np.triu(m, 1).T

    def bias(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """h(q, v) = C(q, v) v + g(q), N·m."""
        q, v = self._check(q, "q"), self._check(v, "v")
        return np.array(pin.nonLinearEffects(self.model, self.data, q, v))

    def gravity(self, q: FloatArray) -> FloatArray:
        """g(q), N·m."""
        return np.array(pin.computeGeneralizedGravity(self.model, self.data, self._check(q, "q")))

    def frame_pose(self, q: FloatArray, frame: str | None = None) -> pin.SE3:
        """World pose of ``frame`` (default: the tip)."""
        fid = self.tip_frame_id if frame is None else self.frame_id(frame)
        q = self._check(q, "q")
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[fid])

    def tip_pose(self, q: FloatArray) -> pin.SE3:
        """World pose of the pen tip."""
        return self.frame_pose(q)

    def frame_jacobian(self, q: FloatArray, frame: str | None = None) -> FloatArray:
        """(6, nv) Jacobian of ``frame`` in LOCAL_WORLD_ALIGNED."""
        fid = self.tip_frame_id if frame is None else self.frame_id(frame)
        q = self._check(q, "q")
        return np.array(pin.computeFrameJacobian(self.model, self.data, q, fid, LWA))

    def tip_jacobian(self, q: FloatArray) -> FloatArray:
        """(6, nv) tip Jacobian in LOCAL_WORLD_ALIGNED."""
        return self.frame_jacobian(q)

    def tip_drift(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """J̇(q, v) v: classical tip acceleration at q̈ = 0, (6,), LOCAL_WORLD_ALIGNED."""
        q, v = self._check(q, "q"), self._check(v, "v")
        pin.forwardKinematics(self.model, self.data, q, v, self._a0)
        acc = pin.getFrameClassicalAcceleration(self.model, self.data, self.tip_frame_id, LWA)
        return np.array(acc.vector)

    # ----------------------------------------------------------------- per-tick fast path
    def update(self, q: FloatArray, v: FloatArray) -> DynamicsTerms:
        """Fill :attr:`terms` with M, h, J, J̇v and the tip pose for (q, v).

        One ``pin.computeAllTerms`` pass (kinematics with q̈ = 0, CRBA, RNEA bias, joint
        Jacobians) plus the tip frame. The caller guarantees q and v are finite float64 arrays
        of shape (nv,); nothing is checked here (this is the control tick's hot path).
        """
        model, data, t, fid = self.model, self.data, self.terms, self.tip_frame_id
        pin.computeAllTerms(model, data, q, v)
        pose = pin.updateFramePlacement(model, data, fid)
        t.drift[:] = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
        t.J[:] = pin.getFrameJacobian(model, data, fid, LWA)
        t.M[:] = data.M
        if not self._mass_is_full:
            t.M[self._lower] = t.M.T[self._lower]
        t.h[:] = data.nle
        t.p[:] = pose.translation
        t.R[:] = pose.rotation
        return t

    def default_surface(self) -> SurfaceFrame:
        """A horizontal drawing surface inside this arm's reachable workspace.

        Centred on :attr:`surface_origin` when the constructor gave one; else at base height,
        ``SURFACE_REACH_FRACTION`` × (Σ of the joint-to-joint distances + last joint to tip)
        ahead of the base along world x (an estimate; check it with ``start_posture``).
        """
        from kdtransfer.interface.surface import SurfaceFrame

        if self.surface_origin is not None:
            return SurfaceFrame(origin=np.array(self.surface_origin, dtype=float))
        model = self.model
        chain = sum(
            float(np.linalg.norm(model.jointPlacements[j].translation))
            for j in range(1, model.njoints)
        )
        chain += float(np.linalg.norm(model.frames[self.tip_frame_id].placement.translation))
        return SurfaceFrame(origin=np.array([SURFACE_REACH_FRACTION * chain, 0.0, 0.0]))

    # ----------------------------------------------------------------- configurations
    def random_configuration(self, rng: np.random.Generator, margin: float = 0.05) -> FloatArray:
        """Uniform random q within the position limits shrunk by ``margin`` rad."""
        lo = self.limits.position_lower + margin
        hi = self.limits.position_upper - margin
        return rng.uniform(lo, hi)

    def within_limits(self, q: FloatArray) -> bool:
        q = np.asarray(q, dtype=float)
        lim = self.limits
        return bool(np.all(q >= lim.position_lower) and np.all(q <= lim.position_upper))
