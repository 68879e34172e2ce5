"""Generate the MuJoCo model of the Gen2 from the Pinocchio model, so both agree exactly.

Kinematics (joint placements) and inertias are read off the :class:`KinovaGen2` Pinocchio model
built from the URDF, and printed with full float precision. Fixed URDF links merged by Pinocchio
(fingers, end-effector frame) are part of link 6's inertia; the pen is its own body (welded to
link 6) so that a scenario can change its mass. Armature and damping come from
:mod:`kdtransfer.robot.kinova`. Collision geometry: capsules between joint origins; the arm does
not collide with itself (``contype=2, conaffinity=0``) and collides with the table and the
surface (``contype=1, conaffinity=2``). Geoms that can never touch anything take no part in
collision detection (``contype=conaffinity=0``): link 1 (it turns about the vertical through
the base and its capsule spans z = 0.11-0.32 m whatever the joint angle) and the floor (0.75 m
under the table top, 1.03 m below the shoulder joint, while the links reach at most 0.98 m from
it: the five link lengths plus the last capsule's radius; the pen is excluded from the world's
geoms by the scene builder). Links 2-6 keep colliding with the table and the surface.

Solver settings (``<option>``), chosen for speed without changing the physics: the CG solver
(``SOLVER``) and islands off (the arm is one kinematic tree, so there is one island or none
and discovering it is pure overhead); everything else MuJoCo's defaults (dense Jacobian at
nv = 6, warm start, tolerance 1e-8). CG minimises the same cost as the default Newton solver
(MuJoCo's reduced primal problem) without factorising its Hessian: with the pen's 3 contact
rows it takes 2-3 iterations where Newton takes 1, and is cheaper per step. Over the ten
scenarios of ``benchmarks/scenario_table.py`` the pen's contact force differs from Newton's by
at most 1.6e-4 N, the joint angles by 4.3e-6 rad and no metric by more than 1.7e-5
(``python -m benchmarks.scenario_table --compare-solver Newton``).

Sensors of the scene (read by :mod:`kdtransfer.sim` instead of looping over contacts in
Python): ``pen_contact``, the net force of the surface on the pen tip in the world frame
(MuJoCo's contact sensor with ``reduce="netforce"``), and ``surface_contacts``, every contact
on the surface with its normal force and position (for the simulated mat).

Re-generate the committed files with ``python -m kdtransfer.robot.mjcf models/kinova_gen2``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from kdtransfer.robot.kinova import KinovaGen2, kinova_gen2

ROBOT_FILE = "kinova_gen2.xml"
SCENE_FILE = "scene_drawing.xml"
TIMESTEP_S = 0.001  # physics step; the controller runs every step (1 kHz) or every 10 (100 Hz)
LINK_RADII = (0.045, 0.04, 0.035, 0.032, 0.032, 0.035)  # m, capsule radii, from the arm's look
CARBON = "0.13 0.13 0.14 1"
RING = "0.72 0.72 0.76 1"

# Drawing scene (all in the world frame = robot base frame, metres).
SURFACE_CENTRE = (0.45, 0.0, 0.0)  # centre of the MS9717 mat's top face
SURFACE_HALF_SIZE = (0.15, 0.10)  # paper/board under the pen
SURFACE_THICKNESS = 0.003  # mat thickness (the table top lies this far below the surface)
# The surface's collision box extends this far below its top face (into the table, which it may
# overlap: static geoms do not collide). A thick box keeps the contact normal pointing up when a
# scenario moves the surface up into the pen: a 3 mm box was crossed past its mid-plane by a
# +1 cm step and MuJoCo pushed the pen out through the bottom face.
SURFACE_BOX_DEPTH = 0.03
PEN_FRICTION = 0.3  # pen on paper (sliding); MuJoCo uses the max of the two geoms' values
PEN_TIP_RADIUS = 0.002  # m, contact sphere at the pen tip
# Pen/surface contact softness, set on the surface geom, which has priority (so it sets the
# pair's friction, solref and solimp: ``scene_xml(friction=...)`` is what MuJoCo uses).
# A felt marker on paper over a pressure mat is compliant: solimp (0, 0.95, 2 mm) lets the
# impedance grow from zero with penetration (≈ 1.3 mm at 8 N, measured), and solref
# (0.02 s, ζ = 1) damps it.
# With MuJoCo's default solimp (0.9, 0.95, 1 mm) the sliding pen "creeps out" of the surface
# under friction and loses contact every few ms at 2 N, whatever the controller does.
PEN_TIP_SOLREF = "0.02 1"
PEN_TIP_SOLIMP = "0.0 0.95 0.002"
# Elliptic friction cones: isotropic Coulomb friction (pyramidal cones bias the sliding
# direction and cost ≈ 3 mm of path error on a 12 cm line, measured).
CONE = "elliptic"
SOLVER = "CG"  # MuJoCo's conjugate-gradient solver: same problem as Newton, cheaper here
PEN_CONTACT_SENSOR = "pen_contact"  # net force of the surface on the pen tip, world frame, N
# Every contact on the surface (the simulated mat reads them): found, force, position per slot.
# Slots for the most contacts the surface can have at once: the pen tip's sphere (1) and at most
# 4 from MuJoCo's capsule-box collider for each of the 5 colliding link capsules (links 2-6).
SURFACE_CONTACT_SENSOR = "surface_contacts"
SURFACE_CONTACT_SLOTS = 1 + 4 * (len(LINK_RADII) - 1)


def _f(x: float) -> str:
    return repr(float(x))


def _vec(v) -> str:
    return " ".join(_f(x) for x in np.asarray(v, dtype=float).ravel())


def _quat(rot: np.ndarray) -> str:
    q = pin.Quaternion(np.asarray(rot, dtype=float))
    q.normalize()
    return _vec([q.w, q.x, q.y, q.z])


def _inertial(inertia: pin.Inertia) -> str:
    i = inertia.inertia
    full = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
    return (
        f'<inertial pos="{_vec(inertia.lever)}" mass="{_f(inertia.mass)}" '
        f'fullinertia="{_vec(full)}"/>'
    )


def robot_xml(robot: KinovaGen2 | None = None) -> str:
    """MJCF of the arm with its pen, torque motors limited to the safety torques."""
    robot = kinova_gen2() if robot is None else robot
    model, lim, pen = robot.model, robot.limits, robot.pen
    assert pen is not None
    lines = [
        '<mujoco model="kinova_gen2_j2s6s200">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option timestep="{TIMESTEP_S}" integrator="implicitfast" cone="{CONE}" '
        f'solver="{SOLVER}" gravity="0 0 -9.81">',
        '    <flag island="disable"/>',
        "  </option>",
        "  <default>",
        f'    <geom contype="2" conaffinity="0" rgba="{CARBON}" condim="3"/>',
        "  </default>",
        "  <worldbody>",
        '    <body name="base" pos="0 0 0">',
        f'      <geom name="base_geom" type="cylinder" size="0.045 0.075" pos="0 0 0.075" '
        f'rgba="{CARBON}" contype="0"/>',
    ]
    indent = "      "
    for j in range(1, model.njoints):
        place = model.jointPlacements[j]
        name = model.names[j]
        link = name.replace("joint", "link")
        lines.append(
            f'{indent}<body name="{link}" pos="{_vec(place.translation)}" '
            f'quat="{_quat(place.rotation)}">'
        )
        ind = indent + "  "
        lines.append(ind + _inertial(robot.arm_inertias[j - 1]))
        lines.append(
            f'{ind}<joint name="{name}" type="hinge" axis="0 0 1" '
            f'range="{_f(lim.position_lower[j - 1])} {_f(lim.position_upper[j - 1])}" '
            f'armature="{_f(model.armature[j - 1])}" damping="{_f(robot.damping[j - 1])}" '
            f'frictionloss="{_f(robot.friction[j - 1])}"/>'
        )
        r = LINK_RADII[j - 1]
        lines.append(
            f'{ind}<geom name="{link}_ring" type="cylinder" size="{_f(r * 1.05)} 0.012" '
            f'rgba="{RING}" contype="0"/>'
        )
        if j + 1 < model.njoints:
            end = model.jointPlacements[j + 1].translation
        else:
            end = np.array([0.0, 0.0, -0.12])  # the hand, up to the fingers
        if np.linalg.norm(end) > 1e-6:
            # link 1 cannot touch anything (see the module docstring): visual only
            never = ' contype="0" conaffinity="0"' if j == 1 else ""
            lines.append(
                f'{ind}<geom name="{link}_geom" type="capsule" size="{_f(r)}" '
                f'fromto="0 0 0 {_vec(end)}"{never}/>'
            )
        if j + 1 == model.njoints:
            lines += _pen_lines(robot, ind)
        indent = ind
    for j in range(model.njoints - 1, 0, -1):
        indent = "      " + "  " * (j - 1)
        lines.append(f"{indent}</body>")
    lines += ["    </body>", "  </worldbody>", "  <actuator>"]
    for j in range(1, model.njoints):
        name = model.names[j]
        t = lim.torque[j - 1]
        lines.append(
            f'    <motor name="{name}_motor" joint="{name}" ctrlrange="{_f(-t)} {_f(t)}" gear="1"/>'
        )
    lines += [
        "  </actuator>",
        "  <sensor>",
        '    <force name="wrist_force" site="pen_mount"/>',
        '    <torque name="wrist_torque" site="pen_mount"/>',
        "  </sensor>",
        "</mujoco>",
    ]
    return "\n".join(lines) + "\n"


def _pen_lines(robot: KinovaGen2, ind: str) -> list[str]:
    pen = robot.pen
    assert pen is not None
    y = pen.inertia()
    i = y.inertia
    tip = pen.tip_distance
    back = tip - pen.length
    ind2 = ind + "  "
    # the tip site carries the tip frame's orientation ("0 1 0 0": the pen frame, z along it)
    quat = "0 1 0 0" if pen.tool_axis == "z" else _quat(pen.tip_placement().rotation)
    return [
        f'{ind}<body name="pen" pos="0 0 0">',
        f'{ind2}<inertial pos="{_vec(y.lever)}" mass="{_f(y.mass)}" '
        f'diaginertia="{_f(i[0, 0])} {_f(i[1, 1])} {_f(i[2, 2])}"/>',
        f'{ind2}<site name="pen_mount" pos="0 0 0" size="0.005"/>',
        f'{ind2}<geom name="pen_body" type="cylinder" size="{_f(pen.radius)}" '
        f'fromto="0 0 {_f(-back)} 0 0 {_f(-(tip - 0.01))}" rgba="0.9 0.9 0.2 1" '
        f'contype="0" mass="0"/>',
        f'{ind2}<geom name="pen_tip" type="sphere" size="{_f(PEN_TIP_RADIUS)}" '
        f'pos="0 0 {_f(-(tip - PEN_TIP_RADIUS))}" rgba="0.1 0.1 0.6 1" mass="0" '
        f'friction="{_f(PEN_FRICTION)} 0.005 0.0001"/>',
        f'{ind2}<site name="pen_tip" pos="0 0 {_f(-tip)}" quat="{quat}" size="0.002"/>',
        f"{ind}</body>",
    ]


def scene_xml(
    robot_file: str = ROBOT_FILE,
    surface_centre: tuple[float, float, float] = SURFACE_CENTRE,
    friction: float = PEN_FRICTION,
    tilt_deg: float = 0.0,
    surface_quat: tuple[float, float, float, float] | None = None,
    table_top: float | None = None,
    contact_slots: int = SURFACE_CONTACT_SLOTS,
    name: str = "kinova_gen2_drawing",
) -> str:
    """The drawing scene: table, the drawing surface (mat) and the arm on the table.

    ``surface_centre`` is the centre of the surface's top face; the surface is tilted by
    ``tilt_deg`` about the world y axis (through that centre), or oriented by ``surface_quat``
    (w, x, y, z: the surface frame in the world) when given. The table top lies at
    ``table_top`` m (default: ``SURFACE_THICKNESS`` under the surface centre). Pen-on-paper
    friction 0.3 by default (paper on plastic, dry marker tip: 0.2-0.4). ``contact_slots``:
    slots of the ``surface_contacts`` sensor (the most contacts the surface can have at once).
    """
    cx, cy, cz = surface_centre
    hx, hy = SURFACE_HALF_SIZE
    half_t = SURFACE_BOX_DEPTH / 2
    a = np.deg2rad(tilt_deg) / 2
    quat = _vec([np.cos(a), 0.0, np.sin(a), 0.0] if surface_quat is None else surface_quat)
    table_z = cz - SURFACE_THICKNESS - 0.02 if table_top is None else table_top - 0.02
    return "\n".join(
        [
            f'<mujoco model="{name}">',
            f'  <include file="{robot_file}"/>',
            '  <visual><headlight diffuse="0.6 0.6 0.6"/><global offwidth="1280" '
            'offheight="960"/></visual>',
            "  <worldbody>",
            '    <light pos="0.4 -0.6 1.5" dir="0 0.4 -1"/>',
            # the floor is out of every link's reach: visual only
            '    <geom name="floor" type="plane" size="2 2 0.05" pos="0 0 -0.75" '
            'rgba="0.5 0.5 0.55 1" contype="0" conaffinity="0"/>',
            # the table top lies under the mat (the mat sits on it, it is not sunk into it)
            f'    <geom name="table" type="box" size="0.6 0.45 0.02" '
            f'pos="0.3 0 {_f(table_z)}" '
            'rgba="0.55 0.4 0.3 1" contype="1" conaffinity="2"/>',
            f'    <body name="drawing_surface" pos="{_f(cx)} {_f(cy)} {_f(cz)}" quat="{quat}">',
            f'      <geom name="surface" type="box" size="{_f(hx)} {_f(hy)} {_f(half_t)}" '
            f'pos="0 0 {_f(-half_t)}" rgba="0.95 0.95 0.92 1" contype="1" conaffinity="2" '
            f'friction="{_f(friction)} 0.005 0.0001" priority="1" '
            f'solref="{PEN_TIP_SOLREF}" solimp="{PEN_TIP_SOLIMP}"/>',
            '      <site name="surface_frame" pos="0 0 0" size="0.004" rgba="1 0 0 1"/>',
            "    </body>",
            "  </worldbody>",
            "  <sensor>",
            # force of geom1 (surface) on geom2 (pen tip), summed, world frame
            f'    <contact name="{PEN_CONTACT_SENSOR}" geom1="surface" geom2="pen_tip" '
            'data="force" reduce="netforce"/>',
            f'    <contact name="{SURFACE_CONTACT_SENSOR}" geom1="surface" data="found force pos" '
            f'num="{contact_slots}"/>',
            "  </sensor>",
            "</mujoco>",
        ]
    )


def write_models(folder: Path) -> list[Path]:
    """Write the robot and scene files into ``folder``; returns the written paths."""
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for name, text in ((ROBOT_FILE, robot_xml()), (SCENE_FILE, scene_xml())):
        p = folder / name
        p.write_text(text)
        out.append(p)
    return out


if __name__ == "__main__":  # pragma: no cover
    for p in write_models(Path(sys.argv[1] if len(sys.argv) > 1 else "models/kinova_gen2")):
        print("wrote", p)
