"""The robot quantities of one control tick, as CasADi symbols of the kernel's inputs.

Inputs of the tick kernel (see :mod:`kdtransfer.control.hybrid.kernel.graph`), all read in place
from
Pinocchio's ``data`` after one ``pin.computeAllTerms(model, data, q, v)``:

* ``M_raw`` (nv × nv): ``data.M`` (Pinocchio may fill only the upper triangle; the symmetric
  M is rebuilt here), kg·m²;  ``h`` (nv): ``data.nle`` = C(q, v) v + g(q), N·m;
* ``J_world`` (6 × nv): ``data.J``, the joint Jacobians in the world frame (linear part: the
  velocity of the point at the world origin);
* of the tip's parent joint j: ``oR_j``, ``op_j`` (``data.oMi[j]``: rotation, translation, m)
  and its spatial velocity and acceleration at q̈ = 0 in its own frame, ``v_j``, ``a_j``
  (``data.v[j]``, ``data.a[j]``: linear first, m/s, rad/s, m/s², rad/s²);

and parameters ``tick.*`` of the flat parameter vector: q, v (rad, rad/s), the tip's fixed
placement in joint j (R_f, t_f), its support mask (1 for the joints that move it) and the
surface frame (rotation R_s, origin o, m).

Derived here (the formulas of Pinocchio's frame algorithms, checked against them in the
tests): the tip pose p = oR_j t_f + op_j, R = oR_j R_f; the tip Jacobian in
LOCAL_WORLD_ALIGNED J = [J_lin − [p]× J_ang ; J_ang] (columns masked by the support); the
classical tip acceleration at q̈ = 0 (the drift J̇v)

    J̇v = [oR_j (a_lin + α × t_f + ω × (v_lin + ω × t_f)) ; oR_j α]

with (v_lin, ω) = v_j and (a_lin, α) = a_j; the tip twist J v, the tip position and velocity
in the surface frame p_s = R_sᵀ (p − o), v_s = R_sᵀ (J_lin v), and the surface-frame linear
Jacobian J_s = R_sᵀ J_lin (rows x, y, n).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import casadi as ca

TICK_PARAMETERS = {
    "q": "nv",
    "v": "nv",
    "R_f": (3, 3),
    "t_f": 3,
    "support": "nv",
    "R_s": (3, 3),
    "origin": 3,
}


def tick_parameter_spec(nv: int) -> dict[str, int | tuple[int, ...]]:
    return {k: (nv if s == "nv" else s) for k, s in TICK_PARAMETERS.items()}  # type: ignore[misc]


def skew(p: ca.SX) -> ca.SX:
    return ca.vertcat(
        ca.horzcat(0, -p[2], p[1]),
        ca.horzcat(p[2], 0, -p[0]),
        ca.horzcat(-p[1], p[0], 0),
    )


@dataclass
class TickSymbols:
    """Symbols (inputs) and derived expressions of one tick."""

    nv: int
    M_raw: ca.SX
    h: ca.SX
    J_world: ca.SX
    oR_j: ca.SX
    op_j: ca.SX
    v_j: ca.SX
    a_j: ca.SX
    q: ca.SX
    v: ca.SX
    M: ca.SX
    J: ca.SX
    drift: ca.SX
    p: ca.SX
    R: ca.SX
    R_s: ca.SX
    origin: ca.SX
    twist: ca.SX
    omega: ca.SX
    p_s: ca.SX
    v_s: ca.SX
    J_s: ca.SX
    # this tick's decisions of the contact laws (set by the kernel before the tasks are
    # asked for their rows): "contact" (1 in RAMP_UP, DRAW, RAMP_DOWN), "free" (1: height
    # target active), "z_ref", "zdot_ref" (m, m/s), "a_bias" (m/s²), "f_target" (N),
    # "integral" (the in-plane path integral, m·s), "wrench" (the measured wrench on the tool,
    # surface frame, N and N·m) and "wrench_measured" (1 for each component measured)
    decisions: dict[str, ca.SX] = field(default_factory=dict)

    @property
    def normal(self) -> ca.SX:
        """Outward surface normal n̂ (world)."""
        return self.R_s[:, 2]

    @classmethod
    def create(cls, nv: int, tick: Mapping[str, ca.SX]) -> TickSymbols:
        """Fresh input symbols for the Pinocchio arrays; ``tick`` are the ``tick.*`` parameters."""
        M_raw = ca.SX.sym("M", nv, nv)
        h = ca.SX.sym("h", nv)
        J_world = ca.SX.sym("J_world", 6, nv)
        oR_j, op_j = ca.SX.sym("oR_j", 3, 3), ca.SX.sym("op_j", 3)
        v_j, a_j = ca.SX.sym("v_j", 6), ca.SX.sym("a_j", 6)
        M = ca.triu(M_raw) + ca.triu(M_raw, False).T
        t_f = tick["t_f"]
        p = ca.mtimes(oR_j, t_f) + op_j
        R = ca.mtimes(oR_j, tick["R_f"])
        w_j, alpha_j = v_j[3:], a_j[3:]
        v_tip = v_j[:3] + ca.cross(w_j, t_f)
        a_tip = a_j[:3] + ca.cross(alpha_j, t_f) + ca.cross(w_j, v_tip)
        drift = ca.vertcat(ca.mtimes(oR_j, a_tip), ca.mtimes(oR_j, alpha_j))
        mask = ca.repmat(tick["support"].T, 6, 1)
        Jw = J_world * mask
        J_ang = Jw[3:, :]
        J_lin = Jw[:3, :] - ca.mtimes(skew(p), J_ang)
        J = ca.vertcat(J_lin, J_ang)
        twist = ca.mtimes(J, tick["v"])
        R_s, origin = tick["R_s"], tick["origin"]
        return cls(
            nv=nv,
            M_raw=M_raw,
            h=h,
            J_world=J_world,
            oR_j=oR_j,
            op_j=op_j,
            v_j=v_j,
            a_j=a_j,
            q=tick["q"],
            v=tick["v"],
            M=M,
            J=J,
            drift=drift,
            p=p,
            R=R,
            R_s=R_s,
            origin=origin,
            twist=twist,
            omega=twist[3:],
            p_s=ca.mtimes(R_s.T, p - origin),
            v_s=ca.mtimes(R_s.T, twist[:3]),
            J_s=ca.mtimes(R_s.T, J_lin),
        )

    @property
    def inputs(self) -> list[ca.SX]:
        """The matrix inputs, in kernel argument order after the parameter vector."""
        return [self.M_raw, self.h, self.J_world, self.oR_j, self.op_j, self.v_j, self.a_j]


def pinocchio_inputs(model, data, frame_id: int) -> list:
    """Pinocchio's arrays in the order of :attr:`TickSymbols.inputs`, as live NumPy views of
    ``data`` (column-major; valid for the lifetime of ``data``), each as a C-contiguous view
    of the same memory (the transpose for matrices) for CasADi's buffer interface."""
    j = model.frames[frame_id].parentJoint
    arrays = [
        data.M,
        data.nle,
        data.J,
        data.oMi[j].rotation,
        data.oMi[j].translation,
        data.v[j].vector,
        data.a[j].vector,
    ]
    out = []
    for a in arrays:
        if a.flags.owndata:
            raise RuntimeError("this Pinocchio build returns copies, not views, of data arrays")
        c = a.T if a.ndim == 2 else a
        if not c.flags.c_contiguous:
            raise RuntimeError("Pinocchio data arrays are not column-major")
        out.append(c)
    return out


def frame_parameters(model, frame_id: int):
    """(R_f, t_f, support mask) of a frame: its placement in the parent joint and the
    velocity indices of the joints that move it."""
    import numpy as np

    frame = model.frames[frame_id]
    mask = np.zeros(model.nv)
    for j in model.supports[frame.parentJoint]:
        if j > 0:
            mask[model.idx_vs[j] : model.idx_vs[j] + model.nvs[j]] = 1.0
    return np.array(frame.placement.rotation), np.array(frame.placement.translation), mask
