"""Controllers: the hybrid force/position QP controller (torque level) and its pieces.

``tasks/`` (objective rows), ``limits/`` (bounds), ``solvers/`` (QP backends, one per file);
``tick_logic.py`` (contact phases, force PI, height target as expressions), ``closed_form.py``
(the QP's exact solution when no q̈/τ bound is active), ``kernel.py`` (the compiled tick built
from all of them), ``codegen.py`` (its compile cache), ``symbols.py`` and ``parameters.py``
(the kernel's inputs), ``tick_kernel.py`` (the kernel bound to one controller's arrays);
``safety.py`` (input checks), ``staleness.py`` (setpoint time stamps), ``safe_hold.py`` (the
QP-free hold every failure ends in, and its braking law), ``honesty.py`` (the ControlFlag laws
and the force-sensor tare), ``solvers/soft_limits.py`` (the relaxed problem: joint limits as
soft bounds), ``surface_law.py`` (the online estimate of the surface's slope under the pen, in
the tick kernel); ``admittance*.py``: the velocity-level controller, its limits and monitor.
"""

from kdtransfer.control.admittance import AdmittanceController
from kdtransfer.control.gains import HybridGains
from kdtransfer.control.hybrid import HybridForcePositionController
from kdtransfer.control.phases import ContactPhaseMachine, PhaseSettings
from kdtransfer.control.start_posture import start_posture
from kdtransfer.control.surface import SurfaceFrame
from kdtransfer.control.surface_law import SurfaceEstimateSettings
from kdtransfer.control.types import (
    ContactPhase,
    ControlFlag,
    ControllerStatus,
    ControlOutput,
    RobotState,
    Setpoint,
)

__all__ = [
    "AdmittanceController",
    "ContactPhase",
    "ContactPhaseMachine",
    "ControlFlag",
    "ControlOutput",
    "ControllerStatus",
    "HybridForcePositionController",
    "HybridGains",
    "PhaseSettings",
    "RobotState",
    "Setpoint",
    "SurfaceEstimateSettings",
    "SurfaceFrame",
    "start_posture",
]
