"""The Drake engine: the generated Gen2 MJCF in a discrete ``MultibodyPlant`` (pydrake) behind the
:class:`~kdtransfer.sim.engine.SimEngine` interface.

**World.** ``robot/mjcf.py``'s ``robot_xml(robot)`` of the simulated Kinova Gen2 (the same
file MuJoCo loads: kinematics, inertias, armature as rotor inertia, joint damping, motor effort
limits, its pen) is parsed by Drake's MJCF parser; another arm raises
:class:`~kdtransfer.exceptions.UnsupportedScenarioError`. The parser ignores
``contype``/``conaffinity``, sites, sensors and ``<option>``, so the rest is set here by hand:

* collision: the parsed link 2–6 capsules and the pen tip sphere; the arm does not collide with
  itself (a collision filter over all its geometries, as MuJoCo's ``contype=2, conaffinity=0``);
  the pen tip's and the surface's proximity properties are replaced by :class:`DrakeContact`'s;
* the drawing surface: a box welded to the world (0.30 × 0.20 m, 30 mm deep, its top face on the
  scenario's true surface frame: the told surface, any pose, with the untold offset and the
  tilt about any in-plane axis applied, ``Scenario.true_shape``), and the table top
  ``SURFACE_THICKNESS`` under the lower of the surface centre and the robot base, as in the
  MuJoCo scene (links only: the pen does not collide with the world but the surface);
  a curved surface (``surface_shape`` cylinder or sphere) raises UnsupportedScenarioError;
* the pen tip point (the MJCF's ``pen_tip`` site, ``pen.tip_distance`` along −z of the pen
  frame, its axes turned 180° about x) and the wrist sensor (the pen's weld to link 6).

**Masses.** ``tool_mass`` sets the pen body's mass, ``arm_mass_scale`` every link's; Drake keeps
the unit inertia, so the rotational inertia scales with the mass (as in ``sim/scene.py``).

**One step** (:meth:`DrakeEngine.step`): the motor torques ``ctrl``, clamped to the motors'
effort limits, are fixed on the actuation port; the plant's discrete update from the current
state x_i is evaluated once (``EvalUniquePeriodicDiscreteUpdate``, cached), and the outputs of
that same update are read *before* the state moves — contact forces, the pen weld's reaction,
the generalised contact forces, the tip pose — so that, as in MuJoCo after ``mj_step``, they
belong to t_i while ``qpos``/``qvel`` hold x_{i+1}.

**Outputs.** ``pen_force``: the sum of the surface's contact forces on the pen (point pairs'
``contact_force`` or hydroelastic ``F_Ac_W``, signed to act on the pen); ``wrist_force``: the
pen weld's reaction force on the pen (``get_reaction_forces_output_port``), rotated to the world;
``constraint_torque``: the arm's generalised contact forces; the mat's contacts: the point
pairs on the surface, or each face of the hydroelastic patch as a point load
(pressure at its centroid × area × the face normal's component along the surface normal).

**Faults.** ``surface_removed_at``: a collision filter between the surface and everything,
applied to the running context. ``surface_step`` (a welded surface cannot move) and the
MuJoCo-only contact parameters ``surface_stiffness`` / ``surface_solimp`` raise
:class:`~kdtransfer.exceptions.UnsupportedScenarioError`; give a :class:`DrakeContact` instead.
So does ``simulate(..., video=...)`` (the recorder renders MuJoCo's scene).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from kdtransfer.exceptions import ParameterError, SimulationError, UnsupportedScenarioError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.kinova import KinovaGen2
from kdtransfer.robot.mjcf import SURFACE_THICKNESS, robot_xml
from kdtransfer.robot.model import RobotModel
from kdtransfer.sim.drake.contact import DrakeContact
from kdtransfer.sim.mat import MatSpec, SimulatedMat
from kdtransfer.sim.scene import PEN_BODY, check_facing_up
from kdtransfer.sim.surfaces import SurfaceShape

TIMESTEP_S = 0.001  # the loop's physics step (robot/mjcf.py TIMESTEP_S)
LINK_BODIES = tuple(f"j2s6s200_link_{i}" for i in range(1, 7))  # the Gen2 MJCF's links
PEN_TIP_GEOM = "pen_tip"
SITE_FLIP = np.diag([1.0, -1.0, -1.0])  # the pen_tip site's quat (0 1 0 0) in the pen frame
SURFACE_SIZE = (0.30, 0.20, 0.03)  # m, the welded surface box (MJCF: half sizes 0.15, 0.1)
TABLE_SIZE = (1.2, 0.9, 0.04)
TABLE_CENTRE = (0.3, 0.0)
UNSUPPORTED = {
    "surface_stiffness": "MuJoCo's solref; give simulate(..., contact=DrakeContact(stiffness=...))",
    "surface_solimp": "MuJoCo's solimp; give simulate(..., contact=DrakeContact(...))",
    "surface_step": "the Drake surface is welded to the world and cannot be moved mid-run",
}


def check_scenario(scenario: Any) -> None:
    """Raise UnsupportedScenarioError for every scenario field the Drake engine cannot honour
    (see also :func:`check_robot` and :func:`check_shape`)."""
    for name, why in UNSUPPORTED.items():
        value = getattr(scenario, name)
        if value is not None:
            raise UnsupportedScenarioError(
                f"Scenario.{name} = {value!r} is not supported by engine='drake' ({why}); "
                f"expected None"
            )
    if scenario.surface_shape != "plane":
        raise UnsupportedScenarioError(
            f"Scenario.surface_shape = {scenario.surface_shape!r} is not supported by "
            "engine='drake' (its surface is a welded box); expected 'plane'"
        )


def check_robot(robot: Any) -> KinovaGen2:
    """``robot`` if the Drake engine can build it (a :class:`KinovaGen2`, whose MJCF it parses),
    else UnsupportedScenarioError."""
    if not isinstance(robot, KinovaGen2):
        name = getattr(robot, "name", type(robot).__name__)
        raise UnsupportedScenarioError(
            f"robot {name!r} ({type(robot).__name__}) is not supported by engine='drake' (it "
            "builds the Kinova Gen2's MJCF and collision geometry); expected a KinovaGen2"
        )
    if robot.tool_axis != "z":
        raise UnsupportedScenarioError(
            f"robot.tool_axis = {robot.tool_axis!r} is not supported by engine='drake' (its tip "
            "frame is the pen frame, z along the pen); expected 'z'"
        )
    return robot


def check_shape(shape: SurfaceShape) -> SurfaceFrame:
    """The plane's frame of ``shape``, else UnsupportedScenarioError (a curved surface)."""
    if shape.shape != "plane":
        raise UnsupportedScenarioError(
            f"surface shape {shape.shape!r} (radius {shape.radius} m) is not supported by "
            "engine='drake' (its surface is a welded box); expected 'plane'"
        )
    check_facing_up(shape.frame, "tilted surface")
    return shape.frame


