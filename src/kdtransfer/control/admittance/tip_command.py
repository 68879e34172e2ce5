"""From the wanted tip velocity to the joint command: the Cartesian bounds, mink's targets and
the joint clip, with the motion state they carry from tick to tick.

Each tick the wanted velocity v (told surface frame, m/s) is turned to world axes and bounded
(:func:`~kdtransfer.control.admittance.limits.bound_velocity`: norm, then rate against the
last tick's bounded velocity — in contact only its in-plane part, so the admittance law's
normal speed is not delayed). mink's position target is where the tip should be one period
later, p + v dt; its orientation target a rate-limited step towards the pen-perpendicular
rotation ``goal_rot`` (:func:`~kdtransfer.control.admittance.limits.rotation_step`). The IK's
q̇ is then rate-limited against the last command and clipped
(:class:`~kdtransfer.control.admittance.safe_output.JointClip`). A hold tick zeroes the
carried velocity and rotation rate and makes its own output the last command (:meth:`hold`).
"""

from __future__ import annotations

import numpy as np

from kdtransfer.control.admittance.ik import PenTipIK
from kdtransfer.control.admittance.limits import JOINT_SPEED_ACTIVE, bound_velocity, rotation_step
from kdtransfer.control.admittance.safe_output import JointClip
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame


class TipCommand:
    """The pipeline of the module docstring for ``ik`` over ``surface`` at period ``dt`` (s),
    with orientation gain ``k_rot`` (1/s), the joint ``clip`` and joint speed limits
    ``v_max`` (rad/s)."""

    def __init__(
        self,
        ik: PenTipIK,
        surface: SurfaceFrame,
        clip: JointClip,
        v_max: FloatArray,
        k_rot: float,
        dt: float,
    ) -> None:
        self.ik, self.clip, self.k_rot, self.dt = ik, clip, k_rot, dt
        self._rs = surface.rotation.copy()
        self._rt = np.ascontiguousarray(self._rs.T)
        self._normal = surface.normal.copy()
        self._v_max = np.array(v_max, dtype=float)
        self.reset()

    def reset(self) -> None:
        self.v_prev = np.zeros(3)  # m/s, world: the last bounded tip velocity
        self.qdot_prev = np.zeros(self.ik.nv)  # rad/s, the last joint command
        self.omega = 0.0  # rad/s, the last rotation rate of the orientation target
        self.goal_rot = np.eye(3)  # the pen-perpendicular rotation (world from tip)

    def hold(self, qdot: FloatArray | None) -> None:
        """A hold tick commanded ``qdot`` (None: zero): nothing carried but the command."""
        self.v_prev = np.zeros(3)
        self.qdot_prev = np.zeros(self.ik.nv) if qdot is None else qdot
        self.omega = 0.0

    def set_targets(
        self,
        v_s: FloatArray,
        contact: bool,
        pos: FloatArray,
        rot: FloatArray,
        normal: FloatArray | None = None,
    ) -> tuple[FloatArray, FloatArray, bool]:
        """Bound the wanted velocity ``v_s`` (surface frame, m/s; ``contact``: the part along
        ``normal`` — world, default the told normal — unbounded in rate) and set mink's targets
        from the tip's position ``pos`` (m) and rotation ``rot``. Returns the bounded velocity
        in world axes and in the surface frame (m/s), and whether a bound was active."""
        dt = self.dt
        v_w = self._rs @ v_s
        v_prev = self.v_prev
        if contact:
            n = self._normal if normal is None else normal
            v_prev = v_prev + n * float((v_w - v_prev) @ n)
        v_w, limited = bound_velocity(v_w, v_prev, dt)
        self.v_prev = v_w
        self.ik.set_position(pos + v_w * dt)
        target, self.omega = rotation_step(rot, self.goal_rot, self.k_rot, dt, self.omega)
        self.ik.set_orientation(target)
        return v_w, self._rt @ v_w, limited

    def joint_command(self, qdot: FloatArray, q: FloatArray) -> tuple[FloatArray, bool, bool]:
        """The IK's ``qdot`` (rad/s) rate-limited and clipped at q (rad); returns it, whether
        the clip changed it, and whether a joint is at ``JOINT_SPEED_ACTIVE`` of its limit."""
        out = self.clip(qdot, q, self.qdot_prev)  # rate limit, then the hard limits
        self.qdot_prev = out
        clipped = bool(np.any(out != qdot))
        at_limit = bool(np.any(np.abs(out) >= JOINT_SPEED_ACTIVE * self._v_max))
        return out, clipped, at_limit
