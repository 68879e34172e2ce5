"""The hybrid controller's default tasks, limits and law settings, and the constants they use.

:func:`default_tasks` is today's task set, in the order the kernel stacks their rows: in-plane
tracking, normal motion, pen axis, posture, contact force. :func:`default_limits` are the joint
position/velocity, torque/torque-rate and force-cap limits. Start from them to build your own
controller (``HybridForcePositionController(robot, dt, tasks=[*default_tasks(robot, dt),
my_task])``). :func:`law_settings` gives the numbers of the contact laws
(:mod:`kdtransfer.control.shared.contact_laws`).
"""

from __future__ import annotations

from kdtransfer.control.contracts.limit import Limit
from kdtransfer.control.contracts.task import Task
from kdtransfer.control.hybrid.gains import HybridGains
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
from kdtransfer.control.shared.contact_laws import PHASE_SETTINGS
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.surface_law import SurfaceEstimateSettings
from kdtransfer.control.shared.tick_monitor import (
    CARTESIAN_ACCEL_LIMIT_M_S2,
    CARTESIAN_SPEED_LIMIT_M_S,
)
from kdtransfer.control.shared.touchdown import TouchdownSettings
from kdtransfer.exceptions import ParameterError
from kdtransfer.robot.model import RobotModel

APPROACH_SPEED_M_S = 0.01  # v_touch: downward speed near the surface before contact
APPROACH_FAR_SPEED_M_S = 0.04  # v_far: downward speed far above the surface
APPROACH_SLOW_HEIGHT_M = 0.02  # h_slow: at v_touch below this height (> the 1 cm untold offset)
APPROACH_FAR_HEIGHT_M = 0.05  # h_far: at v_far above this height
PRE_CONTACT_HEIGHT_M = 0.03  # h_pre: a misaligned pen rises to this height before descending
READY_AXIS_ERROR = 0.035  # sin θ (2°): the pen counts as perpendicular
READY_DISTANCE_M = 0.005  # the tip counts as above its reference
APPROACH_PLANE_SPEED_M_S = 0.15  # in-plane speed towards a far target (below the 0.2 m/s cap)
LIFT_SPEED_M_S = 0.02  # upward speed after the stroke or on contact loss
FRICTION_SPEED_EPS_M_S = 2e-3  # smoothing of sign(v) in the Coulomb model
MAX_HEIGHT_LEAD_M = 0.01  # a free-space height target never leads the tip by more than this
EXCESS_FORCE_TO_ACCEL = 0.5  # m/s² per N: a negative force demand becomes a lift (≈ 1/m_tip)


def default_tasks(
    robot: RobotModel,
    dt: float,
    gains: HybridGains | None = None,
    selection: AxisSelection | None = None,
) -> list[Task]:
    """Today's tasks with ``gains`` (default ``HybridGains.for_period(dt)``): in-plane PD(+I)
    tracking, normal motion, pen axis, posture (its reference is the first valid state's q
    unless the controller is given one), contact force.

    ``selection`` (:class:`~.selection.AxisSelection`, default: the path along x̂ and ŷ, the
    force along n̂, the robot's tool axis along −n̂) chooses force or motion per axis: the
    in-plane task then tracks only the motion axes, the tool-axis task presses with the
    selection's tool axis (weight 0 when the tilt is torque-controlled), and a
    :class:`~.tasks.wrench.WrenchTask` on the other force/torque axes is appended."""
    g = HybridGains.for_period(dt) if gains is None else gains
    sel = AxisSelection() if selection is None else selection
    if not isinstance(sel, AxisSelection):
        raise ParameterError(f"selection must be an AxisSelection, got {type(sel).__name__}")
    tool_axis = robot.tool_axis if sel.tool_axis is None else sel.tool_axis
    # far targets are approached at ≤ Kp e_max / Kd = ω e_max / 2 ≤ APPROACH_PLANE_SPEED
    plane = PlanePositionTask(
        g.omega_xy**2,
        2 * g.omega_xy,
        g.w_xy,
        ki=g.omega_i_xy * g.omega_xy**2,
        max_error=min(0.02, 2.0 * APPROACH_PLANE_SPEED_M_S / max(g.omega_xy, 1e-9)),
        max_speed=CARTESIAN_SPEED_LIMIT_M_S,
        max_accel=CARTESIAN_ACCEL_LIMIT_M_S2,
        axes=sel.motion_axes,
    )
    w_axis = 0.0 if sel.tilt_compliant else g.w_axis
    tasks: list[Task] = [
        plane,
        NormalMotionTask(g.omega_normal**2, 2 * g.omega_normal, g.kc_normal, g.w_normal),
        PenAxisTask(g.omega_axis**2, 2 * g.omega_axis, w_axis, tool_axis=tool_axis),
        PostureTask(robot.nv, g.omega_posture**2, 2 * g.omega_posture, g.w_posture),
        ContactForceTask(g.w_force),
    ]
    if sel.wrench_axes:
        wrench = WrenchTask(
            sel.wrench_axes,
            sel.k_force,
            sel.k_torque,
            sel.kd,
            wrench_ref=sel.wrench_ref,
            in_contact_only=True,
        )
        tasks.append(wrench)
    return tasks


def default_limits(robot: RobotModel, dt: float, force_cap: float = 15.0) -> list[Limit]:
    """Joint position/velocity (q̈ bounds), torque and torque rate (τ box), force cap (N)."""
    return [JointLimit(robot.limits, dt), TorqueLimit(robot.limits, dt), ForceLimit(force_cap)]


def law_settings(
    phases: PhaseSettings,
    gains: HybridGains,
    dt: float,
    force_cap: float,
    mu: float,
    friction_compensation: str,
    touchdown: TouchdownSettings,
    surface: SurfaceEstimateSettings,
) -> dict[str, dict[str, float]]:
    """The contact laws' settings by kernel group ("phases", "pi", "motion", "touchdown",
    "surface")."""
    return {
        "phases": {**{k: getattr(phases, k) for k in PHASE_SETTINGS if k != "dt"}, "dt": dt},
        "pi": {
            "kp": gains.kp_force,
            "ki": gains.ki_force,
            "leak": gains.force_leak,
            "cap": force_cap,
        },
        "motion": {
            "v_approach": APPROACH_SPEED_M_S,
            "v_lift": LIFT_SPEED_M_S,
            "max_lead": MAX_HEIGHT_LEAD_M,
            "excess_to_accel": EXCESS_FORCE_TO_ACCEL,
            "mu": mu,
            "friction_model": float(friction_compensation == "model"),
            "friction_measured": float(friction_compensation == "measured"),
            "speed_eps": FRICTION_SPEED_EPS_M_S,
            "v_far": APPROACH_FAR_SPEED_M_S,
            "h_slow": APPROACH_SLOW_HEIGHT_M,
            "h_far": APPROACH_FAR_HEIGHT_M,
            "h_pre": PRE_CONTACT_HEIGHT_M,
            "ready_axis": READY_AXIS_ERROR,
            "ready_dist": READY_DISTANCE_M,
        },
        "touchdown": touchdown.values(),
        "surface": surface.values(),
    }