def _pydrake() -> Any:
    try:
        import pydrake.all as drake
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise ParameterError(
            "engine='drake' needs pydrake: pip install 'kdtransfer[drake]'"
        ) from exc
    logging.getLogger("drake").setLevel(logging.ERROR)  # the MJCF parser's unsupported tags
    return drake


def _proximity(drake: Any, contact: DrakeContact, mu: float, kind: str) -> Any:
    """Proximity properties of a ``kind`` = "tip" (compliant hydroelastic in that model),
    "box" (rigid hydroelastic) or "link" (point contact only) geometry."""
    props = drake.ProximityProperties()
    drake.AddContactMaterial(
        dissipation=contact.dissipation,
        point_stiffness=2.0 * contact.stiffness,
        friction=drake.CoulombFriction(mu, mu),
        properties=props,
    )
    props.AddProperty("material", "relaxation_time", contact.relaxation_time)
    if contact.model == "hydroelastic":
        if kind == "tip":
            drake.AddCompliantHydroelasticProperties(
                resolution_hint=contact.resolution_hint,
                hydroelastic_modulus=contact.hydroelastic_modulus,
                properties=props,
            )
        elif kind == "box":
            drake.AddRigidHydroelasticProperties(properties=props)
    return props


class DrakeEngine:
    """:class:`~kdtransfer.sim.engine.SimEngine` on a Drake ``MultibodyPlant`` of the scenario.

    Args:
        scenario: the :class:`~kdtransfer.sim.Scenario` (its world: surface pose, friction,
            pen and arm masses); unsupported fields raise UnsupportedScenarioError.
        contact: the :class:`DrakeContact` (None: its defaults).
        robot: the simulated arm, a :class:`KinovaGen2` (None: ``scenario.robot``, else the
            default Gen2).
        nominal: the surface the controller is told about (None: ``scenario.surface``, else
            the robot's ``default_surface()``).
        shape: the true surface (None: ``scenario.true_shape(nominal)``); a plane.
    """

    name = "drake"
    split_required = False

    def __init__(
        self,
        scenario: Any,
        contact: DrakeContact | None = None,
        robot: RobotModel | None = None,
        nominal: SurfaceFrame | None = None,
        shape: SurfaceShape | None = None,
    ) -> None:
        check_scenario(scenario)
        if robot is None:
            robot = scenario.robot
        if robot is None:
            from kdtransfer.sim.runner import default_robot

            robot = default_robot()
        gen2 = check_robot(robot)
        if nominal is None:
            nominal = gen2.default_surface() if scenario.surface is None else scenario.surface
        check_facing_up(nominal, "nominal surface")
        surf = check_shape(scenario.true_shape(nominal) if shape is None else shape)
        contact = DrakeContact() if contact is None else contact
        if not isinstance(contact, DrakeContact):
            raise ParameterError(f"contact must be a DrakeContact, got {type(contact).__name__}")
        self.contact = contact
        drake = self._drake = _pydrake()

        builder = drake.DiagramBuilder()
        config = drake.MultibodyPlantConfig(
            time_step=TIMESTEP_S,
            use_sampled_output_ports=False,  # outputs from the current state (see step)
            discrete_contact_approximation=contact.approximation,
            contact_model="point" if contact.model == "point" else "hydroelastic_with_fallback",
        )
        plant, sg = drake.AddMultibodyPlant(config, builder)
        (arm,) = drake.Parser(plant).AddModelsFromString(robot_xml(gen2), "xml")
        self.surface = surf
        mu = float(scenario.friction)
        insp = sg.model_inspector()
        src = plant.get_source_id()
        self.pen = pen = plant.GetBodyByName(PEN_BODY, arm)
        robot_geoms, tip_geom = [], None
        for b in plant.GetBodyIndices(arm):
            for g in plant.GetCollisionGeometriesForBody(plant.get_body(b)):
                robot_geoms.append(g)
                is_tip = insp.GetName(g).endswith("::" + PEN_TIP_GEOM)
                tip_geom = g if is_tip else tip_geom
                sg.AssignRole(
                    src,
                    g,
                    _proximity(drake, contact, mu, "tip" if is_tip else "link"),
                    drake.RoleAssign.kReplace,
                )
        if tip_geom is None:  # pragma: no cover - the generated MJCF has it
            raise ParameterError("the robot MJCF has no pen_tip collision geometry")
        # the surface box, its top face on the true surface frame
        depth = SURFACE_SIZE[2]
        centre = surf.origin - 0.5 * depth * surf.normal
        x_ws = drake.RigidTransform(drake.RotationMatrix(surf.rotation), centre)
        world = plant.world_body()
        self._surface_geom = plant.RegisterCollisionGeometry(
            world, x_ws, drake.Box(*SURFACE_SIZE), "surface", _proximity(drake, contact, mu, "box")
        )
        table_top = min(float(surf.origin[2]), 0.0) - SURFACE_THICKNESS
        x_wt = drake.RigidTransform([*TABLE_CENTRE, table_top - 0.5 * TABLE_SIZE[2]])
        table = plant.RegisterCollisionGeometry(
            world, x_wt, drake.Box(*TABLE_SIZE), "table", _proximity(drake, contact, mu, "box")
        )
        plant.Finalize()
        # collision filters: no self-collision of the arm; the pen only touches the surface
        fm = sg.collision_filter_manager()
        arm_geoms = drake.GeometrySet(robot_geoms)
        fm.Apply(drake.CollisionFilterDeclaration().ExcludeWithin(arm_geoms))
        fm.Apply(
            drake.CollisionFilterDeclaration().ExcludeBetween(
                drake.GeometrySet([tip_geom]), drake.GeometrySet([table])
            )
        )
        self._all_geoms = drake.GeometrySet([*robot_geoms, table])
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant, self.sg = plant, sg
        self.pc = pc = plant.GetMyMutableContextFromRoot(self.context)
        self.sgc = sg.GetMyMutableContextFromRoot(self.context)
        self.robot = arm
        # masses
        if scenario.tool_mass is not None:
            pen.SetMass(pc, float(scenario.tool_mass))
        if scenario.arm_mass_scale != 1.0:
            for name in LINK_BODIES:
                link = plant.GetBodyByName(name, arm)
                link.SetMass(pc, link.default_mass() * float(scenario.arm_mass_scale))
        self.pen_mass = float(pen.get_mass(pc))
        self.nv = nv = plant.num_velocities()
        self.dt = TIMESTEP_S
        self.gravity = np.asarray(plant.gravity_field().gravity_vector(), dtype=float).copy()
        self._effort = np.array(
            [plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()]
        )
        # live arrays
        self.qpos, self.qvel, self.ctrl = np.zeros(nv), np.zeros(nv), np.zeros(nv)
        self.pen_force, self.wrist_force = np.zeros(3), np.zeros(3)
        self.constraint_torque = np.zeros(nv)
        self.tip_pos, self.tip_rot = np.zeros(3), np.zeros(9)  # rotation row-major
        self.warning_number = np.zeros(0, dtype=np.int64)
        self.warning_names: tuple[str, ...] = ()
        self._time = 0.0
        self._contacts: list[tuple[float, float, float, float]] = []
        self._u = plant.get_actuation_input_port()
        self._results = plant.get_contact_results_output_port()
        self._reactions = plant.get_reaction_forces_output_port()
        self._gen_contact = plant.get_generalized_contact_forces_output_port(arm)
        self._weld = plant.GetJointByName(f"j2s6s200_link_6_welds_to_{PEN_BODY}", arm).index()
        self._tip_frame = pen.body_frame()
        assert gen2.pen is not None  # a KinovaGen2 always has its pen
        self._tip_local = np.array([0.0, 0.0, -float(gen2.pen.tip_distance)])
        self._tip_body = pen.index()
        self._surface_body = world.index()
        self._ctrl_clamped = np.zeros(nv)
        self._jw = np.zeros((3, nv))
        self._removed = False
        self._normal = surf.normal.copy()
        self._inspector = insp
        self._steps = 0  # steps taken since reset
        self._mat_period = 1  # physics steps per mat frame (set by make_mat)

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        return self._time

    @time.setter
    def time(self, value: float) -> None:
        self._time = float(value)
        self.context.SetTime(self._time)

    def reset(self, q0: FloatArray) -> None:
        plant, pc = self.plant, self.pc
        plant.SetPositions(pc, np.asarray(q0, dtype=float))
        plant.SetVelocities(pc, np.zeros(self.nv))
        self.time = 0.0
        self._steps = 0
        self.ctrl[:] = 0.0
        self._sync_state()
        self._outputs()

    def _sync_state(self) -> None:
        x = self.plant.GetPositionsAndVelocities(self.pc)
        if not np.isfinite(x).all():
            raise SimulationError(
                f"Drake state not finite at t = {self._time:.4f} s: q, v = {x.tolist()}"
            )
        self.qpos[:] = x[: self.nv]
        self.qvel[:] = x[self.nv :]

    # ------------------------------------------------------------------ stepping
    def step1(self) -> None:
        """Nothing to do: Drake evaluates kinematics on demand from the context."""

    def step2(self) -> None:
        self.step()

    def step(self) -> None:
        np.clip(self.ctrl, -self._effort, self._effort, out=self._ctrl_clamped)
        self._u.FixValue(self.pc, self._ctrl_clamped)
        self._outputs()  # of the update from x_i (cached with it)
        nxt = self.plant.EvalUniquePeriodicDiscreteUpdate(self.pc)
        self.pc.SetDiscreteState(nxt.value(0))  # copies
        self.time = self._time + self.dt
        self._steps += 1
        self._sync_state()

    def _outputs(self) -> None:
        """Contact, wrist and tip outputs of the step from the current state and input."""
        plant, pc = self.plant, self.pc
        x_wp = plant.EvalBodyPoseInWorld(pc, self.pen)
        r_wp = x_wp.rotation().matrix()
        self.tip_pos[:] = x_wp.translation() + r_wp @ self._tip_local
        self.tip_rot[:] = (r_wp @ SITE_FLIP).ravel()
        if not self._u.HasValue(pc):
            self._u.FixValue(pc, self._ctrl_clamped)
        results = self._results.Eval(pc)
        mat_due = self._steps % self._mat_period == 0
        f_pen = np.zeros(3)
        contacts: list[tuple[float, float, float, float]] = []
        n = self._normal
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            f_b = info.contact_force()  # on body B, world
            a, b = info.bodyA_index(), info.bodyB_index()
            if self._surface_body not in (a, b):
                continue
            f_on_other = f_b if b != self._surface_body else -f_b
            if self._tip_body in (a, b):
                f_pen += f_on_other
            fn = float(f_on_other @ n)
            if fn > 0.0:
                contacts.append((fn, *info.contact_point().tolist()))
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surf = info.contact_surface()
            ids = (surf.id_M(), surf.id_N())
            if self._surface_geom not in ids:
                continue
            other = ids[1] if ids[0] == self._surface_geom else ids[0]
            body = plant.GetBodyFromFrameId(self._inspector.GetFrameId(other))
            f_m = info.F_Ac_W().translational()  # on the body of geometry M
            f_on_other = f_m if surf.id_M() == other else -f_m
            if body.index() == self._tip_body:
                f_pen += f_on_other
            if mat_due:  # the faces only on a step a mat frame is captured after
                contacts.extend(_patch_loads(surf, n, float(f_on_other @ n)))
        self.pen_force[:] = f_pen
        self._contacts = contacts
        reaction = self._reactions.Eval(pc)[int(self._weld)]  # on the pen, at Jc, in Jc
        self.wrist_force[:] = r_wp @ reaction.translational()  # Jc = the pen frame
        self.constraint_torque[:] = self._gen_contact.Eval(pc)

    def tip_jacobian(self, out: FloatArray) -> None:
        plant = self.plant
        out[:] = plant.CalcJacobianTranslationalVelocity(
            self.pc,
            self._drake.JacobianWrtVariable.kV,
            self._tip_frame,
            self._tip_local,
            plant.world_frame(),
            plant.world_frame(),
        )

    # ------------------------------------------------------------------ mat, faults
    def make_mat(self, spec: MatSpec, n_ticks: int, rng: np.random.Generator) -> SimulatedMat:
        """A mat fed by :meth:`capture_mat`; the hydroelastic patch's faces are integrated only
        on the steps a frame is captured after (every ``mat.period`` steps)."""
        mat = SimulatedMat(spec, None, -1, -1, self.dt, n_ticks, rng)
        self._mat_period = mat.period
        return mat

    def capture_mat(self, mat: object, t: float) -> float:
        s = self.surface
        return mat.capture_contacts(  # type: ignore[attr-defined]
            self._contacts, s.origin.tolist(), s.rotation.ravel().tolist(), t
        )

    def surface_contacts(self) -> list[tuple[float, float, float, float]]:
        """The surface's point loads of the last step: point pairs on every step, the
        hydroelastic patch's faces only on the steps a mat frame is due after (the first step
        after ``reset`` and every ``mat.period``-th one)."""
        return list(self._contacts)

    def remove_surface(self) -> None:
        drake = self._drake
        fm = self.sg.collision_filter_manager(self.sgc)
        fm.Apply(
            drake.CollisionFilterDeclaration().ExcludeBetween(
                drake.GeometrySet([self._surface_geom]), self._all_geoms
            )
        )
        self._removed = True

    def move_surface(self, offset: float) -> None:
        raise UnsupportedScenarioError(
            f"surface_step offset {offset!r} m: {UNSUPPORTED['surface_step']}; expected None"
        )


