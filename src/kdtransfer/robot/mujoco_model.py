"""The MuJoCo model (MJCF) of any :class:`RobotModel`, generated from its Pinocchio model.

The Kinova Gen2 keeps its own generator (:func:`kdtransfer.robot.mjcf.robot_xml`, whose output
is committed under ``models/kinova_gen2``). Every other arm is built here from the Pinocchio
model the controller uses, so that both simulate the same rigid-body system:

* **kinematic tree**: one body per joint, nested as ``model.parents``, at
  ``model.jointPlacements[j]`` (position and quaternion printed with full float precision);
  the joint is a MuJoCo ``hinge`` (revolute) or ``slide`` (prismatic) along the joint's axis
  (``JointModelRX/RY/RZ``, ``PX/PY/PZ`` or the ``axis`` of an unaligned joint);
* **inertia**: ``<inertial>`` with the link's mass, centre of mass and full 3 × 3 inertia in the
  joint frame (``RobotModel.arm_inertias`` when the constructor kept the links without the
  tool, else ``model.inertias[j]``); geoms carry no mass;
* **drive**: ``armature`` (reflected rotor inertia, = Pinocchio's ``model.armature``, so M(q)
  agrees), ``damping`` and ``frictionloss`` from the RobotModel (viscous and dry joint friction
  act only in MuJoCo: the controller does not model them), ``range`` = the position limits,
  one torque ``motor`` per joint limited to the safety torque;
* **tool**: a body ``pen`` welded to its link at the mount (``RobotModel.tool``), holding the
  tool's inertia, a ``pen_mount`` site (wrist force/torque sensors ``wrist_force`` /
  ``wrist_torque``), a 2 mm contact sphere ``pen_tip`` just inside the tip and a ``pen_tip``
  site at the tip frame with its orientation. Without ``RobotModel.tool`` the pen body sits
  ``DEFAULT_PEN_LENGTH`` behind the tip frame along its z axis and has no mass;
* **collision shapes**: the URDF's ``<collision>`` geometry (``pin.buildGeomFromUrdf``) when
  the RobotModel knows its URDF: meshes in a format MuJoCo reads (STL, OBJ, MSH) as mesh geoms
  (MuJoCo collides with their convex hull), boxes, cylinders, spheres and capsules as the same
  primitive; for a link with none of those (no URDF, or only meshes MuJoCo cannot read) a
  capsule from its joint to its first child joint. As for the Gen2, links collide with the table
  and the drawing surface, not with each other (``contype=2, conaffinity=0``); the base and the
  first link (turning about its joint fixed to the base) do not collide.

Simulation options are the Gen2's (``robot/mjcf.py``: 1 ms, implicitfast, elliptic cones, CG).
Models are written once per content (SHA-256 of the text) to the cache folder
``$KDTRANSFER_CACHE_DIR/mjcf`` (else ``$XDG_CACHE_HOME/kdtransfer/mjcf``, else
``~/.cache/kdtransfer/mjcf``), never into the package; when that folder cannot be written, the
model is compiled from memory with a logged warning.
"""

from __future__ import annotations

import hashlib
import logging
import os
import weakref
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from kdtransfer.exceptions import ParameterError
from kdtransfer.io.atomic import atomic_file
from kdtransfer.robot import mjcf
from kdtransfer.robot.kinova import KinovaGen2
from kdtransfer.robot.model import RobotModel

log = logging.getLogger(__name__)
MESH_FORMATS = (".stl", ".obj", ".msh")  # mesh files MuJoCo reads
DEFAULT_PEN_LENGTH = 0.1  # m, drawn pen of a RobotModel without a ToolBody
FALLBACK_RADIUS = 0.035  # m, capsule radius of a link without usable collision geometry
FIRST_COLLIDING_DEPTH = 2  # links this many joints from the base or more collide
#: Most contacts MuJoCo reports for one geom against the surface box (box-box: 8).
CONTACTS_PER_GEOM = 8
_AXES = {"X": "1 0 0", "Y": "0 1 0", "Z": "0 0 1"}

# per RobotModel object: (MJCF text, number of the arm's colliding geoms)
_text_cache: weakref.WeakKeyDictionary[RobotModel, tuple[str, int]] = weakref.WeakKeyDictionary()
_model_cache: weakref.WeakKeyDictionary[RobotModel, mujoco.MjModel] = weakref.WeakKeyDictionary()


