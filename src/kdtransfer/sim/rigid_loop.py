"""The closed loop of a controller and the Pinocchio plant of :mod:`kdtransfer.sim.rigid_plant`.

The same clocks as :func:`kdtransfer.sim.simulate` (``sim/runner.py``): the controller runs on
every 1 ms step; the reference is held at its first contact sample while the controller reports
APPROACH or RAMP_UP and runs from the tick it reports DRAW; after the reference ends the
setpoint force is 0 and the loop stops ``settle_time`` later, or once a lifting pen is
``lift_clearance`` above the plane; it stops at ``approach_timeout`` if the stroke never
started. On tick i the controller gets the state at t_i and the force of step i − 1; the log
holds the state and tip position at t_i and the contact force during step i.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kdtransfer.interface.messages import ContactPhase, RobotState, Setpoint
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.sim.result import NO_PHASE, PHASE_CODE, STATUS_CODE
from kdtransfer.sim.rigid_plant import RigidPlant
from kdtransfer.sim.runner import reference_grid
from kdtransfer.tracking.reference import Reference

HOLD_PHASES = (ContactPhase.APPROACH, ContactPhase.RAMP_UP)


def run_rigid(
    controller: Any,
    plant: RigidPlant,
    reference: Reference,
    frame: SurfaceFrame,
    approach_timeout: float = 3.0,
    settle_time: float = 0.2,
    lift_clearance: float = 0.005,
) -> dict[str, np.ndarray]:
    """Run ``controller`` on ``plant`` drawing ``reference`` (in the controller's ``frame``).

    Returns per-tick arrays: ``q``, ``v``, ``tau``, ``status``, ``flags``, ``phase`` (codes as
    in :mod:`kdtransfer.sim.result`), ``setpoint_p``, ``setpoint_v``, ``setpoint_force``,
    ``tip_xy`` (controller frame), ``height`` (above the plant's plane), ``contact_force``
    (normal, N) and ``contact_world`` (N, world).
    """
    dt = plant.dt
    positive = np.flatnonzero(reference.force > 0.0)
    t_hold = float(reference.t[int(positive[0]) if positive.size else 0])
    tab_p, tab_v, tab_a, tab_f, k_end = reference_grid(reference, t_hold, dt)
    n_max = math.ceil((approach_timeout + reference.t1 - t_hold + settle_time) / dt) + 2
    nv = plant.robot.nv
    log = {
        name: np.zeros((n_max, *shape))
        for name, shape in (
            ("q", (nv,)),
            ("v", (nv,)),
            ("tau", (nv,)),
            ("setpoint_p", (2,)),
            ("setpoint_v", (2,)),
            ("setpoint_force", ()),
            ("tip_xy", (2,)),
            ("height", ()),
            ("contact_force", ()),
            ("contact_world", (3,)),
        )
    }
    codes = {name: np.zeros(n_max, dtype=np.int64) for name in ("status", "flags", "phase")}
    rot, org = frame.rotation, frame.origin
    force, tan = 0.0, np.zeros(2)
    started, ended = False, False
    i_start, t_end = 0, math.inf
    n = n_max
    for i in range(n_max):
        t = i * dt
        row = min(i - i_start, k_end) if started else 0
        f_sp = 0.0 if started and row == k_end else float(tab_f[row])
        if started and row == k_end and not ended:
            ended, t_end = True, t
        sp = Setpoint(p=tab_p[row], v=tab_v[row], a=tab_a[row], force=f_sp, t=t)
        state = RobotState(q=plant.q.copy(), v=plant.v.copy(), force=force, tangential=tan, t=t)
        out = controller.step(state, sp)
        log["q"][i], log["v"][i], log["tau"][i] = plant.q, plant.v, out.tau
        plant.step(out.tau)
        force, tan = plant.measured(frame)
        p = plant.tip_position_at_step
        log["tip_xy"][i] = (rot.T @ (p - org))[:2]
        log["height"][i] = float((p - plant.surface.origin) @ plant.surface.normal)
        log["contact_force"][i] = plant.normal_force
        log["contact_world"][i] = plant.force_world
        log["setpoint_p"][i], log["setpoint_v"][i], log["setpoint_force"][i] = sp.p, sp.v, f_sp
        ph = getattr(controller, "phase", None)
        codes["status"][i] = STATUS_CODE[out.status]
        codes["flags"][i] = int(out.flags)
        codes["phase"][i] = NO_PHASE if ph is None else PHASE_CODE[ph]
        if not started and ph not in HOLD_PHASES:
            started, i_start = True, i
        if ended and (
            t - t_end >= settle_time
            or (ph is ContactPhase.LIFT and log["height"][i] >= lift_clearance)
        ):
            n = i + 1
            break
        if not started and t >= approach_timeout:
            n = i + 1
            break
    return {k: a[:n] for k, a in (log | codes).items()}
