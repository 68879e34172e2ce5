"""The admittance controller's ``info``: the same keys on every tick, hold and safe ticks too.

Every ``ControlOutput.info`` of :class:`~kdtransfer.control.admittance.controller.
AdmittanceController` has exactly the keys of :data:`INFO_KEYS`; a key that does not apply to
a tick holds its not-applicable value (NaN, None, ``"hold"``, False) from :func:`blank_info`;
the two surface keys are on every tick, hold ticks too (:func:`surface_info`).
"""

from __future__ import annotations

import math
from typing import Any

from kdtransfer.interface.messages import ControlFlag

# every ``info`` of every tick has exactly these keys (NaN / None where not applicable)
INFO_KEYS = (
    "phase",  # ContactPhase
    "stage",  # "pre_contact", "approach", "contact", "lift", "timeout", "hold"
    "reason",  # why the tick is not OK ("" when it is)
    "f_ref",  # N, the force reference (NaN on a hold tick)
    "f_max",  # N, ceiling of the force reference
    "f_bias",  # N, the tared sensor bias
    "f_hold",  # N, force still being unloaded by the safe output
    "force_error",  # N, f_ref − tared force in contact (0 out of contact, NaN on hold)
    "path_error",  # m, in-plane distance tip–setpoint (NaN without a setpoint or state)
    "v_normal",  # m/s, commanded tip speed along n̂ (+ away)
    "v_plane",  # (vx, vy), m/s, commanded in-plane tip velocity (NaN on hold)
    "tip_speed",  # m/s, norm of the commanded tip velocity (NaN on hold)
    "clipped",  # the final joint clip changed the QP's q̇
    "limited",  # a Cartesian limit (speed, acceleration, error saturation) was active
    "solver",  # qpsolvers backend
    "build_us",  # µs, problem build (NaN on hold)
    "solve_us",  # µs, IK solve (NaN on hold)
    "tick_us",  # µs, whole tick
    "tip",  # [x, y, h] of the tip in the told surface frame, m (NaNs without a state)
    "flags",  # ControlFlag, as in ControlOutput.flags
    "surface_height",  # m, the contact height estimate above the told plane (NaN: none yet)
    "surface_slope",  # (g_x, g_y), the slope estimate, told frame (surface_estimate)
)


def blank_info(solver: str) -> dict[str, Any]:
    """An ``info`` with every key of :data:`INFO_KEYS` at its not-applicable value."""
    nan = math.nan
    return {
        "phase": None,
        "stage": "hold",
        "reason": "",
        "f_ref": nan,
        "f_max": nan,
        "f_bias": nan,
        "f_hold": nan,
        "force_error": nan,
        "path_error": nan,
        "v_normal": nan,
        "v_plane": (nan, nan),
        "tip_speed": nan,
        "clipped": False,
        "limited": False,
        "solver": solver,
        "build_us": nan,
        "solve_us": nan,
        "tick_us": nan,
        "tip": [nan, nan, nan],
        "flags": ControlFlag.NONE,
        "surface_height": nan,
        "surface_slope": (nan, nan),
    }


def surface_info(contact_height: float | None, slope: tuple[float, float]) -> dict[str, Any]:
    """The surface keys: the phase machine's ``contact_height`` (m above the told plane, NaN
    while it has none) and the slope estimate (g_x, g_y) (told frame, m/m)."""
    return {
        "surface_height": math.nan if contact_height is None else contact_height,
        "surface_slope": slope,
    }
