"""The admittance controller's differential IK: one persistent mink problem on the pen tip.

Objects created once: a :class:`mink.Configuration` of the arm's MJCF
(``kdtransfer.robot.mjcf.robot_xml``); two :class:`mink.FrameTask` on the ``pen_tip`` site, one
for its position (gain 1) and one for its orientation (gain α_R < 1: mink's task gain acts as a
first-order filter, so the pen is turned back to perpendicular at the rate α_R/dt); a
:class:`mink.PostureTask`; and the limits from the Gen2 limits table — a
:class:`mink.ConfigurationLimit` on the URDF position range shrunk by ``POSITION_MARGIN_RAD``
and a :class:`mink.VelocityLimit` on ``VELOCITY_LIMIT_FRACTION`` × ``robot.limits.velocity``
(headroom for the velocity servo's overshoot; the controller's final clip is at the full
limit). Per tick only ``Configuration.update(q)``, the two tasks' ``set_target`` and
``mink.solve_ik`` run (the orientation target is the controller's rate-limited step towards the
pen-perpendicular rotation, so the orientation task's gain is 1). The QP is

    min_Δq  c_p² ‖J_p Δq + e_p‖² + c_R² ‖J_R Δq + α_R e_R‖² + c_q² ‖Δq + (q − q_post)‖² + λ ‖Δq‖²
    s.t.    q⁻ ≤ q + Δq ≤ q⁺ (at most 95 % of the way per tick),   |Δq| ≤ 0.9 v̄ dt

with e_p, e_R the body-frame position and rotation errors to the targets, q̇ = Δq / dt. The
position target is *where the tip should be after one period*, so the controller's own gains
are in the target, not in mink.
"""

from __future__ import annotations

from typing import Any

import mink
import mujoco
import numpy as np
import qpsolvers

from kdtransfer.control.admittance.law import AdmittanceGains
from kdtransfer.control.shared.limit_margins import POSITION_MARGIN_RAD
from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.robot.kinova import KinovaGen2
from kdtransfer.robot.model import RobotModel

TIP_SITE = "pen_tip"
CONFIGURATION_LIMIT_GAIN = 0.95  # fraction of the distance to a joint limit allowed per tick
VELOCITY_LIMIT_FRACTION = 0.9  # of the joint speed limit, inside the QP
MODEL_AGREEMENT_TOL_M = 1e-9  # MJCF tip vs Pinocchio tip at a probe posture


def _mjcf_model(robot: RobotModel) -> mujoco.MjModel:
    from kdtransfer.robot.mjcf import robot_xml

    if not isinstance(robot, KinovaGen2):
        raise ParameterError(
            "the admittance controller's IK needs the Gen2 MJCF: pass kd.robot.kinova_gen2()"
        )
    return mujoco.MjModel.from_xml_string(robot_xml(robot))


