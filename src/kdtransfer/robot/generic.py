"""Other arms of ``example-robot-data`` as :class:`RobotModel` (a tool tip and URDF limits).

The hybrid controller only needs a Pinocchio model with ``nq == nv``, a tip frame whose z axis
points out of the tool (into the surface when drawing, as the Gen2's ``pen_tip``) and a
:class:`JointLimits`. This module builds that for any fixed-base URDF arm, e.g. the 7-DoF
Franka Panda and the 6-DoF UR5, used by the scaling benchmark (tick time against DoF).

* Joints listed in ``locked_joints`` (the Panda's two finger joints) are removed with
  ``pin.buildReducedModel`` at the given positions; their links stay as rigid mass.
* The tool is a solid cylinder (mass m, length L, radius r; I_axis = m r²/2,
  I_perp = m (3 r² + L²)/12) along the +z axis of ``tool_parent``; its tip frame ``tool_tip``
  sits ``tool_length`` m along that axis with the parent's orientation.
* Limits come from the URDF ``<limit lower upper velocity effort>``; the torque limit is
  ``torque_margin`` × effort (default 1, the URDF value as is). URDFs carry no torque rate, so
  ρ = effort / ``TORQUE_RISE_TIME_S`` (our choice: the full torque range in 0.1 s).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from kdtransfer.exceptions import ParameterError, UnknownNameError
from kdtransfer.robot.description import robot_file, robots_share_dir
from kdtransfer.robot.limits import JointLimits, LimitEntry
from kdtransfer.robot.model import RobotModel
from kdtransfer.robot.tool import ToolBody

TOOL_TIP_FRAME = "tool_tip"
TORQUE_RISE_TIME_S = 0.1  # s: torque-rate limit ρ = URDF effort / this
DEFAULT_TOOL_MASS_KG = 0.05  # a marker in a light holder, as the Gen2's pen
DEFAULT_TOOL_RADIUS_M = 0.006


@dataclass(frozen=True)
class ArmSpec:
    """Where an example-robot-data arm's URDF is and how the tool is mounted on it.

    Attributes:
        description: folder under example-robot-data's ``robots/``.
        urdf: URDF path inside that folder.
        tool_parent: frame the tool is fixed to (its +z axis points away from the flange).
        tool_length: m from ``tool_parent``'s origin to the tool tip along its +z axis.
        locked_joints: joints removed from the model (kept rigid at ``locked_positions``).
        locked_positions: their positions, m or rad.
    """

    description: str
    urdf: str
    tool_parent: str
    tool_length: float
    locked_joints: tuple[str, ...] = ()
    locked_positions: tuple[float, ...] = ()
    surface_origin: tuple[float, float, float] | None = None
    ik_seed: tuple[float, ...] | None = None


#: The arms the scaling benchmark uses. Panda: the pen tip 7 cm beyond the hand's TCP (the
#: point between the fingertips), fingers locked closed; UR5: a 15 cm pen holder on ``tool0``.
#: Default drawing surfaces (horizontal, at base height): Panda 45 cm ahead, UR5 45 cm ahead and
#: 15 cm to the side; IK seeds: the Panda SRDF's "default" posture, the UR5 elbow up with the
#: wrist pointing down (shoulder_lift −π/2, elbow π/2, wrists −π/2).
ARMS: dict[str, ArmSpec] = {
    "panda": ArmSpec(
        "panda_description",
        "urdf/panda.urdf",
        "panda_hand_tcp",
        0.07,
        ("panda_finger_joint1", "panda_finger_joint2"),
        (0.0, 0.0),
        surface_origin=(0.45, 0.0, 0.0),
        ik_seed=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
    ),
    "ur5": ArmSpec(
        "ur_description",
        "urdf/ur5_robot.urdf",
        "tool0",
        0.15,
        surface_origin=(0.45, 0.15, 0.0),
        ik_seed=(0.0, -1.57, 1.57, -1.57, -1.57, 0.0),
    ),
}


def urdf_limits(model: pin.Model, torque_margin: float = 1.0) -> JointLimits:
    """:class:`JointLimits` from a Pinocchio model's URDF limit vectors (nq == nv joints).

    torque = ``torque_margin`` × effort (N·m), torque rate = effort / ``TORQUE_RISE_TIME_S``.
    """
    if not (0.0 < torque_margin <= 1.0):
        raise ParameterError(f"torque_margin must be in (0, 1], got {torque_margin}")
    lower = np.array(model.lowerPositionLimit, dtype=float)
    upper = np.array(model.upperPositionLimit, dtype=float)
    velocity = np.array(model.velocityLimit, dtype=float)
    effort = np.array(model.effortLimit, dtype=float)
    names = [model.names[i] for i in range(1, model.njoints)]
    for what, vec in (("velocity", velocity), ("effort", effort)):
        bad = [n for n, x in zip(names, vec, strict=True) if not (np.isfinite(x) and x > 0.0)]
        if bad:
            raise ParameterError(f"URDF <limit {what}> must be > 0 for joints {bad}")
    if not np.all(np.isfinite(lower) & np.isfinite(upper) & (lower < upper)):
        raise ParameterError("URDF position limits must be finite with lower < upper")
    torque = torque_margin * effort
    rate = effort / TORQUE_RISE_TIME_S
    rows: list[tuple[str, str, LimitEntry]] = []
    for i, name in enumerate(names):
        rows += [
            (name, "position lower", LimitEntry(float(lower[i]), "rad", "URDF <limit lower>")),
            (name, "position upper", LimitEntry(float(upper[i]), "rad", "URDF <limit upper>")),
            (name, "velocity", LimitEntry(float(velocity[i]), "rad/s", "URDF <limit velocity>")),
            (name, "torque peak", LimitEntry(float(effort[i]), "N·m", "URDF <limit effort>")),
            (
                name,
                "torque safety",
                LimitEntry(float(torque[i]), "N·m", f"{torque_margin} × URDF effort"),
            ),
            (
                name,
                "torque rate",
                LimitEntry(
                    float(rate[i]), "N·m/s", f"kdtransfer choice: effort / {TORQUE_RISE_TIME_S} s"
                ),
            ),
            (name, "URDF effort", LimitEntry(float(effort[i]), "N·m", "URDF <limit effort>")),
        ]
    return JointLimits(
        position_lower=lower,
        position_upper=upper,
        velocity=velocity,
        torque=torque,
        torque_peak=effort.copy(),
        torque_rate=rate,
        urdf_effort=effort.copy(),
        table=tuple(rows),
    )


def arm_from_urdf(
    urdf_path: str,
    tool_parent: str,
    tool_length: float,
    locked_joints: tuple[str, ...] = (),
    locked_positions: tuple[float, ...] = (),
    tool_mass: float = DEFAULT_TOOL_MASS_KG,
    torque_margin: float = 1.0,
    name: str = "arm",
    surface_origin: tuple[float, float, float] | None = None,
    ik_seed: tuple[float, ...] | None = None,
    package_dirs: tuple[str, ...] = (),
) -> RobotModel:
    """A fixed-base URDF arm with a cylindrical tool and a ``tool_tip`` frame.

    Args:
        urdf_path: path of the URDF file.
        tool_parent: frame the tool is fixed to; the tool points along its +z axis.
        tool_length: m, in (0, 0.5]: parent origin to tip.
        locked_joints, locked_positions: joints to remove and where to lock them.
        tool_mass: kg, in [0, 2] (0: a massless tip frame only).
        torque_margin: torque limit as a fraction of the URDF effort, in (0, 1].
        name: the model's name.
        surface_origin: m, world: centre of :meth:`RobotModel.default_surface` (horizontal);
            None: the estimate of :meth:`RobotModel.default_surface`.
        ik_seed: rad: a posture near the drawing posture, the start-posture IK's first seed.
        package_dirs: folders that ``package://`` mesh paths of the URDF are relative to (the
            MuJoCo model uses the URDF's collision meshes; example-robot-data's are found
            without it).
    """
    if not (0.0 < tool_length <= 0.5):
        raise ParameterError(f"tool_length must be in (0, 0.5] m, got {tool_length}")
    if not (0.0 <= tool_mass <= 2.0):
        raise ParameterError(f"tool_mass must be in [0, 2] kg, got {tool_mass}")
    if len(locked_joints) != len(locked_positions):
        raise ParameterError("locked_joints and locked_positions must have the same length")
    full = pin.buildModelFromUrdf(str(urdf_path))
    if locked_joints:
        q_ref = pin.neutral(full)
        ids = []
        for jname, value in zip(locked_joints, locked_positions, strict=True):
            if not full.existJointName(jname):
                valid = ", ".join(full.names[1:])
                raise UnknownNameError(f"unknown joint {jname!r}; valid joints: {valid}")
            jid = full.getJointId(jname)
            ids.append(jid)
            q_ref[full.joints[jid].idx_q] = value
        model = pin.buildReducedModel(full, ids, q_ref)
    else:
        model = full
    if model.nq != model.nv:
        raise ParameterError(
            f"{name}: only revolute/prismatic joints are supported (nq {model.nq} != nv "
            f"{model.nv}); lock or convert continuous joints"
        )
    if not model.existFrame(tool_parent):
        raise UnknownNameError(
            f"unknown frame {tool_parent!r}; valid frames: "
            f"{', '.join(f.name for f in model.frames)}"
        )
    parent_id = model.getFrameId(tool_parent)
    parent = model.frames[parent_id]
    joint = parent.parentJoint
    mount = pin.SE3(parent.placement)  # tool parent frame in its joint's frame (a copy)
    arm_inertias = [pin.Inertia(model.inertias[i]) for i in range(1, model.njoints)]
    cyl = pin.Inertia.FromCylinder(tool_mass, DEFAULT_TOOL_RADIUS_M, tool_length)
    half = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5 * tool_length]))
    if tool_mass > 0.0:
        model.appendBodyToJoint(joint, cyl, mount * half)
    tip = pin.SE3(np.eye(3), np.array([0.0, 0.0, tool_length]))
    model.addFrame(pin.Frame(TOOL_TIP_FRAME, joint, parent_id, mount * tip, pin.FrameType.OP_FRAME))
    limits = urdf_limits(model, torque_margin)
    model.effortLimit = limits.torque.copy()
    robot = RobotModel(
        model,
        TOOL_TIP_FRAME,
        limits,
        damping=np.array(model.damping, dtype=float),
        friction=np.array(model.friction, dtype=float),
        pen=None,
        name=name,
    )
    robot.arm_inertias = arm_inertias
    robot.tool = ToolBody(
        joint=int(joint),
        mount=pin.SE3(mount),
        inertia=half.act(cyl),
        length=float(tool_length),
        radius=DEFAULT_TOOL_RADIUS_M,
    )
    robot.urdf_path = Path(urdf_path)
    robot.package_dirs = tuple(str(p) for p in package_dirs)
    if surface_origin is not None:
        robot.surface_origin = tuple(float(x) for x in surface_origin)
    if ik_seed is not None:
        seed = np.asarray(ik_seed, dtype=float)
        if seed.shape != (model.nv,):
            raise ParameterError(f"ik_seed must have {model.nv} angles, got shape {seed.shape}")
        robot.ik_seed = seed
    return robot


def example_arm(name: str, tool_mass: float = DEFAULT_TOOL_MASS_KG) -> RobotModel:
    """One of :data:`ARMS` (``"panda"``, ``"ur5"``) from the example-robot-data wheel."""
    if name not in ARMS:
        raise UnknownNameError(f"unknown arm {name!r}; valid: {', '.join(sorted(ARMS))}")
    spec = ARMS[name]
    return arm_from_urdf(
        str(robot_file(spec.description, spec.urdf)),
        spec.tool_parent,
        spec.tool_length,
        spec.locked_joints,
        spec.locked_positions,
        tool_mass=tool_mass,
        name=name,
        surface_origin=spec.surface_origin,
        ik_seed=spec.ik_seed,
        package_dirs=(str(robots_share_dir()),),
    )


def panda(tool_mass: float = DEFAULT_TOOL_MASS_KG) -> RobotModel:
    """Franka Panda, 7 DoF (fingers locked), pen tip 7 cm beyond the hand's TCP."""
    return example_arm("panda", tool_mass)


def ur5(tool_mass: float = DEFAULT_TOOL_MASS_KG) -> RobotModel:
    """Universal Robots UR5, 6 DoF, pen tip 15 cm from ``tool0``."""
    return example_arm("ur5", tool_mass)
