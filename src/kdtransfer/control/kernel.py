"""The hybrid controller's per-tick arithmetic as two compiled CasADi functions.

Everything the tick computes between Pinocchio's dynamics and ProxSuite's solve — input value
checks, the tip quantities in the surface frame, the contact-phase machine, the force PI, the
height target and friction model (:mod:`.tick_logic`), every task row, the dynamics equality,
every bound — is one CasADi graph, written by the tasks and limits themselves (their
``expressions``), generated to C and compiled once per machine (:mod:`.codegen`). At run time
the controller calls, through CasADi's zero-copy ``Function.buffer`` interface:

1. ``tick(P, *pin) → tick, H, g, Aᵀ, b, lb, ub, x``: ``tick`` = [state_ok, setpoint_ok,
   closed_form, p_s (3), u, the reference's distance, speed and acceleration, the overspeed
   flag, next state of the laws (:data:`~.tick_logic.STATE`)]
   (:data:`TICK_OUTPUT`); the QP data are written straight into the QP buffers; ``x`` is the
   QP's solution in closed form (:mod:`.closed_form`), valid where ``closed_form`` is 1 (no
   joint-acceleration or torque bound active), else ProxSuite solves the QP;
2. ``output(x, lb, ub, τ̄) → τ, x_ok, active``: τ = clip(round(x_τ, 1e-9 N·m), lb_τ, ub_τ),
   x_ok = x finite, active = how many joint-acceleration, torque (at ±τ̄) and torque-rate bounds
   the solution sits on, and whether the force is at its cap (:data:`ACTIVE_LIMITS`)

``P`` is the flat parameter vector (:class:`~.parameters.ParameterLayout`); ``pin`` are
Pinocchio's own arrays after ``computeAllTerms`` (``data.M``, ``data.nle``, ``data.J``, the tip
joint's placement, velocity and acceleration; see :mod:`.symbols`), read in place: the tick
makes one Pinocchio call and copies nothing out of it.

The QP (x = [q̈, τ, f_n], see :mod:`.hybrid`)::

    H = blkdiag(Jtᵀ W Jt + (w_p + ε) I, ε I, w_f + ε),   g = [−Jtᵀ W r − w_p q̈*_p ; 0 ; −w_f f*]
    A = [M, −I, −J_c],   b = −h + J_s,xᵀ f_t,x + J_s,yᵀ f_t,y,
    J_c = (n̂(g) − μ̂ t̂(g, û))ᵀ J_s

with Jt = S J the stacked tip-task rows, r = a* − S J̇v, W their weights, J_s the surface-frame
linear Jacobian (rows x, y, n), n̂(g) the estimated surface normal and t̂(g, û) its tangent
above the reference direction û (:mod:`.surface_law`; n̂ = ẑ and t̂ = û on the told plane).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from kdtransfer.control.closed_form import closed_form_solution
from kdtransfer.control.codegen import compile_functions
from kdtransfer.control.limits.joint_limits import SPEED_MARGIN
from kdtransfer.control.parameters import ParameterLayout, Shape
from kdtransfer.control.surface_law import (
    SURFACE_SETTINGS,
    acted_slope,
    reference_map,
    slope_step,
    tangent,
    unit_normal,
)
from kdtransfer.control.symbols import (
    TickSymbols,
    frame_parameters,
    pinocchio_inputs,
    tick_parameter_spec,
)
from kdtransfer.control.tick_logic import (
    MOTION_SETTINGS,
    PHASE_SETTINGS,
    PI_SETTINGS,
    STATE,
    force_pi_step,
    height_target,
    in_contact,
    phase_step,
)

INPUT_PARAMETERS: dict[str, int | Shape] = {
    "force": 1,  # measured normal force, N
    "tangential": 2,  # measured tangential force (surface x, y), N
    "has_tangential": 1,  # 1 when the state carries a tangential force
    "sp_force": 1,  # requested normal force of the setpoint, N
}
QP_PARAMETERS: dict[str, int | Shape] = {
    "eps": 1,  # regularisation ε on the whole decision vector
    "mu_u": 2,  # μ̂ û of the friction model (surface x, y)
    "f_t": 2,  # measured tangential force used as a known disturbance, N
}
TORQUE_DECIMALS = 9  # τ is rounded to 1e-9 N·m before the clip (bit-reproducible runs)
ACTIVE_TOL = 1e-7  # a bound is active when the solution is this close to it (rad/s², N·m, N)
OVERSPEED_FACTOR = 1.05  # joint speed / its limit above which the tick goes to the braking hold
ACTIVE_LIMITS = ("joint", "torque", "torque_rate", "force_cap")  # the output's ``active``
TICK_OUTPUT = (
    "state_ok",
    "setpoint_ok",
    "closed_form",
    "x_s",
    "y_s",
    "z_s",
    "u",
    "ref_distance",  # m, in-plane distance from the tip to the reference
    "ref_speed",  # m/s, |v_ref| as given
    "ref_accel",  # m/s², |a_ref| as given
    "overspeed",  # 1: some |v_i| > OVERSPEED_FACTOR × its speed limit (the safe hold brakes)
    *STATE,
)


@dataclass(frozen=True)
class KernelParts:
    """The objects whose expressions make the kernel, by role. Only their types and
    declarations (parameter names and shapes) shape the graph, not their values."""

    checker: object
    plane: object
    normal: object
    axis: object
    posture: object
    force: object
    force_limit: object
    joint_limit: object
    torque_limit: object

    @property
    def tip_tasks(self) -> tuple[str, ...]:
        return ("plane", "normal", "axis")

    def specs(self, nv: int) -> dict[str, Mapping[str, int | Shape]]:
        out: dict[str, Mapping[str, int | Shape]] = {
            "tick": tick_parameter_spec(nv),
            "input": INPUT_PARAMETERS,
            "qp": QP_PARAMETERS,
            "checker": {k: nv for k in self.checker.bounds},  # type: ignore[attr-defined]
            "state": dict.fromkeys(STATE, 1),
            "phases": dict.fromkeys(PHASE_SETTINGS, 1),
            "pi": dict.fromkeys(PI_SETTINGS, 1),
            "motion": dict.fromkeys(MOTION_SETTINGS, 1),
            "surface": dict.fromkeys(SURFACE_SETTINGS, 1),
        }
        for role in (
            "plane",
            "normal",
            "axis",
            "posture",
            "force",
            "force_limit",
            "joint_limit",
            "torque_limit",
        ):
            out[role] = getattr(self, role).spec
        return out

    def signature(self, nv: int) -> tuple:
        specs = self.specs(nv)
        kinds = tuple(type(getattr(self, r)).__name__ for r in specs if hasattr(self, r))
        return nv, kinds, tuple((r, tuple(sorted(s.items()))) for r, s in specs.items())


class BoundFunction:
    """A CasADi function bound once to NumPy arrays (CasADi's ``Function.buffer``): every
    ``call()`` reads the argument arrays and writes the result arrays in place, with no
    conversion or allocation. The arrays must be C-contiguous float64 and stay alive (they
    are kept here); a matrix argument is passed as the C-contiguous view of its column-major
    memory (its transpose)."""

    def __init__(self, fn: ca.Function, args: Sequence[Any], results: Sequence[Any]) -> None:
        buf, self.call = fn.buffer()
        for i, a in enumerate(args):
            buf.set_arg(i, memoryview(a))  # type: ignore[call-arg]
        for i, a in enumerate(results):
            buf.set_res(i, memoryview(a))  # type: ignore[call-arg]
        self._keep = (buf, list(args), list(results))


def layout_for(parts: KernelParts, nv: int) -> ParameterLayout:
    layout = ParameterLayout()
    for role, spec in parts.specs(nv).items():
        layout.add_all(role, spec)
    return layout


def _graph(parts: KernelParts, nv: int) -> tuple[ParameterLayout, list[ca.Function]]:
    layout = layout_for(parts, nv)
    P = ca.SX.sym("P", layout.size)
    sym = layout.symbols(P)

    def group(role: str) -> dict[str, ca.SX]:
        return layout.scoped(sym, role)  # type: ignore[return-value]

    s = TickSymbols.create(nv, group("tick"))
    inputs = group("input")
    plane_p = group("plane")
    state_ok, setpoint_ok = parts.checker.expressions(  # type: ignore[attr-defined]
        s.q, s.v, inputs, plane_p, group("checker")
    )

    # this tick's decisions: contact phase, force PI, height target, friction
    st, ph_s, pi_s, mo = group("state"), group("phases"), group("pi"), group("motion")
    dt = ph_s["dt"]
    fl = group("force_limit")
    f_des = ca.fmin(inputs["sp_force"], fl["cap"])
    height = s.p_s[2]
    # the surface estimate (:mod:`.surface_law`): slope g, normal n̂(g), measured force along it
    su = group("surface")
    has_tan = inputs["has_tangential"]
    f_vec = ca.vertcat(inputs["tangential"] * ca.if_else(has_tan > 0.5, 1.0, 0.0), inputs["force"])
    g = ca.vertcat(st["gx"], st["gy"])
    g_act = acted_slope(g, su)
    n_s = unit_normal(g_act)
    projected = ca.logic_and(su["project_force"] > 0.5, has_tan > 0.5)
    f_meas = ca.if_else(projected, ca.dot(n_s, f_vec), inputs["force"])
    v_xy = s.v_s[:2]
    new = phase_step(st, f_des, f_meas, height, ph_s, ca.dot(g_act, v_xy) * dt)
    contact = in_contact(new["phase"])
    pressing = ca.logic_and(contact, f_meas > ph_s["contact_floor"])
    steady = ca.fabs(new["f_ref"] - st["f_ref"]) <= su["steady_force_rate"] * dt
    pressing = ca.logic_and(pressing, steady)  # a changing force changes the indentation
    g_next = slope_step(g, s.v_s, f_vec, pressing, has_tan, su, dt)
    g_act = acted_slope(g_next, su)  # what the tasks and the dynamics act on
    n_s = unit_normal(g_act)
    u, integral = force_pi_step(st["integral"], new["f_ref"], f_meas, contact, pi_s, dt)
    lift_height = ca.if_else(new["has_contact_height"] > 0.5, new["contact_height"], 0.0)
    lift_height = lift_height + ph_s["hover"]
    plane_p["integral"] = ca.vertcat(st["ix"], st["iy"])
    # the reference lies on the estimated plane through the told origin (surface_law)
    on_plane = reference_map(n_s, su)
    for key in ("p_ref", "v_ref", "a_ref"):
        plane_p[key] = ca.mtimes(on_plane, plane_p[key])
    axis_p: dict[str, Any] = group("axis")
    axis_p["normal"] = ca.mtimes(s.R_s, n_s)  # the pen-axis task's target: −n̂(g), world
    axis_error = ca.norm_2(parts.axis.error_expression(s, axis_p))  # type: ignore[attr-defined]
    plane_error = ca.norm_2(parts.plane.error_expression(s, plane_p))  # type: ignore[attr-defined]
    ready = ca.logic_and(axis_error <= mo["ready_axis"], plane_error <= mo["ready_dist"])
    free, z_ref, zdot_ref = height_target(
        new["phase"], height, st["z_target"], st["free"], lift_height, mo, dt, ready
    )
    i_xy = parts.plane.integral_next(s, plane_p, dt)  # type: ignore[attr-defined]
    new.update(integral=integral, z_target=z_ref, free=free, ix=i_xy[0], iy=i_xy[1])
    new.update(gx=g_next[0], gy=g_next[1])
    state_next = ca.vertcat(*(new[k] for k in STATE))

    # the decisions replace the corresponding task, limit and friction parameters
    normal_p: dict[str, Any] = group("normal")
    # in contact: follow the estimated surface's rise under the sliding pen, ż = g·v_xy
    zdot_ref = ca.if_else(free, zdot_ref, su["feed_forward"] * ca.dot(g_act, v_xy))
    normal_p.update(position=free, velocity=0.0, z_ref=z_ref, zdot_ref=zdot_ref)
    normal_p["a_bias"] = ca.if_else(ca.logic_and(contact, u < 0.0), mo["excess_to_accel"] * -u, 0.0)
    force = group("force")
    force["f_target"] = ca.if_else(contact, ca.fmax(u, 0.0), 0.0)
    qp = group("qp")
    v_ref = plane_p["v_ref"]
    model_on = ca.if_else(ca.logic_and(contact, mo["friction_model"] > 0.5), 1.0, 0.0)
    qp["mu_u"] = v_ref * (model_on * mo["mu"] / ca.fmax(ca.norm_2(v_ref), mo["speed_eps"]))
    measured_on = ca.logic_and(
        ca.logic_and(contact, mo["friction_measured"] > 0.5), inputs["has_tangential"] > 0.5
    )
    qp["f_t"] = inputs["tangential"] * ca.if_else(measured_on, 1.0, 0.0)
    roles = {"normal": normal_p, "plane": plane_p, "axis": axis_p}

    # stacked tip tasks: Jt = S J, r = a* − S J̇v, per-row weights
    rows_S, rows_r, rows_w = [], [], []
    for role in parts.tip_tasks:
        task, p = getattr(parts, role), roles.get(role) or group(role)
        S, a_star = task.expressions(s, p)
        rows_S.append(S)
        rows_r.append(a_star - ca.mtimes(S, s.drift))
        rows_w.append(ca.repmat(p["weight"], task.rows, 1))
    S_all, r, w = ca.vertcat(*rows_S), ca.vertcat(*rows_r), ca.vertcat(*rows_w)
    Jt = ca.mtimes(S_all, s.J)
    JtW = Jt * ca.repmat(w, 1, nv)
    post = group("posture")
    w_p = post["weight"]
    eps = qp["eps"]
    eye = ca.SX.eye(nv)
    H_qq = ca.mtimes(JtW.T, Jt) + (w_p + eps) * eye
    w_f = force["weight"]
    H = ca.diagcat(H_qq, eps * eye, w_f + eps)
    qdd_post = parts.posture.desired_expression(s, post)  # type: ignore[attr-defined]
    g_q = -ca.mtimes(JtW.T, r) - w_p * qdd_post
    g = ca.vertcat(g_q, ca.SX.zeros(nv), -w_f * force["f_target"])

    # dynamics: M q̈ − τ − J_cᵀ f_n = −h + J_tᵀ f_t
    Js = s.J_s
    mu_u, f_t = qp["mu_u"], qp["f_t"]
    # the force variable acts along n̂(g); friction μ̂ f_n against the reference velocity, along
    # the estimated surface's tangent t̂ above it (|mu_u| = μ̂ on a sliding reference)
    t_s = tangent(g_act, v_ref / ca.fmax(ca.norm_2(v_ref), 1e-12))
    j_c = ca.mtimes((n_s - ca.norm_2(mu_u) * t_s).T, Js)
    A = ca.horzcat(s.M, -eye, -j_c.T)
    b = -s.h + Js[0, :].T * f_t[0] + Js[1, :].T * f_t[1]

    # bounds
    qdd_lo, qdd_hi = parts.joint_limit.expressions(s.q, s.v, group("joint_limit"))  # type: ignore[attr-defined]
    tau_lo, tau_hi = parts.torque_limit.expressions(group("torque_limit"))  # type: ignore[attr-defined]
    f_lo, f_hi = parts.force_limit.expressions(fl, contact)  # type: ignore[attr-defined]
    lb = ca.vertcat(qdd_lo, tau_lo, f_lo)
    ub = ca.vertcat(qdd_hi, tau_hi, f_hi)
    x_closed, closed_ok = closed_form_solution(
        H_qq, g_q, w_f + eps, -w_f * force["f_target"], s.M, j_c, b, eps, lb, ub
    )
    ref_speed, ref_accel = ca.norm_2(plane_p["v_ref"]), ca.norm_2(plane_p["a_ref"])
    v_max = group("joint_limit")["v_max"]
    overspeed = ca.mmax(ca.fabs(s.v) - (OVERSPEED_FACTOR / SPEED_MARGIN) * v_max) > 0.0
    tick_out = ca.vertcat(
        state_ok,
        setpoint_ok,
        closed_ok,
        s.p_s,
        u,
        plane_error,
        ref_speed,
        ref_accel,
        overspeed,
        state_next,
    )

    # outputs are written into dense NumPy buffers: no structural zeros may be left out
    H, g, A, b, lb, ub, tick_out, x_closed = (
        ca.densify(e) for e in (H, g, A, b, lb, ub, tick_out, x_closed)
    )
    args = [P, *s.inputs]
    names = ["P", "M", "h", "J_world", "oR_j", "op_j", "v_j", "a_j"]
    tick_fn = ca.Function(
        "kd_tick",
        args,
        [tick_out, H, g, A.T, b, lb, ub, x_closed],
        names,
        ["tick", "H", "g", "At", "b", "lb", "ub", "x"],
    )

    n = 2 * nv + 1
    x, xl, xu = ca.SX.sym("x", n), ca.SX.sym("lb", n), ca.SX.sym("ub", n)
    scale = 10.0**TORQUE_DECIMALS
    tau = ca.floor(x[nv : 2 * nv] * scale + 0.5) / scale
    tau = ca.fmin(ca.fmax(tau, xl[nv : 2 * nv]), xu[nv : 2 * nv])
    x_ok = ca.mmin(ca.fabs(x) <= 1e300)  # false for NaN and ±inf
    # active limits: counts of bounds the solution sits on (within ACTIVE_TOL)
    tau_max = ca.SX.sym("tau_max", nv)
    at_lo = x <= xl + ACTIVE_TOL
    at_hi = x >= xu - ACTIVE_TOL
    on_box = ca.logic_or(at_lo, at_hi)
    qdd_active = ca.sum1(on_box[:nv])
    tau_x = x[nv : 2 * nv]
    at_peak = ca.fabs(tau_x) >= tau_max - ACTIVE_TOL
    torque_active = ca.sum1(ca.logic_and(on_box[nv : 2 * nv], at_peak))
    rate_active = ca.sum1(ca.logic_and(on_box[nv : 2 * nv], ca.logic_not(at_peak)))
    f = 2 * nv
    cap_active = ca.logic_and(at_hi[f], xu[f] > 0.0)
    active = ca.vertcat(qdd_active, torque_active, rate_active, cap_active)
    tau, x_ok, active = ca.densify(tau), ca.densify(x_ok), ca.densify(active)
    out_fn = ca.Function(
        "kd_output",
        [x, xl, xu, tau_max],
        [tau, x_ok, active],
        ["x", "lb", "ub", "tau_max"],
        ["tau", "ok", "active"],
    )
    return layout, [tick_fn, out_fn]


_CACHE: dict[tuple, tuple[ParameterLayout, list[ca.Function]]] = {}


def tick_functions(parts: KernelParts, nv: int) -> tuple[ParameterLayout, Sequence[ca.Function]]:
    """(layout, [tick, output]) for controllers made of parts like ``parts``.
    Built and compiled once per process and part structure (cached), whatever the values."""
    key = parts.signature(nv)
    hit = _CACHE.get(key)
    if hit is None:
        layout, functions = _graph(parts, nv)
        hit = _CACHE[key] = (layout, compile_functions(f"kdtransfer_tick_nv{nv}", functions))
    return hit


def interpreted_functions(parts: KernelParts, nv: int) -> tuple[ParameterLayout, list[ca.Function]]:
    """The same functions, not compiled (for tests that compare both)."""
    return _graph(parts, nv)


def evaluate_tip_task(task, robot, q, v, surface) -> dict[str, np.ndarray]:
    """A tip task's selection S, Jacobian S J, drift S J̇v, desired a* and error at (q, v),
    evaluated numerically from the same expressions the kernel compiles (diagnostics, tests).

    ``task`` is a :class:`~kdtransfer.control.tasks.TipTask` with its current parameter values,
    ``robot`` a :class:`~kdtransfer.robot.RobotModel`, ``surface`` a ``SurfaceFrame``.
    """
    import pinocchio as pin

    nv = robot.nv
    spec = tick_parameter_spec(nv)
    layout = ParameterLayout()
    layout.add_all("tick", spec)
    layout.add_all("task", task.spec)
    P = ca.SX.sym("P", layout.size)
    sym = layout.symbols(P)
    s = TickSymbols.create(nv, layout.scoped(sym, "tick"))  # type: ignore[arg-type]
    p = layout.scoped(sym, "task")
    S, a_star = task.expressions(s, p)  # type: ignore[arg-type]
    outs = [ca.densify(e) for e in (S, ca.mtimes(S, s.J), ca.mtimes(S, s.drift), a_star)]
    outs.append(ca.densify(task.error_expression(s, p)))  # type: ignore[arg-type]
    fn = ca.Function("probe", [P, *s.inputs], outs)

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
    res = fn(buf, *pin_arrays)
    S_num, jac, drift, desired, error = (np.asarray(r) for r in res)
    return {
        "selection": S_num,
        "jacobian": jac,
        "drift": drift.ravel(),
        "desired": desired.ravel(),
        "error": error.ravel(),
    }
