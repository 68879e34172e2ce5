"""Simulated validation of the drawing task: engines (MuJoCo, Drake), scene, simulated mat,
force sensors, runner, metrics.

``simulate(Scenario.line_drawing(force=8.0))`` runs the hybrid controller on the simulated Gen2
pressing a pen on a 16 × 10-cell pressure mat and returns a :class:`TrialResult` with per-tick
logs and the metrics (force and path errors, losses, peak force, limit violations, warnings,
real-time factor; :mod:`kdtransfer.sim.metrics`).
``Scenario.line_drawing(robot=..., surface=...)`` runs
another :class:`~kdtransfer.robot.RobotModel` (its generated MuJoCo model) on a surface placed
by a :class:`~kdtransfer.control.SurfaceFrame`. ``sweep(...)`` runs many episodes over a design
(:mod:`kdtransfer.sweep`).
"""

from kdtransfer.sim import drake
from kdtransfer.sim.command import COMMAND_MODES, TorqueCommand
from kdtransfer.sim.drake import DrakeContact
from kdtransfer.sim.engine import ENGINES, SimEngine
from kdtransfer.sim.mat import MatSpec, SimulatedMat, cell_forces
from kdtransfer.sim.metrics import StrokeNotStartedWarning, compute_metrics
from kdtransfer.sim.mujoco_engine import MuJoCoEngine
from kdtransfer.sim.result import PHASES, STATUSES, TickLog, TrialResult
from kdtransfer.sim.runner import default_controller, default_robot, make_engine, simulate
from kdtransfer.sim.scenario import Scenario, line_reference, min_jerk
from kdtransfer.sim.scene import Scene, build_scene, true_surface
from kdtransfer.sim.sensors import (
    DEFAULT_SENSORS,
    FORCE_SOURCES,
    ForceSource,
    JointTorqueForceSource,
    MatForceSource,
    SensorSpec,
    WristForceSource,
    default_sensor,
)

__all__ = [
    "COMMAND_MODES",
    "DEFAULT_SENSORS",
    "ENGINES",
    "FORCE_SOURCES",
    "PHASES",
    "STATUSES",
    "DrakeContact",
    "ForceSource",
    "JointTorqueForceSource",
    "MatForceSource",
    "MatSpec",
    "MuJoCoEngine",
    "Scenario",
    "Scene",
    "SensorSpec",
    "SimEngine",
    "SimulatedMat",
    "StrokeNotStartedWarning",
    "TickLog",
    "TorqueCommand",
    "TrialResult",
    "WristForceSource",
    "build_scene",
    "cell_forces",
    "compute_metrics",
    "default_controller",
    "default_robot",
    "default_sensor",
    "drake",
    "line_reference",
    "make_engine",
    "min_jerk",
    "simulate",
    "sweep",
    "true_surface",
]

from kdtransfer.sweep.run import sweep
