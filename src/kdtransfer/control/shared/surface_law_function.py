"""The surface-slope estimate for Python callers: the tick kernel's expressions, compiled once.

The estimate's law (:func:`~kdtransfer.control.shared.surface_law.slope_step`, the slope acted
on, :func:`~kdtransfer.control.shared.surface_law.acted_slope`, the normal
:func:`~kdtransfer.control.shared.surface_law.unit_normal` and the reference map
:func:`~kdtransfer.control.shared.surface_law.reference_map`) is written once, as CasADi
expressions. The hybrid controller compiles them into its tick kernel; the admittance
controller steps them through :class:`SurfaceLaws`, which wraps two functions, in the kernel's
order of a tick:

    surface_measure(state, inputs, settings) → (g_act, n̂, f_n, advance)

before the contact-phase machine: the slope acted on g_act = acted_slope(g), its normal n̂(g_act)
(told frame), the normal force the machine sees f_n (f·n̂ with a tangential reading and
``project_force``, else the told normal's component) and the predicted rise of the surface
under the pen this tick, advance = g_act·v_xy dt (m, the phase machine's contact height moves
with it, so contact loss is decided against the estimated surface);

    surface_step(state, inputs, settings) → (state_next, g_act, n̂, rotation)

with ``state`` = (g_x, g_y, ι), the slope estimate and its information (the kernel's ``gx``,
``gy``, ``gw``); after it the estimate's step (g, ι)_next = slope_step(g, ι, …), measured
only while *pressing* — in a contact phase, f_n above the contact floor and the force
reference steady (|Δf_ref| ≤ ``steady_force_rate``·dt), exactly the kernel's gate — then the
slope acted on, its normal and ``rotation`` (3 × 3, column-major), the smallest rotation
taking ẑ to n̂ = (a, b, c) (Rodrigues, told frame)::

    R = [[1 − a²/(1+c), −ab/(1+c), a], [−ab/(1+c), 1 − b²/(1+c), b], [−a, −b, c]]

whose top-left block is :func:`reference_map` with ``map_reference`` on (a drawing's point laid
on the estimated plane); the admittance controller turns its pen-perpendicular orientation
target by it.

``inputs`` (:data:`SURFACE_INPUTS`): the tip velocity v_s (3, told frame, m/s), the measured
force (f_x, f_y, f_n) (N, told frame; f_x, f_y used only with ``has_tangential``), whether
the reading has a tangential part, and — for ``surface_step`` — whether the new phase is a
contact phase, the force reference before and after the phase step (N) and f_n. ``settings``
(:data:`FUNCTION_SETTINGS`): :data:`~kdtransfer.control.shared.surface_law.SURFACE_SETTINGS`,
then the period dt (s) and the phase machine's ``contact_floor`` (N).

Both are compiled once per machine (:func:`~kdtransfer.control.shared.codegen.compile_functions`)
and called through CasADi's zero-copy buffer
(:class:`~kdtransfer.control.shared.bound_function.BoundFunction`).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from kdtransfer.control.shared.bound_function import BoundFunction
from kdtransfer.control.shared.codegen import compile_functions
from kdtransfer.control.shared.surface_law import (
    SURFACE_SETTINGS,
    SurfaceEstimateSettings,
    acted_slope,
    slope_step,
    unit_normal,
)
from kdtransfer.interface.arrays import FloatArray

SURFACE_INPUTS = (
    "vx",
    "vy",
    "vz",  # m/s, tip velocity (told frame)
    "fx",
    "fy",
    "fn",  # N, measured force (told frame)
    "has_tangential",  # 1: fx, fy are a reading
    "contact",  # 1: the new phase is a contact phase (surface_step only)
    "f_ref_prev",  # N, force reference before the phase step (surface_step only)
    "f_ref",  # N, force reference after it (surface_step only)
    "f_meas",  # N, the normal force the phase machine saw (surface_step only)
)
FUNCTION_SETTINGS = (*SURFACE_SETTINGS, "dt", "contact_floor")
LIBRARY_NAME = "kdtransfer_surface_laws"


def _symbols() -> tuple[ca.SX, ca.SX, ca.SX, dict[str, ca.SX], dict[str, ca.SX]]:
    g = ca.SX.sym("state", 3)
    inputs = ca.SX.sym("inputs", len(SURFACE_INPUTS))
    settings = ca.SX.sym("settings", len(FUNCTION_SETTINGS))
    inp = {k: inputs[i] for i, k in enumerate(SURFACE_INPUTS)}
    s = {k: settings[i] for i, k in enumerate(FUNCTION_SETTINGS)}
    return g, inputs, settings, inp, s


def _force(inp: dict[str, ca.SX]) -> ca.SX:
    on = ca.if_else(inp["has_tangential"] > 0.5, 1.0, 0.0)
    return ca.vertcat(inp["fx"] * on, inp["fy"] * on, inp["fn"])


def tilt_rotation(n: ca.SX) -> ca.SX:
    """(3 × 3) the smallest rotation taking ẑ to the unit vector n (module docstring)."""
    a, b, c = n[0], n[1], n[2]
    k = 1.0 / (1.0 + c)
    return ca.vertcat(
        ca.horzcat(1.0 - k * a * a, -k * a * b, a),
        ca.horzcat(-k * a * b, 1.0 - k * b * b, b),
        ca.horzcat(-a, -b, c),
    )


def measure_function() -> ca.Function:
    """``surface_measure`` of the module docstring (SX, not yet compiled)."""
    state, inputs, settings, inp, s = _symbols()
    g_act = acted_slope(state[:2], s)
    n = unit_normal(g_act)
    f = _force(inp)
    projected = ca.logic_and(s["project_force"] > 0.5, inp["has_tangential"] > 0.5)
    f_n = ca.if_else(projected, ca.dot(n, f), inp["fn"])
    advance = (g_act[0] * inp["vx"] + g_act[1] * inp["vy"]) * s["dt"]
    return ca.Function(
        "surface_measure",
        [state, inputs, settings],
        [g_act, n, f_n, advance],
        ["state", "inputs", "settings"],
        ["g_act", "normal", "f_n", "advance"],
    )


def step_function() -> ca.Function:
    """``surface_step`` of the module docstring (SX, not yet compiled)."""
    state, inputs, settings, inp, s = _symbols()
    contact = inp["contact"] > 0.5
    pressing = ca.logic_and(contact, inp["f_meas"] > s["contact_floor"])
    steady = ca.fabs(inp["f_ref"] - inp["f_ref_prev"]) <= s["steady_force_rate"] * s["dt"]
    pressing = ca.logic_and(pressing, steady)  # a changing force changes the indentation
    v_s = ca.vertcat(inp["vx"], inp["vy"], inp["vz"])
    f = _force(inp)
    nxt = slope_step(state[:2], state[2], v_s, f, pressing, inp["has_tangential"], s, s["dt"])
    g_act = acted_slope(nxt[:2], s)
    n = unit_normal(g_act)
    return ca.Function(
        "surface_step",
        [state, inputs, settings],
        [nxt, g_act, n, tilt_rotation(n)],
        ["state", "inputs", "settings"],
        ["state_next", "g_act", "normal", "rotation"],
    )


@functools.cache
def compiled_functions() -> tuple[ca.Function, ca.Function]:
    """(:func:`measure_function`, :func:`step_function`) compiled (once per process; the
    library once per machine)."""
    measure, step = compile_functions(LIBRARY_NAME, [measure_function(), step_function()])
    return measure, step


class SurfaceLaws:
    """The slope estimate of one controller, stepped at ``dt`` (s) with ``settings`` and the
    phase machine's ``contact_floor`` (N).

    After :meth:`measure`: ``g_act``, ``normal`` (told frame), ``f_n`` (N), ``advance`` (m).
    After :meth:`step`: ``g`` (the estimate, the state), ``g_act``, ``normal`` and
    ``rotation`` (3 × 3, told frame). :meth:`reset` returns to g = 0 (the told surface).
    """

    def __init__(self, settings: SurfaceEstimateSettings, dt: float, contact_floor: float) -> None:
        self.settings = settings
        values = {**settings.values(), "dt": float(dt), "contact_floor": float(contact_floor)}
        self._settings = np.array([values[k] for k in FUNCTION_SETTINGS])
        self._g = np.zeros(3)  # (g_x, g_y, ι)
        self._inputs = np.zeros(len(SURFACE_INPUTS))
        self._g_act = np.zeros(2)
        self._n = np.zeros(3)
        self._f_n = np.zeros(1)
        self._advance = np.zeros(1)
        self._g_next = np.zeros(3)
        self._rot = np.zeros(9)  # column-major
        measure, step = compiled_functions()
        args = [self._g, self._inputs, self._settings]
        self._measure = BoundFunction(
            measure, args, [self._g_act, self._n, self._f_n, self._advance]
        )
        self._step = BoundFunction(step, args, [self._g_next, self._g_act, self._n, self._rot])
        self.reset()

    def reset(self) -> None:
        """Back to g = 0: the told surface, its normal ẑ, no rotation."""
        self._g[:] = 0.0
        self._g_act[:] = 0.0
        self._n[:] = (0.0, 0.0, 1.0)
        self._rot[:] = np.eye(3).reshape(9)
        self.f_n = 0.0
        self.advance = 0.0

    @property
    def g(self) -> tuple[float, float]:
        """(g_x, g_y), the slope estimate (told frame, m/m)."""
        return float(self._g[0]), float(self._g[1])

    @property
    def g_act(self) -> FloatArray:
        """The slope acted on (a copy)."""
        return self._g_act.copy()

    @property
    def normal(self) -> FloatArray:
        """n̂(g_act) in the told frame (a copy)."""
        return self._n.copy()

    @property
    def rotation(self) -> FloatArray:
        """The smallest rotation taking ẑ to n̂(g_act), told frame (3 × 3, a copy)."""
        return self._rot.reshape(3, 3).T.copy()

    def measure(self, v_s: FloatArray, force: FloatArray, has_tangential: bool) -> float:
        """Before the phase step: the tip velocity ``v_s`` (3,, m/s) and force ``force`` =
        (f_x, f_y, f_n) (N), told frame. Returns f_n, the normal force for the phase machine
        (also in ``f_n``; ``advance`` m is set)."""
        inp = self._inputs
        inp[0:3] = v_s
        inp[3:6] = force
        inp[6] = 1.0 if has_tangential else 0.0
        self._measure.call()
        self.f_n = float(self._f_n[0])
        self.advance = float(self._advance[0])
        return self.f_n

    def step(self, contact: bool, f_ref_prev: float, f_ref: float) -> None:
        """After the phase step (with the inputs of the last :meth:`measure`): ``contact`` the
        new phase is a contact phase, ``f_ref_prev``/``f_ref`` the force reference before/after
        it (N). Advances g."""
        inp = self._inputs
        inp[7] = 1.0 if contact else 0.0
        inp[8], inp[9], inp[10] = f_ref_prev, f_ref, self.f_n
        self._step.call()
        self._g[:] = self._g_next
