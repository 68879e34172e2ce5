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

The QP (x = [q̈, τ, f_n], see :mod:`..controller`)::

    H = blkdiag(Jtᵀ W Jt + (w_p + ε) I, ε I, w_f + ε),   g = [−Jtᵀ W r − w_p q̈*_p ; 0 ; −w_f f*]
    A = [M, −I, −J_c],   b = −h + J_s,xᵀ f_t,x + J_s,yᵀ f_t,y,
    J_c = (n̂(g) − μ̂ t̂(g, û))ᵀ J_s

with Jt the stacked rows of the tip tasks (S J, r = a* − S J̇v) and of the joint tasks (A,
r = q̈*), W their weights, w_p the summed weight of the identity joint tasks (the posture:
w_p q̈*_p their weighted sum), w_f f* the force tasks' weighted targets, J_s the surface-frame
linear Jacobian (rows x, y, n), n̂(g) the estimated surface normal and t̂(g, û) its tangent
above the reference direction û (:mod:`kdtransfer.control.shared.surface_law`; n̂ = ẑ and
t̂ = û on the told plane). Every limit of a block (q̈, τ, f_n) is intersected into lb, ub.

Friction of the sliding pen is handled one of two ways. By default
(``friction_compensation="model"``) Coulomb's law along the *reference* velocity is part of
the contact model: the surface pushes with f_n (n̂ − μ̂ û), û = v_ref/max(|v_ref|, ε), so
J_c = J_n − μ̂ ûᵀ J_t and f_t = 0; the QP knows friction grows with the force it asks for (so
under torque saturation it can lower both). Using the measured velocity for û would close a
high-gain positive velocity loop near stiction. With ``"measured"`` the state's tangential
force enters as a known disturbance f_t and J_c = J_n.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import casadi as ca

from kdtransfer.control.contracts.parameters import ParameterLayout, Shape
from kdtransfer.control.hybrid.kernel.assembly import intersect, total
from kdtransfer.control.hybrid.kernel.closed_form import closed_form_solution
from kdtransfer.control.hybrid.kernel.output_function import (
    output_function,
)
from kdtransfer.control.hybrid.kernel.symbols import (
    TickSymbols,
    tick_parameter_spec,
)
from kdtransfer.control.hybrid.kernel.task_set import TaskSet
from kdtransfer.control.hybrid.kernel.wrench_inputs import measured_wrench
from kdtransfer.control.hybrid.limits import ForceLimit, JointLimit
from kdtransfer.control.hybrid.limits.joint_limits import SPEED_MARGIN
from kdtransfer.control.hybrid.tasks import PenAxisTask, PlanePositionTask
from kdtransfer.control.shared.codegen import compile_functions
from kdtransfer.control.shared.contact_laws import (
    MOTION_SETTINGS,
    PHASE_SETTINGS,
    PI_SETTINGS,
    STATE,
    force_pi_step,
    height_target,
    in_contact,
    phase_step,
)
from kdtransfer.control.shared.surface_law import (
    SURFACE_SETTINGS,
    acted_slope,
    reference_map,
    slope_step,
    tangent,
    unit_normal,
)
from kdtransfer.control.shared.touchdown import (
    TOUCHDOWN_SETTINGS,
    landing_speed,
    ramp_up_rate,
)

INPUT_PARAMETERS: dict[str, int | Shape] = {
    "force": 1,  # measured normal force, N
    "tangential": 2,  # measured tangential force (surface x, y), N
    "has_tangential": 1,  # 1 when the state carries a tangential force
    "sp_force": 1,  # requested normal force of the setpoint, N
    "wrench": 6,  # measured wrench on the tool at the tip (world; N, N·m), RobotState.wrench
    "has_wrench": 1,  # 1 when the state carries a wrench
}
QP_PARAMETERS: dict[str, int | Shape] = {
    "eps": 1,  # regularisation ε on the whole decision vector
    "mu_u": 2,  # μ̂ û of the friction model (surface x, y)
    "f_t": 2,  # measured tangential force used as a known disturbance, N
}
OVERSPEED_FACTOR = 1.05  # joint speed / its limit above which the tick goes to the braking hold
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