class PenTipIK:
    """Persistent mink differential-IK problem for the pen tip (see the module docstring).

    Args:
        robot: the Kinova Gen2 model (its pen sets the MJCF's tip site).
        gains: costs and damping (``position_cost``, ``orientation_cost``, ``posture_cost``,
            ``lm_damping``).
        solver: qpsolvers backend name (must be installed).
        solver_options: keyword arguments passed to the backend through qpsolvers.
        orientation_gain: α_R in (0, 1], mink gain of the orientation task.
    """

    def __init__(
        self,
        robot: RobotModel,
        gains: AdmittanceGains,
        solver: str = "daqp",
        solver_options: dict[str, Any] | None = None,
        orientation_gain: float = 1.0,
    ) -> None:
        if solver not in qpsolvers.available_solvers:
            raise ParameterError(
                f"solver must be one of the installed qpsolvers backends "
                f"{sorted(qpsolvers.available_solvers)}, got {solver!r}"
            )
        if solver_options is not None and not isinstance(solver_options, dict):
            raise ParameterError("solver_options must be a dict of backend keyword arguments")
        model = _mjcf_model(robot)
        names = [model.joint(i).name for i in range(model.njnt)]
        if names != robot.joint_names:
            raise ParameterError(f"MJCF joints {names} differ from the robot's {robot.joint_names}")
        self.model = model
        self.nv = int(model.nv)
        self.solver = solver
        self.solver_options = dict(solver_options or {})
        self.damping = float(gains.lm_damping)
        self.configuration = mink.Configuration(model)
        self.tip = mink.FrameTask(
            TIP_SITE, "site", position_cost=gains.position_cost, orientation_cost=0.0, gain=1.0
        )
        self.pen_axis = mink.FrameTask(
            TIP_SITE,
            "site",
            position_cost=0.0,
            orientation_cost=gains.orientation_cost,
            gain=orientation_gain,
        )
        self.posture = mink.PostureTask(model, cost=gains.posture_cost)
        self.tasks: list[mink.Task] = [self.tip, self.pen_axis, self.posture]
        self.limits: list[mink.Limit] = [
            mink.ConfigurationLimit(
                model,
                gain=CONFIGURATION_LIMIT_GAIN,
                min_distance_from_limits=POSITION_MARGIN_RAD,
            ),
            mink.VelocityLimit(
                model,
                {
                    n: VELOCITY_LIMIT_FRACTION * float(v)
                    for n, v in zip(names, robot.limits.velocity, strict=True)
                },
            ),
        ]
        sid = model.site(TIP_SITE).id
        self._xpos = self.configuration.data.site_xpos[sid]
        self._xmat = self.configuration.data.site_xmat[sid]
        self._jac = np.zeros((6, self.nv))
        self._sid = sid
        self._check_against(robot)

    def _check_against(self, robot: RobotModel) -> None:
        q = 0.5 * (robot.limits.position_lower + robot.limits.position_upper) + 0.3
        self.update(q)
        pose = robot.tip_pose(q)
        err = max(
            float(np.abs(self._xpos - pose.translation).max()),
            float(np.abs(self._xmat.reshape(3, 3) - pose.rotation).max()),
        )
        if err > MODEL_AGREEMENT_TOL_M:
            raise ParameterError(f"MJCF pen tip and Pinocchio tip disagree by {err:.2e}")

    def set_posture(self, q: FloatArray) -> None:
        """Reference of the posture task, rad."""
        self.posture.set_target(np.asarray(q, dtype=float))

    def update(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Forward kinematics at q; returns views of the tip position (3,) m and rotation (9,)
        (row-major world-from-tip), valid until the next update."""
        self.configuration.update(q)
        return self._xpos, self._xmat

    def set_orientation(self, rotation: FloatArray) -> None:
        """Orientation target: world-from-tip rotation (3, 3) (its quaternion by MuJoCo's
        ``mju_mat2Quat``, the translation unused by the orientation-only task)."""
        pose = np.zeros(7)
        mujoco.mju_mat2Quat(pose[:4], np.ascontiguousarray(rotation, dtype=float).reshape(9))
        self.pen_axis.set_target(mink.SE3(wxyz_xyz=pose))

    def set_position(self, position: FloatArray) -> None:
        """Position target (3,), m, world; its rotation is the tip's current one, so the
        position error is a pure translation (call after :meth:`update`)."""
        pose = self.configuration.get_transform_frame_to_world(TIP_SITE, "site").wxyz_xyz
        pose[4:] = position
        self.tip.set_target(mink.SE3(wxyz_xyz=pose))

    def solve(self, dt: float) -> FloatArray:
        """Joint velocity q̇ = Δq/dt of this tick's QP, rad/s (raises mink's NoSolutionFound)."""
        return mink.solve_ik(
            self.configuration,
            self.tasks,
            dt,
            self.solver,
            damping=self.damping,
            safety_break=False,
            limits=self.limits,
            **self.solver_options,
        )

    def jacobian(self) -> FloatArray:
        """Tip Jacobian at the last update, (6, nv), rows (v, ω) in world axes."""
        mujoco.mj_jacSite(
            self.model, self.configuration.data, self._jac[:3], self._jac[3:], self._sid
        )
        return self._jac
