"""Names for the tick kernel's output vector and the keys of every tick's ``info``.

The kernel writes one flat vector per tick (:data:`~.kernel.graph.TICK_OUTPUT`: checks,
closed-form flag, tip position, force command, reference measures, overspeed flag, then the
contact laws' next state :data:`~kdtransfer.control.shared.contact_laws.STATE`).
:data:`OUT` gives each entry's index by name, so the controller reads ``vals[OUT.closed_form]``
instead of unpacking positions by hand, and :data:`STATE_AT` is where the next state starts.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from kdtransfer.control.hybrid.kernel.graph import TICK_OUTPUT
from kdtransfer.control.hybrid.kernel.output_function import ACTIVE_LIMITS
from kdtransfer.control.hybrid.solvers.base import QPSolution
from kdtransfer.control.shared.contact_laws import STATE
from kdtransfer.interface.messages import ContactPhase

OUT = SimpleNamespace(**{name: i for i, name in enumerate(TICK_OUTPUT)})
"""Index of each tick-output entry by name (``OUT.u``, ``OUT.phase``, …)."""
STATE_AT = TICK_OUTPUT.index(STATE[0])
STATE_INDEX = SimpleNamespace(**{name: i for i, name in enumerate(STATE)})
"""Index of each law-state entry within the state slice (``STATE_INDEX.integral``, …)."""
assert ACTIVE_LIMITS == ("joint", "torque", "torque_rate", "force_cap")  # info's keys below

CLOSED_FORM = "closed form"  # info["qp_status"] of a tick solved by the kernel's closed form
INFO_KEYS = (
    "phase",
    "f_ref",
    "f_cmd",
    "force_error",
    "qp_force",
    "iterations",
    "solve_us",
    "qp_status",
    "relaxed",
    "joint_slack",
    "active_limits",
    "dynamics_us",
    "build_us",
    "tick_us",
    "safety_us",
    "tip",
    "force_bias",
    "braking",
    "reason",
    "f_hold",
    "surface_height",  # m, the contact height estimate above the told plane (NaN: none yet)
    "surface_slope",  # (g_x, g_y), the surface slope estimate in the told frame (surface_law)
)
"""The keys of every tick's ``info`` (NaN, "" or None where a value does not apply)."""


def solved_info(
    phase: ContactPhase,
    f_ref: float,
    f_cmd: float,
    force_error: float,
    qp_force: float,
    sol: QPSolution,
    relaxed: bool,
    slack: float,
    active: list[float],
    times: tuple[float, float, float, float, float],
    tip: list[float],
    force_bias: float,
    surface_height: float,
    surface_slope: tuple[float, float],
) -> dict[str, Any]:
    """The ``info`` of a tick that reached the QP (the keys of :data:`INFO_KEYS`, in order);
    ``times`` are perf_counter stamps at the start, after dynamics, kernel, solve and at the
    end (s); the durations are reported in µs."""
    t_start, t_dyn, t_build, t_solve, t_end = times
    return {
        "phase": phase,
        "f_ref": f_ref,
        "f_cmd": f_cmd,
        "force_error": force_error,
        "qp_force": qp_force,
        "iterations": sol.iterations,
        "solve_us": sol.solve_us,
        "qp_status": sol.status,
        "relaxed": relaxed,
        "joint_slack": slack,
        "active_limits": {
            "joint": active[0],
            "torque": active[1],
            "torque_rate": active[2],
            "force_cap": active[3],
        },
        "dynamics_us": (t_dyn - t_start) * 1e6,
        "build_us": (t_build - t_dyn) * 1e6,
        "tick_us": (t_end - t_start) * 1e6,
        "safety_us": (t_end - t_solve) * 1e6,
        "tip": tip,
        "force_bias": force_bias,
        "braking": False,
        "reason": "",
        "f_hold": float("nan"),
        "surface_height": surface_height,
        "surface_slope": surface_slope,
    }