FIXED_GROUPS: dict[str, Mapping[str, int | Shape]] = {
    "input": INPUT_PARAMETERS,
    "qp": QP_PARAMETERS,
    "state": dict.fromkeys(STATE, 1),
    "phases": dict.fromkeys(PHASE_SETTINGS, 1),
    "pi": dict.fromkeys(PI_SETTINGS, 1),
    "motion": dict.fromkeys(MOTION_SETTINGS, 1),
    "touchdown": dict.fromkeys(TOUCHDOWN_SETTINGS, 1),
    "surface": dict.fromkeys(SURFACE_SETTINGS, 1),
}


def layout_for(parts: TaskSet, nv: int) -> ParameterLayout:
    """The kernel's parameter vector: the tick's robot inputs, the inputs and law groups, the
    checker's bounds, then every task's and limit's declared parameters (``task0``, …)."""
    layout = ParameterLayout()
    layout.add_all("tick", tick_parameter_spec(nv))
    for group, spec in FIXED_GROUPS.items():
        layout.add_all(group, spec)
    layout.add_all("checker", {k: nv for k in parts.checker.bounds})
    for role, spec in parts.specs().items():
        layout.add_all(role, spec)
    return layout


def _graph(parts: TaskSet, nv: int) -> tuple[ParameterLayout, list[ca.Function]]:
    layout = layout_for(parts, nv)
    P = ca.SX.sym("P", layout.size)
    sym = layout.symbols(P)

    def group(role: str) -> dict[str, ca.SX]:
        return layout.scoped(sym, role)

    params = {role: group(role) for role, _ in parts.roles()}
    plane, axis = parts.first(PlanePositionTask), parts.first(PenAxisTask)
    plane_p, axis_p = params[parts.role_of(plane)], params[parts.role_of(axis)]
    jl_p = params[parts.role_of(parts.first(JointLimit))]
    fl = params[parts.role_of(parts.first(ForceLimit))]
    s = TickSymbols.create(nv, group("tick"))
    inputs = group("input")
    state_ok, setpoint_ok = parts.checker.expressions(s.q, s.v, inputs, plane_p, group("checker"))

    # this tick's decisions: contact phase, force PI, height target, friction
    st, ph_s, pi_s, mo = group("state"), group("phases"), group("pi"), group("motion")
    dt = ph_s["dt"]
    f_des = ca.fmin(inputs["sp_force"], fl["cap"])
    height = s.p_s[2]
    # the surface estimate (surface_law): slope g, normal n̂(g), measured force along it
    su = group("surface")
    has_tan = inputs["has_tangential"]
    f_vec = ca.vertcat(inputs["tangential"] * ca.if_else(has_tan > 0.5, 1.0, 0.0), inputs["force"])
    g = ca.vertcat(st["gx"], st["gy"])
    g_act = acted_slope(g, su)
    n_s = unit_normal(g_act)
    projected = ca.logic_and(su["project_force"] > 0.5, has_tan > 0.5)
    f_meas = ca.if_else(projected, ca.dot(n_s, f_vec), inputs["force"])
    v_xy = s.v_s[:2]
    td = group("touchdown")  # the touch-down law (:mod:`.touchdown`)
    new = phase_step(
        st, f_des, f_meas, height, ph_s,
        lambda f, g_, r: ramp_up_rate(f, g_, r, td), ca.dot(g_act, v_xy) * dt,
    )  # fmt: skip
    contact = in_contact(new["phase"])
    pressing = ca.logic_and(contact, f_meas > ph_s["contact_floor"])
    steady = ca.fabs(new["f_ref"] - st["f_ref"]) <= su["steady_force_rate"] * dt
    pressing = ca.logic_and(pressing, steady)  # a changing force changes the indentation
    g_next = slope_step(g, st["gw"], s.v_s, f_vec, pressing, has_tan, su, dt)
    g_act = acted_slope(g_next[:2], su)  # what the tasks and the dynamics act on
    n_s = unit_normal(g_act)
    u, integral = force_pi_step(st["integral"], new["f_ref"], f_meas, contact, pi_s, dt)
    lift_height = ca.if_else(new["has_contact_height"] > 0.5, new["contact_height"], 0.0)
    lift_height = lift_height + ph_s["hover"]
    decisions = s.decisions
    decisions["integral"] = ca.vertcat(st["ix"], st["iy"])
    # the reference lies on the estimated plane through the told origin (surface_law)
    on_plane = reference_map(n_s, su)
    # after a latched loss the stroke is over for this pen: it stops in the plane (its own
    # position as the reference) while it lifts, instead of running on along the path next to
    # a surface that may rise under it
    held = new["lost"] > 0.5
    here = {"p_ref": s.p_s[:2], "v_ref": ca.SX.zeros(2), "a_ref": ca.SX.zeros(2)}
    for key in ("p_ref", "v_ref", "a_ref"):
        plane_p[key] = ca.if_else(held, here[key], ca.mtimes(on_plane, plane_p[key]))
    axis_p["normal"] = ca.mtimes(s.R_s, n_s)  # the pen-axis task's target: −n̂(g), world
    axis_error = ca.norm_2(axis.error_expression(s, axis_p))
    plane_offset = plane.error_expression(s, plane_p)
    plane_error = ca.norm_2(plane_offset)  # the start gate: the tip above its first setpoint
    ready = ca.logic_and(axis_error <= mo["ready_axis"], plane_error <= mo["ready_dist"])
    # the touch-down law's landing speed near the believed plane
    mo_app = {**mo, "v_approach": landing_speed(height, f_des, mo["v_approach"], td)}
    free, z_ref, zdot_ref = height_target(
        new["phase"], height, st["z_target"], st["free"], lift_height, mo_app, dt, ready
    )
    i_xy = plane.integral_next(s, plane_p, dt)
    new.update(integral=integral, z_target=z_ref, free=free, ix=i_xy[0], iy=i_xy[1])
    new.update(gx=g_next[0], gy=g_next[1], gw=g_next[2])
    # in contact: follow the estimated surface's rise under the sliding pen, ż = g·v_xy
    zdot_ref = ca.if_else(free, zdot_ref, su["feed_forward"] * ca.dot(g_act, v_xy))
    state_next = ca.vertcat(*(new[k] for k in STATE))
    decisions.update(
        contact=contact,
        free=free,
        z_ref=z_ref,
        zdot_ref=zdot_ref,
        # excess force → a lift: in contact the PI's negative demand, out of contact (approach,
        # lift) a measured force above the cap (a surface the laws do not expect, e.g. a rising
        # untold one met while lifting)
        a_bias=ca.if_else(
            contact,
            ca.if_else(u < 0.0, mo["excess_to_accel"] * -u, 0.0),
            mo["excess_to_accel"] * ca.fmax(f_meas - fl["cap"], 0.0),
        ),
        f_target=ca.if_else(contact, ca.fmax(u, 0.0), 0.0),
        **measured_wrench(s, inputs, f_vec),
    )
    qp = group("qp")
    v_ref = plane_p["v_ref"]
    model_on = ca.if_else(ca.logic_and(contact, mo["friction_model"] > 0.5), 1.0, 0.0)
    qp["mu_u"] = v_ref * (model_on * mo["mu"] / ca.fmax(ca.norm_2(v_ref), mo["speed_eps"]))
    measured_on = ca.logic_and(
        ca.logic_and(contact, mo["friction_measured"] > 0.5), inputs["has_tangential"] > 0.5
    )
    qp["f_t"] = inputs["tangential"] * ca.if_else(measured_on, 1.0, 0.0)

    # the objective: tip rows S J q̈ = a* − S J̇v and joint rows A q̈ = q̈* stacked with their
    # weights; identity joint tasks add w I, force tasks w (f_n − f*)²
    rows_A, rows_r, rows_w = [], [], []
    identity_terms, force_terms = [], []
    for task in parts.tasks:
        p = params[parts.role_of(task)]
        A_k, b_k = task.expressions(s, p)
        if task.space == "tip":
            rows_A.append(ca.mtimes(A_k, s.J))
            rows_r.append(b_k - ca.mtimes(A_k, s.drift))
        elif task.space == "joint" and getattr(task, "identity", False):
            identity_terms.append((p["weight"], b_k))
            continue
        elif task.space == "joint":
            rows_A.append(A_k)
            rows_r.append(b_k)
        else:
            force_terms.append((p["weight"], b_k))
            continue
        rows_w.append(ca.repmat(p["weight"], task.rows, 1))
    eps = qp["eps"]
    eye = ca.SX.eye(nv)
    w_p = total([w for w, _ in identity_terms])
    if rows_A:
        Jt, r, w = ca.vertcat(*rows_A), ca.vertcat(*rows_r), ca.vertcat(*rows_w)
        JtW = Jt * ca.repmat(w, 1, nv)
        H_qq = ca.mtimes(JtW.T, Jt) + (w_p + eps) * eye
        g_q = -ca.mtimes(JtW.T, r)
    else:
        H_qq, g_q = (w_p + eps) * eye, ca.SX.zeros(nv)
    for w_k, qdd_k in identity_terms:
        g_q = g_q - w_k * qdd_k
    w_f = total([w for w, _ in force_terms])
    g_f = total([-w * f for w, f in force_terms])
    H = ca.diagcat(H_qq, eps * eye, w_f + eps)
    g = ca.vertcat(g_q, ca.SX.zeros(nv), g_f)

    # dynamics: M q̈ − τ − J_cᵀ f_n = −h + J_tᵀ f_t
    Js = s.J_s
    mu_u, f_t = qp["mu_u"], qp["f_t"]
    # the force variable acts along n̂(g); friction μ̂ f_n against the reference velocity, along
    # the estimated surface's tangent t̂ above it (|mu_u| = μ̂ on a sliding reference)
    t_s = tangent(g_act, v_ref / ca.fmax(ca.norm_2(v_ref), 1e-12))
    j_c = ca.mtimes((n_s - ca.norm_2(mu_u) * t_s).T, Js)
    A = ca.horzcat(s.M, -eye, -j_c.T)
    b = -s.h + Js[0, :].T * f_t[0] + Js[1, :].T * f_t[1]

    # bounds: every limit of a block, intersected
    blocks: dict[str, list[tuple[ca.SX, ca.SX]]] = {"qdd": [], "tau": [], "force": []}
    for lim in parts.limits:
        blocks[lim.block].append(lim.bounds(s, params[parts.role_of(lim)]))
    (qdd_lo, qdd_hi), (tau_lo, tau_hi), (f_lo, f_hi) = (
        intersect(blocks[k]) for k in ("qdd", "tau", "force")
    )
    if len(blocks["qdd"]) > 1:  # no other q̈ limit may push a joint past its speed band
        qdd_lo, qdd_hi = JointLimit.within_speed_band(s, jl_p, qdd_lo, qdd_hi)
    lb = ca.vertcat(qdd_lo, tau_lo, f_lo)
    ub = ca.vertcat(qdd_hi, tau_hi, f_hi)
    x_closed, closed_ok = closed_form_solution(H_qq, g_q, w_f + eps, g_f, s.M, j_c, b, eps, lb, ub)
    ref_speed, ref_accel = ca.norm_2(plane_p["v_ref"]), ca.norm_2(plane_p["a_ref"])
    overspeed = ca.mmax(ca.fabs(s.v) - (OVERSPEED_FACTOR / SPEED_MARGIN) * jl_p["v_max"]) > 0.0
    tick_out = ca.vertcat(
        state_ok,
        setpoint_ok,
        closed_ok,
        s.p_s,
        u,
        ca.norm_2(plane.tracked(plane_offset, s, plane_p)),  # distance along the tracked axes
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

    return layout, [tick_fn, output_function(nv)]


_CACHE: dict[tuple, tuple[ParameterLayout, list[ca.Function]]] = {}


def tick_functions(parts: TaskSet, nv: int) -> tuple[ParameterLayout, Sequence[ca.Function]]:
    """(layout, [tick, output]) for controllers made of parts like ``parts``.
    Built and compiled once per process and part structure (cached), whatever the values."""
    key = parts.signature(nv, ())
    hit = _CACHE.get(key)
    if hit is None:
        layout, functions = _graph(parts, nv)
        hit = _CACHE[key] = (layout, compile_functions(f"kdtransfer_tick_nv{nv}", functions))
    return hit


def interpreted_functions(parts: TaskSet, nv: int) -> tuple[ParameterLayout, list[ca.Function]]:
    """The same functions, not compiled (for tests that compare both)."""
    return _graph(parts, nv)
