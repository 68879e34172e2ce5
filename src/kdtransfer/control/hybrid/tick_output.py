"""Names for the tick kernel's output vector and the keys of every tick's ``info``.

The kernel writes one flat vector per tick (:data:`~.kernel.graph.TICK_OUTPUT`: checks,
closed-form flag, tip position, force command, reference measures, overspeed flag, then the
contact laws' next state :data:`~kdtransfer.control.shared.contact_laws.STATE`).
:data:`OUT` gives each entry's index by name, so the controller reads ``vals[OUT.closed_form]``
instead of unpacking positions by hand, and :data:`STATE_AT` is where the next state starts.
:func:`solved_info` builds a solved tick's ``info`` from a template with every key (a fresh
dict each tick: a caller may keep or edit it).
"""

from __future__ import annotations

import time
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


_NAN = float("nan")
# info of a solved tick before this tick's values: every key, in order (copying it and setting
# the values is cheaper than a 22-key dict literal)
_SOLVED: dict[str, Any] = dict.fromkeys(INFO_KEYS, _NAN)
_SOLVED.update(braking=False, reason="")
_CLOSED = _SOLVED | {
    "iterations": 0,
    "solve_us": 0.0,
    "qp_status": CLOSED_FORM,
    "relaxed": False,
    "joint_slack": 0.0,
}  # a tick the kernel's closed form solved
_F_REF, _X, _Y, _Z = OUT.f_ref, OUT.x_s, OUT.y_s, OUT.z_s
_HEIGHT, _HAS_HEIGHT, _GX, _GY = OUT.contact_height, OUT.has_contact_height, OUT.gx, OUT.gy
_clock = time.perf_counter


def solved_info(
    vals: list[float],
    phase: ContactPhase,
    f_cmd: float,
    f_meas: float | None,
    qp_force: float,
    sol: QPSolution | None,
    relaxed: bool,
    slack: float,
    active: list[float],
    times: tuple[float, float, float, float],
    force_bias: float,
) -> dict[str, Any]:
    """The ``info`` of a tick that reached the QP (the keys of :data:`INFO_KEYS`, in order).

    ``vals``: the kernel's tick output as a list (:data:`OUT`: f_ref, tip, surface estimate);
    ``f_meas``: the tared measured force in contact, N (None in free space: force error 0);
    ``sol``: the backend's solution (None: the closed form, 0 iterations, not relaxed);
    ``times``: perf_counter stamps (s) at the start, after dynamics, kernel and solve; the
    end is stamped here. The durations are reported in µs."""
    if sol is None:
        info = _CLOSED.copy()
    else:
        info = _SOLVED.copy()
        info["iterations"] = sol.iterations
        info["solve_us"] = sol.solve_us
        info["qp_status"] = sol.status
        info["relaxed"] = relaxed
        info["joint_slack"] = slack
    f_ref = vals[_F_REF]
    info["phase"] = phase
    info["f_ref"] = f_ref
    info["f_cmd"] = f_cmd
    info["force_error"] = 0.0 if f_meas is None else f_ref - f_meas
    info["qp_force"] = qp_force
    info["active_limits"] = {
        "joint": active[0],
        "torque": active[1],
        "torque_rate": active[2],
        "force_cap": active[3],
    }
    t_start, t_dyn, t_build, t_solve = times
    t_end = _clock()
    info["dynamics_us"] = (t_dyn - t_start) * 1e6
    info["build_us"] = (t_build - t_dyn) * 1e6
    info["tick_us"] = (t_end - t_start) * 1e6
    info["safety_us"] = (t_end - t_solve) * 1e6
    info["tip"] = [vals[_X], vals[_Y], vals[_Z]]
    info["force_bias"] = force_bias
    info["surface_height"] = vals[_HEIGHT] if vals[_HAS_HEIGHT] > 0.5 else _NAN
    info["surface_slope"] = (vals[_GX], vals[_GY])
    return info
