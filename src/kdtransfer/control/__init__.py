"""Controllers and the pieces to build your own.

* ``contracts/``: :class:`Task` (:class:`TipTask`, :class:`JointTask`, :class:`ForceTask`) and
  :class:`Limit`, the two contracts every objective term and bound fulfils;
* ``hybrid/``: the torque-level hybrid force/position QP controller — its tasks, limits,
  compiled tick kernel, QP solvers, safe hold; :func:`default_tasks` / :func:`default_limits`
  are its default set, to start your own from, and :class:`AxisSelection` chooses force or
  motion per surface axis (with the :class:`WrenchTask` on a wrist F/T's readings);
* ``admittance/``: the velocity-level admittance controller (mink IK);
* ``shared/``: what both share — the contact laws and their settings, input checks, the
  setpoint clock, the tick monitor (flags, tare), the start posture, the kernel compiler.

The messages (:class:`RobotState`, :class:`Setpoint`, :class:`ControlOutput`, statuses,
:class:`SurfaceFrame`) live in :mod:`kdtransfer.interface` and are re-exported here.
"""

from kdtransfer.control.admittance import AdmittanceController
from kdtransfer.control.contracts.limit import Limit
from kdtransfer.control.contracts.task import ForceTask, JointTask, Task, TipTask
from kdtransfer.control.hybrid import HybridForcePositionController, HybridGains
from kdtransfer.control.hybrid.defaults import default_limits, default_tasks
from kdtransfer.control.hybrid.kernel.probe import evaluate_task
from kdtransfer.control.hybrid.limits import ForceLimit, JointLimit, TorqueLimit
from kdtransfer.control.hybrid.selection import AxisSelection
from kdtransfer.control.hybrid.tasks import (
    ContactForceTask,
    NormalMotionTask,
    PenAxisTask,
    PlanePositionTask,
    PostureTask,
    WrenchTask,
)
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.control.shared.touchdown import TouchdownSettings
from kdtransfer.interface import (
    ContactPhase,
    ControlFlag,
    Controller,
    ControllerStatus,
    ControlOutput,
    RobotState,
    Setpoint,
    SurfaceFrame,
)

__all__ = [
    "AdmittanceController",
    "AxisSelection",
    "ContactForceTask",
    "ContactPhase",
    "ControlFlag",
    "ControlOutput",
    "Controller",
    "ControllerStatus",
    "ForceLimit",
    "ForceTask",
    "HybridForcePositionController",
    "HybridGains",
    "JointLimit",
    "JointTask",
    "Limit",
    "NormalMotionTask",
    "PenAxisTask",
    "PhaseSettings",
    "PlanePositionTask",
    "PostureTask",
    "RobotState",
    "Setpoint",
    "SurfaceEstimateSettings",
    "SurfaceFrame",
    "Task",
    "TipTask",
    "TorqueLimit",
    "TouchdownSettings",
    "WrenchTask",
    "default_limits",
    "default_tasks",
    "evaluate_task",
    "start_posture",
]
