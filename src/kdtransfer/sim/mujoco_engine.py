"""The MuJoCo engine: a compiled :class:`~kdtransfer.sim.scene.Scene` and its ``MjData`` behind
the :class:`~kdtransfer.sim.engine.SimEngine` interface.

Every live array is a view of ``MjData`` (no copy per step):

* ``qpos``, ``qvel``, ``ctrl``: ``d.qpos``, ``d.qvel``, ``d.ctrl`` (the motors' ``ctrlrange``
  clamps ``ctrl`` inside MuJoCo);
* ``pen_force``: the MJCF's ``pen_contact`` sensor (net force of the surface on the pen tip);
* ``wrist_force``: the force part of the pen body's ``cfrc_int`` (the interaction force of link 6
  on the pen, world axes; MuJoCo's ``wrist_force`` sensor is this vector in the site frame);
* ``constraint_torque``: ``d.qfrc_constraint``;
* ``tip_pos``, ``tip_rot``: ``d.site_xpos`` / ``d.site_xmat`` of the ``pen_tip`` site;
* ``warning_number``: ``d.warning.number``.

``step1`` / ``step2`` / ``step`` are ``mj_step1`` / ``mj_step2`` / ``mj_step`` (equal for every
integrator but RK4, which the scene does not use).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import mujoco
import numpy as np

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.sim.mat import MatSpec, SimulatedMat
from kdtransfer.sim.scene import Scene

WARNING_NAMES = tuple(
    sorted(
        (k for k in mujoco.mjtWarning.__members__ if k != "mjNWARNING"),
        key=lambda k: int(mujoco.mjtWarning.__members__[k]),
    )
)


class MuJoCoEngine:
    """:class:`~kdtransfer.sim.engine.SimEngine` on a MuJoCo scene (see the module docstring).

    Args:
        scene: the compiled scenario model (``sim.scene.build_scene``); the engine owns it
            (faults edit the model).
    """

    name = "mujoco"
    step1: Callable[[], None]
    step2: Callable[[], None]
    step: Callable[[], None]

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        m = scene.model
        self.model = m
        self.d = d = mujoco.MjData(m)
        self.dt = float(m.opt.timestep)
        self.nv = int(m.nv)
        self.surface = scene.surface
        self.gravity = np.asarray(m.opt.gravity, dtype=float).copy()
        self.pen_mass = scene.pen_mass
        self.split_required = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        self.qpos, self.qvel, self.ctrl = d.qpos, d.qvel, d.ctrl
        adr = scene.pen_contact_adr
        self.pen_force = d.sensordata[adr : adr + 3]
        self.wrist_force = d.cfrc_int[scene.pen_body, 3:6]
        self.constraint_torque = d.qfrc_constraint
        self.tip_pos = d.site_xpos[scene.tip_site]
        self.tip_rot = d.site_xmat[scene.tip_site]
        self.warning_number = d.warning.number
        self.warning_names = WARNING_NAMES
        # the physics calls as C-level partials (no Python frame per step)
        self.step1 = partial(mujoco.mj_step1, m, d)
        self.step2 = partial(mujoco.mj_step2, m, d)
        self.step = partial(mujoco.mj_step, m, d)

    @property
    def time(self) -> float:
        return float(self.d.time)

    @time.setter
    def time(self, value: float) -> None:
        self.d.time = value

    def reset(self, q0: FloatArray) -> None:
        d = self.d
        mujoco.mj_resetData(self.model, d)
        d.qpos[:] = q0
        mujoco.mj_forward(self.model, d)

    def tip_jacobian(self, out: FloatArray) -> None:
        mujoco.mj_jacSite(self.model, self.d, out, None, self.scene.tip_site)

    def make_mat(self, spec: MatSpec, n_ticks: int, rng: np.random.Generator) -> SimulatedMat:
        """The scene's mat, read from its ``surface_contacts`` sensor."""
        sc = self.scene
        return SimulatedMat(
            spec, self.model, sc.surface_geom, sc.surface_body, self.dt, n_ticks, rng
        )

    def capture_mat(self, mat: object, t: float) -> float:
        return mat.capture(self.d, t)  # type: ignore[attr-defined]

    def surface_contacts(self) -> list[tuple[float, float, float, float]]:
        reader = self.make_mat(MatSpec(), 1, np.random.default_rng(0))
        return reader.surface_contacts(self.d)

    def remove_surface(self) -> None:
        self.scene.remove_surface()

    def move_surface(self, offset: float) -> None:
        self.scene.move_surface(offset)
