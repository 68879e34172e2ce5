"""The MuJoCo model of one scenario: the drawing scene with the perturbations applied.

The scene is ``robot/mjcf.py``'s ``scene_xml`` (arm, pen, table, drawing surface) compiled through
:class:`mujoco.MjSpec`, with the arm of the given :class:`RobotModel` (its MJCF from
:func:`kdtransfer.robot.mujoco_model.robot_xml_of`; the Gen2 by default), then edited on the
compiled model:

* **surface pose** — the drawing surface (and the mat on it) is placed by a
  :class:`SurfaceFrame`, the *nominal* surface the controller is told about (default: the
  robot's ``default_surface()``): centred on its origin, its box's top face in its x-y plane,
  tilted about any axis or vertical (a whiteboard). A surface facing down (n̂·z_world < 0) is
  refused. The perturbations the controller is not told about then tilt it by ``tilt_deg``
  about the nominal surface's own y axis through its centre (for the default frame: the world
  y axis) and move it by ``surface_offset`` along its normal (+ = towards the pen, i.e. higher
  than the controller believes) — or, given a ``shape`` (:mod:`kdtransfer.sim.surfaces`, what
  ``simulate`` uses), tilt it about any in-plane axis of the nominal surface and make it a
  cylinder or a sphere tangent there. The table top lies ``SURFACE_THICKNESS`` under the lower
  of the surface centre and the robot base (its mounting plane, z = 0);
* **friction** — sliding coefficient μ on both the pen tip and the surface geoms. The surface
  has the higher ``priority`` in the MJCF, so MuJoCo uses *its* friction, solref and solimp for
  the contact; setting both keeps the value whichever geom wins;
* **contact compliance** — nominal: the MJCF's pen/surface contact (``robot/mjcf.py``
  ``PEN_TIP_SOLREF``/``PEN_TIP_SOLIMP`` on the surface geom, elliptic cones): a soft,
  progressive contact, ≈ 1.2 mm deep at 6 N at the drawing posture (measured, see
  ``tests/sim/test_sim_scene.py``);
* **surface stiffness** — MuJoCo ``solref = (time constant s, damping ratio)`` of the pen/surface
  contact (the MJCF's (0.02, 1) when None) and optionally its ``solimp`` (d0, d_width, width m
  [, midpoint, power]). With the MJCF's impedance rising from 0 the depth is set mostly by
  solimp (solref (0.005, 1): 0.8 mm at 6 N); MuJoCo's default solimp (0.9, 0.95, 0.001) is a
  stiff contact (≈ 0.18 mm at 6 N with the elliptic cones; 9 µm with pyramidal ones);
* **pen mass** — the pen body's mass and inertia scaled by ``tool_mass / nominal`` (a uniform
  cylinder's inertia scales with its mass); **arm mass** — every link's mass and inertia scaled
  by ``arm_mass_scale``. ``mj_setConst`` recomputes the derived constants afterwards.

Only the drawing surface is a contact partner of the pen: pen-versus-world (table, floor) contacts
are excluded, so a removed or tilted surface is never replaced by the table top 3 mm under the
mat (the 'surface removed' fault asks how far the pen travels past the old surface).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.mjcf import (
    PEN_CONTACT_SENSOR,
    PEN_FRICTION,
    ROBOT_FILE,
    SURFACE_BOX_DEPTH,
    SURFACE_CENTRE,
    SURFACE_CONTACT_SLOTS,
    SURFACE_THICKNESS,
    robot_xml,
    scene_xml,
)
from kdtransfer.robot.model import RobotModel
from kdtransfer.robot.mujoco_model import robot_xml_of, surface_contact_slots
from kdtransfer.sim.surfaces import SurfaceShape

PEN_BODY = "pen"
PEN_TIP_GEOM = "pen_tip"
PEN_TIP_SITE = "pen_tip"
PEN_MOUNT_SITE = "pen_mount"
SURFACE_BODY = "drawing_surface"
SURFACE_GEOM = "surface"
WRIST_FORCE_SENSOR = "wrist_force"
WRIST_TORQUE_SENSOR = "wrist_torque"
MIN_TIMECONST_STEPS = 2.0  # MuJoCo needs solref time constant >= 2 timesteps to stay stable


def tilt_rotation(tilt_deg: float) -> FloatArray:
    """Rotation of the surface tilted by ``tilt_deg`` about the world y axis (as scene_xml)."""
    a = np.deg2rad(tilt_deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def check_facing_up(surface: SurfaceFrame, what: str = "surface") -> None:
    """ParameterError unless ``surface``'s normal has n̂·z_world >= 0 (up or sideways)."""
    n = surface.normal
    if n[2] < 0.0:
        raise ParameterError(
            f"{what} normal {np.round(n, 4).tolist()} faces down (n·z_world = {n[2]:.4f} < 0); "
            "the simulated drawing surface must face up or sideways (n·z_world >= 0)"
        )


