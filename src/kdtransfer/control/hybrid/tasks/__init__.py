"""Controller tasks (mink style: each gives objective rows from an error, a Jacobian, gains).

Tasks are written as CasADi expressions of the tick's robot quantities and their own
parameters; the controller compiles all of them into one kernel
(``control/hybrid/kernel/graph.py``).
"""

from kdtransfer.control.contracts.parameters import Parametrised
from kdtransfer.control.contracts.task import TipTask
from kdtransfer.control.hybrid.tasks.contact_force import ContactForceTask
from kdtransfer.control.hybrid.tasks.normal_motion import NormalMotionTask
from kdtransfer.control.hybrid.tasks.pen_axis import PenAxisTask
from kdtransfer.control.hybrid.tasks.plane_position import PlanePositionTask
from kdtransfer.control.hybrid.tasks.posture import PostureTask
from kdtransfer.control.hybrid.tasks.wrench import WRENCH_AXES, WrenchTask

__all__ = [
    "WRENCH_AXES",
    "ContactForceTask",
    "NormalMotionTask",
    "Parametrised",
    "PenAxisTask",
    "PlanePositionTask",
    "PostureTask",
    "TipTask",
    "WrenchTask",
]