def cache_folder() -> Path:
    """Folder of the generated MJCF files (see the module docstring)."""
    env = os.environ.get("KDTRANSFER_CACHE_DIR")
    if env:
        return Path(env) / "mjcf"
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "kdtransfer" / "mjcf"


def _joint_xml(model: pin.Model, j: int, robot: RobotModel) -> str:
    jm = model.joints[j]
    short = jm.shortname()
    name = model.names[j]
    if short.startswith("JointModelR") and short[-1] in _AXES and len(short) == 12:
        kind, axis = "hinge", _AXES[short[-1]]
    elif short.startswith("JointModelP") and short[-1] in _AXES and len(short) == 12:
        kind, axis = "slide", _AXES[short[-1]]
    elif short == "JointModelRevoluteUnaligned":
        kind, axis = "hinge", mjcf._vec(jm.extract().axis)
    elif short == "JointModelPrismaticUnaligned":
        kind, axis = "slide", mjcf._vec(jm.extract().axis)
    else:
        raise ParameterError(
            f"{robot.name}: joint {name!r} is a {short}; the MuJoCo model supports revolute "
            "and prismatic joints only (lock or convert the others)"
        )
    k = jm.idx_v
    lim = robot.limits
    return (
        f'<joint name="{name}" type="{kind}" axis="{axis}" '
        f'range="{mjcf._f(lim.position_lower[k])} {mjcf._f(lim.position_upper[k])}" '
        f'armature="{mjcf._f(model.armature[k])}" damping="{mjcf._f(robot.damping[k])}" '
        f'frictionloss="{mjcf._f(robot.friction[k])}"/>'
    )


def _body_name(model: pin.Model, j: int) -> str:
    for f in model.frames:
        if f.parentJoint == j and f.type == pin.FrameType.BODY:
            return str(f.name)
    return f"{model.names[j]}_link"


def _collision_objects(robot: RobotModel) -> list[pin.GeometryObject]:
    if robot.urdf_path is None:
        return []
    geom = pin.buildGeomFromUrdf(
        robot.model,
        str(robot.urdf_path),
        pin.GeometryType.COLLISION,
        package_dirs=list(robot.package_dirs),
    )
    return list(geom.geometryObjects)


def _geom_xml(obj: pin.GeometryObject, gname: str, meshes: list[str], flags: str) -> str | None:
    """MJCF of one collision object (None when MuJoCo cannot read its mesh)."""
    pose = (
        f'pos="{mjcf._vec(obj.placement.translation)}" quat="{mjcf._quat(obj.placement.rotation)}"'
    )
    g = obj.geometry
    kind = type(g).__name__
    if kind == "Box":
        size = mjcf._vec(np.asarray(g.halfSide))
        return f'<geom name="{gname}" type="box" size="{size}" {pose}{flags}/>'
    if kind in ("Cylinder", "Capsule"):
        typ = kind.lower()
        return (
            f'<geom name="{gname}" type="{typ}" size="{mjcf._f(g.radius)} '
            f'{mjcf._f(g.halfLength)}" {pose}{flags}/>'
        )
    if kind == "Sphere":
        return f'<geom name="{gname}" type="sphere" size="{mjcf._f(g.radius)}" {pose}{flags}/>'
    path = Path(str(getattr(obj, "meshPath", "")))
    if path.suffix.lower() in MESH_FORMATS and path.is_file():
        scale = mjcf._vec(np.asarray(obj.meshScale))
        meshes.append(f'    <mesh name="{gname}_mesh" file="{path}" scale="{scale}"/>')
        return f'<geom name="{gname}" type="mesh" mesh="{gname}_mesh" {pose}{flags}/>'
    return None


_MOUNT_FROM_TIP = {  # a rotation whose z column is the tip axis along the tool
    "z": np.eye(3),
    "x": np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]),
    "y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
}