def true_surface(
    surface_offset: float = 0.0,
    surface_tilt_deg: float = 0.0,
    nominal: SurfaceFrame | None = None,
) -> SurfaceFrame:
    """Where the simulated surface really is: the nominal surface (default: the Gen2's mat)
    tilted by ``surface_tilt_deg`` about its own y axis, its centre moved along the tilted
    normal by ``surface_offset`` m."""
    tilt = tilt_rotation(surface_tilt_deg)
    if nominal is None:
        rot, centre = tilt, np.asarray(SURFACE_CENTRE, dtype=float)
    else:
        rot, centre = nominal.rotation @ tilt, nominal.origin
    origin = centre + surface_offset * rot[:, 2]
    return SurfaceFrame(origin=origin, rotation=rot)


def _quat_wxyz(rot: FloatArray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (MuJoCo's conversion)."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot, dtype=float).ravel())
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


@dataclass
class Scene:
    """A compiled scenario model and the indices the simulator needs.

    Attributes:
        model: the compiled :class:`mujoco.MjModel` (owned by one simulation: faults edit it).
        surface: the true initial surface frame (the controller is not told about it).
        tip_geom, surface_geom: geom ids of the pen-tip sphere and the drawing surface.
        surface_body, pen_body: body ids.
        tip_site, mount_site: site ids of the pen tip and of the wrist sensor mount.
        wrist_force_adr, wrist_torque_adr: addresses of the wrist sensors in ``sensordata``.
        pen_contact_adr: address in ``sensordata`` of the MJCF's ``pen_contact`` sensor: the
            net force (3,) of the surface on the pen tip, world frame, N (zero without contact).
        pen_mass: the simulated pen mass, kg.
    """

    model: mujoco.MjModel
    surface: SurfaceFrame
    tip_geom: int
    surface_geom: int
    surface_body: int
    pen_body: int
    tip_site: int
    mount_site: int
    wrist_force_adr: int
    wrist_torque_adr: int
    pen_contact_adr: int
    pen_mass: float

    def remove_surface(self) -> None:
        """Make the drawing surface non-colliding (and faint): the 'surface removed' fault."""
        m = self.model
        m.geom_contype[self.surface_geom] = 0
        m.geom_conaffinity[self.surface_geom] = 0
        m.geom_rgba[self.surface_geom, 3] = 0.25

    def move_surface(self, offset: float) -> None:
        """Translate the surface by ``offset`` m along its normal (the 'surface step' fault)."""
        self.model.body_pos[self.surface_body] += offset * self.surface.normal


def build_scene(
    surface_offset: float = 0.0,
    surface_tilt_deg: float = 0.0,
    friction: float | None = None,
    tool_mass: float | None = None,
    surface_stiffness: tuple[float, float] | None = None,
    arm_mass_scale: float = 1.0,
    surface_solimp: tuple[float, ...] | None = None,
    robot: RobotModel | None = None,
    surface: SurfaceFrame | None = None,
    shape: SurfaceShape | None = None,
) -> Scene:
    """Compile the drawing scene with the given perturbations (see the module docstring).

    Args:
        surface_offset: m along the surface normal, + = towards the pen.
        surface_tilt_deg: tilt about the nominal surface's own y axis (the default mat's: the
            world y axis), degrees.
        friction: sliding friction μ of pen on surface (None: the MJCF's value).
        tool_mass: pen mass, kg (None: the MJCF's value).
        surface_stiffness: MuJoCo solref (time constant s, damping ratio) of the pen contact
            (None: MuJoCo's default (0.02, 1)).
        arm_mass_scale: factor on every link's mass and inertia (the pen excluded).
        surface_solimp: MuJoCo solimp of the pen contact, 3 or 5 numbers (None: the MJCF's).
        robot: the arm (None: the Gen2 of ``models/kinova_gen2``).
        surface: the nominal surface (None: ``robot.default_surface()``, the Gen2's mat).
        shape: the true surface's pose (world) and shape (:mod:`kdtransfer.sim.surfaces`); when
            given it replaces ``surface_offset`` / ``surface_tilt_deg``. Build it relative to
            the nominal ``surface``: ``Scenario.true_shape(surface)`` or
            ``SurfaceShape(true_frame(offset, tilt, axis, nominal=surface), ...)``.
    """
    if robot is not None and not isinstance(robot, RobotModel):
        raise ParameterError(f"robot must be a kdtransfer RobotModel, got {type(robot).__name__}")
    if surface is not None and not isinstance(surface, SurfaceFrame):
        raise ParameterError(f"surface must be a SurfaceFrame, got {type(surface).__name__}")
    if shape is not None and not isinstance(shape, SurfaceShape):
        raise ParameterError(f"shape must be a SurfaceShape, got {type(shape).__name__}")
    if surface is None and robot is not None:
        surface = robot.default_surface()
    if surface is not None:
        check_facing_up(surface, "nominal surface")
    surf = true_surface(surface_offset, surface_tilt_deg, surface) if shape is None else shape.frame
    check_facing_up(surf, "tilted surface")
    o = surf.origin
    if robot is None:
        arm_xml, slots = robot_xml(), SURFACE_CONTACT_SLOTS
    else:
        arm_xml, slots = robot_xml_of(robot), surface_contact_slots(robot)
    custom = surface is not None and not np.array_equal(surface.rotation, np.eye(3))
    xml = scene_xml(
        surface_centre=(float(o[0]), float(o[1]), float(o[2])),
        friction=PEN_FRICTION if friction is None else float(friction),
        tilt_deg=float(surface_tilt_deg),
        surface_quat=_quat_wxyz(surf.rotation) if custom else None,
        table_top=None if surface is None else min(float(o[2]), 0.0) - SURFACE_THICKNESS,
        contact_slots=slots,
        name="kinova_gen2_drawing" if robot is None else f"{robot.name}_drawing",
    )
    spec = mujoco.MjSpec.from_string(xml, include={ROBOT_FILE: arm_xml.encode()})
    spec.add_exclude(bodyname1=PEN_BODY, bodyname2="world")
    if shape is not None:
        shape.place(spec, SURFACE_BODY, SURFACE_GEOM, SURFACE_BOX_DEPTH)
    m = spec.compile()

    def gid(kind: mujoco.mjtObj, name: str) -> int:
        return int(mujoco.mj_name2id(m, kind, name))

    tip_geom = gid(mujoco.mjtObj.mjOBJ_GEOM, PEN_TIP_GEOM)
    surface_geom = gid(mujoco.mjtObj.mjOBJ_GEOM, SURFACE_GEOM)
    pen_body = gid(mujoco.mjtObj.mjOBJ_BODY, PEN_BODY)
    if friction is not None:
        m.geom_friction[tip_geom, 0] = friction
        m.geom_friction[surface_geom, 0] = friction
    if surface_stiffness is not None:
        tc, zeta = surface_stiffness
        if tc < MIN_TIMECONST_STEPS * m.opt.timestep:
            raise ParameterError(
                f"surface_stiffness time constant must be >= {MIN_TIMECONST_STEPS} timesteps "
                f"({MIN_TIMECONST_STEPS * m.opt.timestep} s), got {tc}"
            )
        m.geom_solref[tip_geom] = (tc, zeta)
        m.geom_solref[surface_geom] = (tc, zeta)
    if surface_solimp is not None:
        imp = np.array(m.geom_solimp[surface_geom])
        imp[: len(surface_solimp)] = surface_solimp
        m.geom_solimp[tip_geom] = imp
        m.geom_solimp[surface_geom] = imp
    changed_mass = False
    if tool_mass is not None:
        if not float(m.body_mass[pen_body]) > 0.0:
            raise ParameterError(
                "tool_mass needs a tool with a mass in the model (RobotModel.tool or the Gen2's "
                f"pen); this arm's pen body has mass {float(m.body_mass[pen_body])} kg"
            )
        scale = tool_mass / float(m.body_mass[pen_body])
        m.body_mass[pen_body] *= scale
        m.body_inertia[pen_body] *= scale
        changed_mass = True
    if arm_mass_scale != 1.0:
        for b in range(m.nbody):  # every link: the bodies with a joint
            if m.body_jntnum[b] == 0:
                continue
            m.body_mass[b] *= arm_mass_scale
            m.body_inertia[b] *= arm_mass_scale
        changed_mass = True
    if changed_mass:
        mujoco.mj_setConst(m, mujoco.MjData(m))
    return Scene(
        model=m,
        surface=surf,
        tip_geom=tip_geom,
        surface_geom=surface_geom,
        surface_body=gid(mujoco.mjtObj.mjOBJ_BODY, SURFACE_BODY),
        pen_body=pen_body,
        tip_site=gid(mujoco.mjtObj.mjOBJ_SITE, PEN_TIP_SITE),
        mount_site=gid(mujoco.mjtObj.mjOBJ_SITE, PEN_MOUNT_SITE),
        wrist_force_adr=int(m.sensor_adr[gid(mujoco.mjtObj.mjOBJ_SENSOR, WRIST_FORCE_SENSOR)]),
        wrist_torque_adr=int(m.sensor_adr[gid(mujoco.mjtObj.mjOBJ_SENSOR, WRIST_TORQUE_SENSOR)]),
        pen_contact_adr=int(m.sensor_adr[gid(mujoco.mjtObj.mjOBJ_SENSOR, PEN_CONTACT_SENSOR)]),
        pen_mass=float(m.body_mass[pen_body]),
    )
