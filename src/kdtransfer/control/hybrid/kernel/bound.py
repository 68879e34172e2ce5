"""The compiled tick bound to one controller's arrays.

:class:`TickKernel` fetches (or compiles) the tick and output functions of
:mod:`.kernel` for a controller's parts, lays out their flat parameter vector ``params``,
binds every task's and limit's parameters to views of it, writes the fixed parameters (surface,
tip frame, input bounds, law settings, ε) and allocates the buffers the functions write: the
QP data ``H, g, A_eq, b_eq, lb, ub`` (64-byte aligned, handed to ProxSuite without copies),
the closed-form solution ``x``, the tick output, τ, the finiteness flag and the active-limit
counts. ``eval_tick()`` and ``eval_output()`` then run the two functions in place
(:class:`BoundFunction`), and :meth:`TickKernel.load` copies one tick's state and
setpoint into ``params``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from kdtransfer.control.hybrid.kernel.graph import TICK_OUTPUT, tick_functions
from kdtransfer.control.hybrid.kernel.output_function import ACTIVE_LIMITS
from kdtransfer.control.hybrid.kernel.symbols import frame_parameters, pinocchio_inputs
from kdtransfer.control.hybrid.kernel.task_set import TaskSet
from kdtransfer.control.hybrid.limits import TorqueLimit
from kdtransfer.control.hybrid.solvers.aligned import aligned_zeros
from kdtransfer.control.hybrid.tasks import PlanePositionTask
from kdtransfer.control.shared.bound_function import BoundFunction
from kdtransfer.control.shared.contact_laws import STATE
from kdtransfer.control.shared.input_checks import InputChecker, InvalidInput
from kdtransfer.interface.messages import RobotState, Setpoint
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel

_F64 = np.dtype(np.float64)
_ND = np.ndarray
_SHAPE2 = (2,)

Loaded = tuple[Any, Any, float, float, str | None]


class TickKernel:
    """The tick kernel of one controller: parameters, buffers and the two bound functions.

    Args:
        parts: the controller's tasks, limits and input checker (their ``bind`` receives the
            views of their parameters).
        robot: the arm (its Pinocchio ``data`` arrays are read in place by ``eval_tick``).
        surface: the plane as the controller believes it.
        settings: the per-tick laws' settings by group ("phases", "pi", "motion"), every
            name of each group (see :mod:`.tick_logic`).
        eps: the regularisation ε on the whole decision vector.
    """

    def __init__(
        self,
        parts: TaskSet,
        robot: RobotModel,
        surface: SurfaceFrame,
        settings: Mapping[str, Mapping[str, float]],
        eps: float,
    ) -> None:
        nv = robot.nv
        n = 2 * nv + 1
        self.parts = parts
        self.checker: InputChecker = parts.checker
        layout, (tick_fn, out_fn) = tick_functions(parts, nv)
        self.layout = layout
        self.params = aligned_zeros(layout.size)
        views = layout.views(self.params)
        for role, part in parts.roles():
            part.bind(layout.scoped(views, role))
        for name, view in layout.scoped(views, "checker").items():
            view[...] = self.checker.bounds[name]
        tick = layout.scoped(views, "tick")
        inp = layout.scoped(views, "input")
        qpv = layout.scoped(views, "qp")
        tick["R_s"][...] = surface.rotation
        tick["origin"][...] = surface.origin
        R_f, t_f, mask = frame_parameters(robot.model, robot.tip_frame_id)
        tick["R_f"][...], tick["t_f"][...], tick["support"][...] = R_f, t_f, mask
        qpv["eps"][...] = eps
        for group, values in settings.items():
            for name, view in layout.scoped(views, group).items():
                view[...] = values[name]
        # the inputs load() writes
        self._q_in, self._v_in = tick["q"], tick["v"]
        self._shape = (nv,)
        self.i_force = layout.offset("input.force")
        self._i_has_tan = layout.offset("input.has_tangential")
        self._i_sp_force = layout.offset("input.sp_force")
        self._tan_in = inp["tangential"]
        self._wrench_in = inp["wrench"]
        self._i_has_wrench = layout.offset("input.has_wrench")
        self._had_wrench = False
        pv = parts.first(PlanePositionTask).values
        self._p_in, self._pv_in, self._pa_in = pv["p_ref"], pv["v_ref"], pv["a_ref"]
        # the laws' state: one contiguous slice of params
        first = layout.offset(f"state.{STATE[0]}")
        self.state = self.params[first : first + len(STATE)]
        # QP data in 64-byte aligned buffers, written by the kernel (the backend copies nothing)
        self.H = aligned_zeros((n, n))
        self.g = aligned_zeros(n)
        self.A_eq = aligned_zeros((nv, n))  # C order = column-major Aᵀ, the kernel's output
        self.b_eq = aligned_zeros(nv)
        self.lb = aligned_zeros(n)
        self.ub = aligned_zeros(n)
        self.tick_out = np.zeros(len(TICK_OUTPUT))
        self.tau = np.zeros(nv)
        self.x_ok = np.zeros(1)
        self.active = np.zeros(len(ACTIVE_LIMITS))
        # the QP solution: the tick function writes its closed form here; a backend's solution
        # is copied here when the closed form does not hold; the output function reads it
        self.x = np.zeros(n)
        # Pinocchio's own arrays (live views of robot.data): the kernel reads them in place
        inputs = [self.params, *pinocchio_inputs(robot.model, robot.data, robot.tip_frame_id)]
        qp = (self.H, self.g, self.A_eq, self.b_eq, self.lb, self.ub)
        tau_max = parts.first(TorqueLimit).values["tau_max"]
        self._bound = (
            BoundFunction(tick_fn, inputs, [self.tick_out, *qp, self.x]),
            BoundFunction(
                out_fn, [self.x, self.lb, self.ub, tau_max], [self.tau, self.x_ok, self.active]
            ),
        )
        self.eval_tick, self.eval_output = (b.call for b in self._bound)

    def load(self, state: Any, sp: Any) -> Loaded | InvalidInput:
        """Copy the state (q, v, measured forces) and the setpoint (the plane task's
        references, the requested force) into ``params``.

        Returns (q, v, f_meas, f_des, setpoint_error) or, for an unusable state, why.
        Plain float64 arrays of the right shapes and float forces take the fast path (their
        *values* are checked by the tick kernel); anything else goes through
        :class:`~.safety.InputChecker`, which converts or says why not."""
        shape = self._shape
        # the fast path, checks inlined (a call each costs ~0.1 µs in the tick); `is` first:
        # NumPy's own float64 dtype is one object, == is for equal ones (with metadata, say)
        if (
            type(state) is RobotState
            and type(q := state.q) is _ND
            and type(v := state.v) is _ND
            and (q.dtype is _F64 or q.dtype == _F64)
            and (v.dtype is _F64 or v.dtype == _F64)
            and q.shape == shape == v.shape
            and type(f := state.force) is float
            and ((tan := state.tangential) is None or _plain(tan, _SHAPE2))
            and state.wrench is None
        ):
            wrench = None
        else:
            parsed = self.checker.state(state)
            if isinstance(parsed, InvalidInput):
                return parsed
            q, v, f, tan = parsed
            wrench = getattr(state, "wrench", None)  # (checked by the input checker)
        P = self.params
        self._q_in[...] = q
        self._v_in[...] = v
        P[self.i_force] = f
        if tan is None:
            P[self._i_has_tan] = 0.0
        else:
            self._tan_in[...] = tan
            P[self._i_has_tan] = 1.0
        if wrench is not None:
            self._wrench_in[...] = wrench
            P[self._i_has_wrench] = 1.0
            self._had_wrench = True
        elif self._had_wrench:
            P[self._i_has_wrench] = 0.0
            self._had_wrench = False

        if (
            type(sp) is Setpoint
            and type(p := sp.p) is _ND
            and type(vr := sp.v) is _ND
            and type(ar := sp.a) is _ND
            and (p.dtype is _F64 or p.dtype == _F64)
            and (vr.dtype is _F64 or vr.dtype == _F64)
            and (ar.dtype is _F64 or ar.dtype == _F64)
            and p.shape == _SHAPE2 == vr.shape == ar.shape
            and type(f_des := sp.force) is float
        ):
            pass
        else:
            parsed_sp = self.checker.setpoint(sp)
            if isinstance(parsed_sp, InvalidInput):
                return q, v, f, 0.0, parsed_sp.reason
            p, vr, ar, f_des = parsed_sp
        self._p_in[...] = p
        self._pv_in[...] = vr
        self._pa_in[...] = ar
        P[self._i_sp_force] = f_des
        return q, v, f, f_des, None


def _plain(a: object, shape: tuple[int, ...]) -> bool:
    """A float64 NumPy array of exactly this shape (the input fast path)."""
    return type(a) is np.ndarray and a.shape == shape and (a.dtype is _F64 or a.dtype == _F64)