def _pen_xml(robot: RobotModel, ind: str) -> tuple[pin.SE3, list[str]]:
    """The pen body (its placement in the joint frame) and its lines."""
    model = robot.model
    tool = robot.tool
    tip = model.frames[robot.tip_frame_id].placement
    if tool is not None:
        mount, length, radius, inertia = tool.mount, tool.length, tool.radius, tool.inertia
        tip_in_mount = mount.actInv(tip)
    else:
        length, radius, inertia = DEFAULT_PEN_LENGTH, 0.006, None
        along = _MOUNT_FROM_TIP[robot.tool_axis]  # the mount's z runs along the tool axis
        mount = tip * pin.SE3(along, -length * along[:, 2])
        tip_in_mount = pin.SE3(along.T.copy(), np.array([0.0, 0.0, length]))
    pen_axis = tip_in_mount.rotation[:, "xyz".index(robot.tool_axis)]  # mount coordinates
    sphere = tip_in_mount.translation - mjcf.PEN_TIP_RADIUS * pen_axis
    ind2 = ind + "  "
    lines = [
        f'{ind}<body name="pen" pos="{mjcf._vec(mount.translation)}" '
        f'quat="{mjcf._quat(mount.rotation)}">'
    ]
    if inertia is not None and inertia.mass > 0.0:
        lines.append(ind2 + mjcf._inertial(inertia))
    lines += [
        f'{ind2}<site name="pen_mount" pos="0 0 0" size="0.005"/>',
        f'{ind2}<geom name="pen_body" type="cylinder" size="{mjcf._f(radius)}" '
        f'fromto="0 0 0 0 0 {mjcf._f(length - 0.01)}" rgba="0.9 0.9 0.2 1" '
        'contype="0" conaffinity="0" mass="0"/>',
        f'{ind2}<geom name="pen_tip" type="sphere" size="{mjcf._f(mjcf.PEN_TIP_RADIUS)}" '
        f'pos="{mjcf._vec(sphere)}" rgba="0.1 0.1 0.6 1" mass="0" '
        f'friction="{mjcf._f(mjcf.PEN_FRICTION)} 0.005 0.0001"/>',
        f'{ind2}<site name="pen_tip" pos="{mjcf._vec(tip_in_mount.translation)}" '
        f'quat="{mjcf._quat(tip_in_mount.rotation)}" size="0.002"/>',
        f"{ind}</body>",
    ]
    return mount, lines


def generic_robot_xml(robot: RobotModel) -> str:
    """MJCF of a fixed-base arm from its Pinocchio model (see the module docstring)."""
    return _generic(robot)[0]


