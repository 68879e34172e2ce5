"""``kinova_gen2()``: the Kinova Gen2 j2s6s200 with a pen, as a :class:`RobotModel`.

Built from the URDF in the ``example-robot-data`` wheel. The three continuous joints (1, 4, 6)
become revolute joints with the URDF's ±2π range so that ``nq == nv == 6``. Fixed links (the
fingers of the KG-2 gripper, the end-effector frame) are merged into link 6 by Pinocchio.
The pen is appended to joint 6 as a rigid body, with a tip frame ``pen_tip``.

Per-joint drive parameters (used identically by Pinocchio and the MJCF):

* ``ARMATURE`` — reflected rotor inertia, kg·m². Our estimate: a rotor inertia of ≈ 8e-7 kg·m²
  (joints 1-3) and ≈ 2e-7 kg·m² (joints 4-6) through the 160:1 harmonic drive (URDF
  ``mechanicalReduction``) gives ≈ 0.02 and ≈ 0.005 kg·m². Kinova does not publish rotor inertias.
* ``DAMPING`` — viscous joint damping in the simulator, N·m·s/rad (our estimate, unmodelled by
  the controller so that it is a genuine disturbance).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from kdtransfer.robot.description import kinova_urdf_path
from kdtransfer.robot.limits import gen2_limits
from kdtransfer.robot.model import RobotModel
from kdtransfer.robot.pen import PenTool

ARMATURE = np.array([0.02, 0.02, 0.02, 0.005, 0.005, 0.005])  # kg·m²
DAMPING = np.array([0.05, 0.05, 0.05, 0.02, 0.02, 0.02])  # N·m·s/rad
FRICTION = np.zeros(6)  # N·m, dry friction (MuJoCo frictionloss); none by default
TIP_FRAME = "pen_tip"
LINK6_JOINT = "j2s6s200_joint_6"

# A posture with the pen vertical above the drawing surface is found by IK (kdtransfer.control
# start posture); this one is a safe, within-limits, non-singular "arm folded up" posture.
HOME_Q = np.array([0.0, np.pi, np.pi, 0.0, np.pi, 0.0])
# Elbow up, wrist bent so the pen points down: the start-posture IK's seed and posture reference
# (found once with IK for the default surface; any seed in this basin converges).
DRAWING_Q = np.array([1.549, 2.47, 4.935, 0.0, 2.465, -0.022])
# Centre of the default drawing surface (the MS9717 mat's top face), world frame, m.
SURFACE_ORIGIN = (0.45, 0.0, 0.0)


def gen2_urdf_text() -> str:
    """The j2s6s200 URDF with continuous joints turned into revolute ones (nq = nv)."""
    return kinova_urdf_path().read_text().replace('type="continuous"', 'type="revolute"')


class KinovaGen2(RobotModel):
    """RobotModel of the j2s6s200 with a pen; keeps link 6's inertia without the tool for MJCF."""

    arm_inertias: list[pin.Inertia]

    def __init__(self, pen: PenTool) -> None:
        model = pin.buildModelFromXML(gen2_urdf_text())
        j6 = model.getJointId(LINK6_JOINT)
        #: inertias of links 1..6 (joint frames) without the pen, for the MJCF generator
        self.arm_inertias = [pin.Inertia(model.inertias[i]) for i in range(1, model.njoints)]
        model.appendBodyToJoint(j6, pen.inertia(), pin.SE3.Identity())
        parent = model.getFrameId("j2s6s200_link_6")
        model.addFrame(
            pin.Frame(TIP_FRAME, j6, parent, pen.tip_placement(), pin.FrameType.OP_FRAME)
        )
        model.armature = ARMATURE.copy()
        names = [model.names[i] for i in range(1, model.njoints)]
        limits = gen2_limits(
            names, model.lowerPositionLimit, model.upperPositionLimit, model.effortLimit
        )
        # Pinocchio's own limit vectors follow our safety table.
        model.effortLimit = limits.torque.copy()
        model.velocityLimit = limits.velocity.copy()
        super().__init__(model, TIP_FRAME, limits, DAMPING, FRICTION, pen=pen, name="kinova_gen2")
        self.home_q = HOME_Q.copy()
        self.ik_seed = DRAWING_Q.copy()
        self.surface_origin = SURFACE_ORIGIN
        self.tool_axis = pen.tool_axis


def kinova_gen2(pen: PenTool | None = None) -> KinovaGen2:
    """The Kinova Gen2 j2s6s200 holding a pen (default :class:`PenTool`)."""
    return KinovaGen2(PenTool() if pen is None else pen)