def _patch_loads(
    surf: Any, normal: FloatArray, total: float
) -> list[tuple[float, float, float, float]]:
    """Point loads (normal force N, x, y, z world) at a hydroelastic contact patch's face
    centroids: the patch's normal force ``total`` (N, from the contact solver) shared among the
    faces in proportion to w_f = p_f·A_f·|n_f · n| (pressure at the centroid, Pa × face area,
    m², × the face normal's component along the surface normal). The solver's force, not the
    raw pressure integral, so that F_r equals the true force: SAP's force is the implicit one of
    the end of the step, with dissipation, while the pressure field is the overlap at its
    start."""
    if surf.is_triangle():
        field, mesh = surf.tri_e_MN(), surf.tri_mesh_W()
    else:
        field, mesh = surf.poly_e_MN(), surf.poly_mesh_W()
    if total <= 0.0:
        return []
    weights, points = [], []
    for f in range(surf.num_faces()):
        c = mesh.element_centroid(f)
        w = float(field.EvaluateCartesian(f, c)) * surf.area(f)
        weights.append(w * abs(float(surf.face_normal(f) @ normal)))
        points.append((float(c[0]), float(c[1]), float(c[2])))
    wsum = sum(weights)
    if wsum <= 0.0:
        return []
    return [(total * w / wsum, *pt) for w, pt in zip(weights, points, strict=True) if w > 0.0]
