"""Names for the tick kernel's output vector and the keys of every tick's ``info``.

The kernel writes one flat vector per tick (:data:`~.kernel.graph.TICK_OUTPUT`: checks,
closed-form flag, tip position, force command, reference measures, overspeed flag, then the
contact laws' next state :data:`~kdtransfer.control.shared.contact_laws.STATE`).
:data:`OUT` gives each entry's index by name, so the controller reads ``vals[OUT.closed_form]``
instead of unpacking positions by hand, and :data:`STATE_AT` is where the next state starts.
"""

from __future__ import annotations

from types import SimpleNamespace

from kdtransfer.control.hybrid.kernel.graph import ACTIVE_LIMITS, TICK_OUTPUT
from kdtransfer.control.shared.contact_laws import STATE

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
)
"""The keys of every tick's ``info`` (NaN, "" or None where a value does not apply)."""
