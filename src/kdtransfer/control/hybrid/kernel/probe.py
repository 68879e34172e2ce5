"""One task evaluated numerically at a state, from the expressions the kernel compiles.

For diagnostics and tests (a user task's Jacobian checked against finite differences):
:func:`evaluate_task` builds a small CasADi function of exactly the task's ``expressions`` and
``error_expression`` and evaluates it after one ``pin.computeAllTerms`` at (q, v). Tip tasks
give A = S J (joint space) and b = a* − S J̇v; joint tasks A and b as written. Contact-law
decisions the task reads (``s.decisions``) are given by ``decisions`` (default: free space,
zero targets).
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np
import pinocchio as pin

from kdtransfer.control.contracts.parameters import ParameterLayout
from kdtransfer.control.contracts.task import Task
from kdtransfer.control.hybrid.kernel.symbols import (
    TickSymbols,
    frame_parameters,
    pinocchio_inputs,
    tick_parameter_spec,
)
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel

DECISIONS: dict[str, float | FloatArray] = {
    "contact": 0.0,
    "free": 1.0,
    "z_ref": 0.0,
    "zdot_ref": 0.0,
    "a_bias": 0.0,
    "wrench": np.zeros(6),  # no wrench measured: a wrench task's rows only damp
    "wrench_measured": np.zeros(6),
}


def evaluate_task(
    task: Task,
    robot: RobotModel,
    q: FloatArray,
    v: FloatArray,
    surface: SurfaceFrame,
    decisions: Mapping[str, float | FloatArray] | None = None,
) -> dict[str, FloatArray]:
    """{"selection": A as returned (S for tip tasks), "jacobian": the joint-space A (S J for
    tip tasks), "drift": S J̇v (zeros for joint tasks), "desired": b as returned (a* or q̈*),
    "error": the task error} at (q, v) with the task's current parameter values."""
    nv = robot.nv
    layout = ParameterLayout()
    layout.add_all("tick", tick_parameter_spec(nv))
    layout.add_all("task", task.spec)
    given = {**DECISIONS, "f_target": 0.0, "integral": np.zeros(2), **(decisions or {})}
    dec_syms = {k: ca.SX.sym(k, int(np.size(val))) for k, val in given.items()}
    P = ca.SX.sym("P", layout.size)
    sym = layout.symbols(P)
    s = TickSymbols.create(nv, layout.scoped(sym, "tick"))
    s.decisions.update(dec_syms)
    p = layout.scoped(sym, "task")
    A, b = task.expressions(s, p)
    A, b = ca.SX(A), ca.SX(b)
    if task.space == "tip":
        jac, drift = ca.mtimes(A, s.J), ca.mtimes(A, s.drift)
    else:
        jac, drift = A, ca.SX.zeros(A.shape[0])
    outs = [ca.densify(e) for e in (A, jac, drift, b, ca.SX(task.error_expression(s, p)))]
    fn = ca.Function("probe", [P, *s.inputs, *dec_syms.values()], outs)

    model, data = robot.model, robot.model.createData()
    q, v = np.asarray(q, float), np.asarray(v, float)
    pin.computeAllTerms(model, data, q, v)
    buf = np.zeros(layout.size)
    views = layout.views(buf)
    tick = layout.scoped(views, "tick")
    tick["q"][...], tick["v"][...] = q, v
    R_f, t_f, mask = frame_parameters(model, robot.tip_frame_id)
    tick["R_f"][...], tick["t_f"][...], tick["support"][...] = R_f, t_f, mask
    tick["R_s"][...] = surface.rotation
    tick["origin"][...] = surface.origin
    for name, view in layout.scoped(views, "task").items():
        view[...] = task.values[name]
    pin_arrays = [
        a.T if a.ndim == 2 else a for a in pinocchio_inputs(model, data, robot.tip_frame_id)
    ]
    res = fn(buf, *pin_arrays, *(np.atleast_1d(np.asarray(x, float)) for x in given.values()))
    sel, jac_n, drift_n, desired, error = (np.asarray(r) for r in res)
    return {
        "selection": sel,
        "jacobian": jac_n,
        "drift": drift_n.ravel(),
        "desired": desired.ravel(),
        "error": error.ravel(),
    }
