"""Controller tasks (mink style: each gives objective rows from an error, a Jacobian, gains).

Tasks are written as CasADi expressions of the tick's robot quantities and their own
parameters; the controller compiles all of them into one kernel (``control/kernel.py``).
"""

from kdtransfer.control.tasks.base import Parametrised, TipTask
from kdtransfer.control.tasks.contact_force import ContactForceTask, LeakyForcePI
from kdtransfer.control.tasks.normal_motion import NormalMotionTask
from kdtransfer.control.tasks.pen_axis import PenAxisTask
from kdtransfer.control.tasks.plane_position import PlanePositionTask
from kdtransfer.control.tasks.posture import PostureTask

__all__ = [
    "ContactForceTask",
    "LeakyForcePI",
    "NormalMotionTask",
    "Parametrised",
    "PenAxisTask",
    "PlanePositionTask",
    "PostureTask",
    "TipTask",
]