def _generic(robot: RobotModel) -> tuple[str, int]:
    """(MJCF text, number of colliding geoms of the arm) of :func:`generic_robot_xml`."""
    model = robot.model
    if model.nq != model.nv:
        raise ParameterError(f"{robot.name}: the MuJoCo model needs nq == nv, got {model.nq}")
    inertias = robot.arm_inertias
    if inertias is None or len(inertias) != model.njoints - 1:
        inertias = [pin.Inertia(model.inertias[j]) for j in range(1, model.njoints)]
    tool_joint = (
        robot.tool.joint
        if robot.tool is not None
        else robot.model.frames[robot.tip_frame_id].parentJoint
    )
    objects = _collision_objects(robot)
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(1, model.njoints):
        children[int(model.parents[j])].append(j)
    meshes: list[str] = []
    colliding = [0]

    def geoms(j: int, depth: int, ind: str) -> list[str]:
        flags = "" if depth >= FIRST_COLLIDING_DEPTH else ' contype="0" conaffinity="0"'
        out = []
        for k, obj in enumerate(o for o in objects if o.parentJoint == j):
            line = _geom_xml(obj, f"{_body_name(model, j)}_geom{k}", meshes, flags)
            if line is not None:
                out.append(ind + line)
        if not out and j > 0:
            kids = children[j]
            end = (
                model.jointPlacements[kids[0]].translation
                if kids
                else model.frames[robot.tip_frame_id].placement.translation
                if j == tool_joint
                else np.zeros(3)
            )
            if np.linalg.norm(end) > 1e-6:
                out.append(
                    f'{ind}<geom name="{_body_name(model, j)}_geom" type="capsule" '
                    f'size="{mjcf._f(FALLBACK_RADIUS)}" fromto="0 0 0 {mjcf._vec(end)}"{flags}/>'
                )
        if flags == "":
            colliding[0] += len(out)
        return out

    def body(j: int, depth: int, ind: str) -> list[str]:
        place = model.jointPlacements[j]
        lines = [
            f'{ind}<body name="{_body_name(model, j)}" pos="{mjcf._vec(place.translation)}" '
            f'quat="{mjcf._quat(place.rotation)}">'
        ]
        ind2 = ind + "  "
        lines.append(ind2 + mjcf._inertial(inertias[j - 1]))
        lines.append(ind2 + _joint_xml(model, j, robot))
        lines += geoms(j, depth, ind2)
        if j == tool_joint:
            lines += _pen_xml(robot, ind2)[1]
        for c in children[j]:
            lines += body(c, depth + 1, ind2)
        lines.append(f"{ind}</body>")
        return lines

    tree = ['    <body name="base" pos="0 0 0">']
    tree += geoms(0, 0, "      ")
    for c in children[0]:
        tree += body(c, 1, "      ")
    tree.append("    </body>")
    head = [
        f'<mujoco model="{robot.name}">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{mjcf.TIMESTEP_S}" integrator="implicitfast" cone="{mjcf.CONE}" '
        f'solver="{mjcf.SOLVER}" gravity="0 0 -9.81">',
        '    <flag island="disable"/>',
        "  </option>",
        "  <default>",
        f'    <geom contype="2" conaffinity="0" rgba="{mjcf.CARBON}" condim="3" mass="0"/>',
        "  </default>",
    ]
    if meshes:
        head += ["  <asset>", *meshes, "  </asset>"]
    lines = [*head, "  <worldbody>", *tree, "  </worldbody>", "  <actuator>"]
    for j in range(1, model.njoints):
        name = model.names[j]
        t = robot.limits.torque[model.joints[j].idx_v]
        lines.append(
            f'    <motor name="{name}_motor" joint="{name}" '
            f'ctrlrange="{mjcf._f(-t)} {mjcf._f(t)}" gear="1"/>'
        )
    lines += [
        "  </actuator>",
        "  <sensor>",
        '    <force name="wrist_force" site="pen_mount"/>',
        '    <torque name="wrist_torque" site="pen_mount"/>',
        "  </sensor>",
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n", colliding[0]


def robot_xml_of(robot: RobotModel) -> str:
    """The MJCF text of ``robot``: the Gen2's own generator for a :class:`KinovaGen2`, else
    :func:`generic_robot_xml` (kept per RobotModel object)."""
    if not isinstance(robot, RobotModel):
        raise ParameterError(f"robot must be a kdtransfer RobotModel, got {type(robot).__name__}")
    return _entry(robot)[0]


def _entry(robot: RobotModel) -> tuple[str, int]:
    entry = _text_cache.get(robot)
    if entry is None:
        if isinstance(robot, KinovaGen2):
            entry = (mjcf.robot_xml(robot), len(mjcf.LINK_RADII) - 1)
        else:
            entry = _generic(robot)
        _text_cache[robot] = entry
    return entry


def colliding_geoms(robot: RobotModel) -> int:
    """Number of the arm's geoms that can touch the table or the drawing surface."""
    if not isinstance(robot, RobotModel):
        raise ParameterError(f"robot must be a kdtransfer RobotModel, got {type(robot).__name__}")
    return _entry(robot)[1]


def surface_contact_slots(robot: RobotModel) -> int:
    """Slots of the scene's ``surface_contacts`` sensor: the pen tip's one contact and
    ``CONTACTS_PER_GEOM`` for each colliding geom of the arm (the Gen2: ``mjcf``'s own count)."""
    if isinstance(robot, KinovaGen2):
        return mjcf.SURFACE_CONTACT_SLOTS
    return 1 + CONTACTS_PER_GEOM * colliding_geoms(robot)


def robot_file(robot: RobotModel) -> Path:
    """The cached MJCF file of ``robot`` (written on first use; see the module docstring)."""
    text = robot_xml_of(robot)
    key = hashlib.sha256(text.encode()).hexdigest()[:16]
    safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in robot.name)
    path = cache_folder() / f"{safe}-{key}.xml"
    if not path.is_file():
        with atomic_file(path, overwrite=True) as tmp:
            tmp.write_text(text)
    return path


def mujoco_model(robot: RobotModel) -> mujoco.MjModel:
    """The compiled MuJoCo model of the arm alone (kept per RobotModel object)."""
    m = _model_cache.get(robot)
    if m is None:
        try:
            m = mujoco.MjModel.from_xml_path(str(robot_file(robot)))
        except OSError as exc:  # cache folder not writable: compile from the text
            log.warning("cannot write the MJCF cache (%s); compiling from memory", exc)
            m = mujoco.MjModel.from_xml_string(robot_xml_of(robot))
        _model_cache[robot] = m
    return m
