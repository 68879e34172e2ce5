"""The contact laws for Python callers: one compiled function of the tick kernel's expressions.

The contact-phase machine (:func:`~kdtransfer.control.shared.contact_laws.phase_step`, its law
in :mod:`~kdtransfer.control.shared.phases`) and the leaky force PI
(:func:`~kdtransfer.control.shared.contact_laws.force_pi_step`, its law in
:mod:`~kdtransfer.control.hybrid.tasks.contact_force`) are written once, as CasADi
expressions. The hybrid controller compiles them into its tick kernel; every other caller (the
admittance controller, the naive baseline of ``benchmarks/controller_tick.py``) steps them
through :class:`ContactLaws`, which wraps the function

    contact_laws(state, inputs, settings) → (state_next, u)

* ``state`` (:data:`LAW_STATE`): phase code, f_ref (N), contact height (m) and whether it is
  known, the latched loss flag, the debounce count, the time below the loss floor (s) and
  the force PI's integral (N·s);
* ``inputs`` (:data:`LAW_INPUTS`): desired force f_des (N), measured force f_meas (N), tip
  height above the believed plane (m), and the predicted rise of the surface under the pen
  this tick (m, the phase machine's ``advance``; 0 without a slope estimate);
* ``settings`` (:data:`LAW_SETTINGS`): the phase machine's settings (with ``dt``, s), the
  PI's kp, ki (1/s), leak λ (1/s) and cap (N), and the touch-down law's settings
  (:mod:`~kdtransfer.control.shared.touchdown`; its shaped end of RAMP_UP, off with
  ``ramp_end_time`` = 0, which is the default here);
* ``u``: the PI output (N), active in the contact phases of the *new* phase, exactly as in
  the tick kernel.

The function is compiled once per machine (:func:`~kdtransfer.control.shared.codegen.
compile_functions`, no fused multiply-add, so the compiled code computes what CasADi's
interpreter computes) and called through CasADi's zero-copy buffer
(:class:`~kdtransfer.control.shared.bound_function.BoundFunction`).
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

from kdtransfer.control.contracts.parameters import check_gain
from kdtransfer.control.shared.bound_function import BoundFunction
from kdtransfer.control.shared.codegen import compile_functions
from kdtransfer.control.shared.contact_laws import (
    PHASE_SETTINGS,
    PHASES,
    PI_SETTINGS,
    force_pi_step,
    in_contact,
    phase_step,
)
from kdtransfer.control.shared.limit_margins import check_force_cap
from kdtransfer.control.shared.phases import PhaseSettings
from kdtransfer.control.shared.touchdown import (
    TOUCHDOWN_SETTINGS,
    TouchdownSettings,
    ramp_up_rate,
)
from kdtransfer.interface.messages import ContactPhase

LAW_STATE = (
    "phase",
    "f_ref",
    "contact_height",
    "has_contact_height",
    "lost",
    "above",
    "below_time",
    "integral",
)
LAW_INPUTS = ("f_des", "f_meas", "height", "advance")
LAW_SETTINGS = PHASE_SETTINGS + PI_SETTINGS + TOUCHDOWN_SETTINGS
LIBRARY_NAME = "kdtransfer_contact_laws"
_CONTACT = frozenset((ContactPhase.RAMP_UP, ContactPhase.DRAW, ContactPhase.RAMP_DOWN))


def law_function() -> ca.Function:
    """The CasADi function of the module docstring (SX, not yet compiled)."""
    state = ca.SX.sym("state", len(LAW_STATE))
    inputs = ca.SX.sym("inputs", len(LAW_INPUTS))
    settings = ca.SX.sym("settings", len(LAW_SETTINGS))
    st = {k: state[i] for i, k in enumerate(LAW_STATE)}
    f_des, f_meas, height, advance = (inputs[i] for i in range(len(LAW_INPUTS)))
    s = {k: settings[i] for i, k in enumerate(LAW_SETTINGS)}
    td = {k: s[k] for k in TOUCHDOWN_SETTINGS}
    new = phase_step(
        st, f_des, f_meas, height, s, lambda f, g, r: ramp_up_rate(f, g, r, td), advance
    )
    pi = {k: s[k] for k in PI_SETTINGS}
    contact = in_contact(new["phase"])
    u, new["integral"] = force_pi_step(st["integral"], new["f_ref"], f_meas, contact, pi, s["dt"])
    state_next = ca.vertcat(*(new[k] for k in LAW_STATE))
    return ca.Function(
        "contact_laws",
        [state, inputs, settings],
        [state_next, u],
        ["state", "inputs", "settings"],
        ["state_next", "u"],
    )


@functools.cache
def compiled_law_function() -> ca.Function:
    """:func:`law_function` compiled (once per process; the library once per machine)."""
    return compile_functions(LIBRARY_NAME, [law_function()])[0]


class ContactLaws:
    """The contact-phase machine and the force PI of one controller, stepped at ``dt``.

    Args:
        settings: the phase machine's :class:`PhaseSettings`.
        dt: control period, s.
        kp: PI proportional gain (dimensionless), in [0, 100].
        ki: PI integral gain, 1/s, in [0, 1e4].
        leak: PI integral leak λ, 1/s, in [0, 1e3].
        f_cap: the PI output's clamp, N (the controller's force cap).
        touchdown: the touch-down law's settings (its shaped end of RAMP_UP, as in the hybrid
            controller's kernel); None: off (the plain force rate).

    After :meth:`update`: ``phase``, ``f_ref`` (N), ``contact_height`` (m above the believed
    plane where contact was found, then tracked; None before any contact), ``lost`` (latched
    until f_des = 0), ``u`` (the PI output, N) and ``integral`` (N·s).
    """

    def __init__(
        self,
        settings: PhaseSettings,
        dt: float,
        kp: float = 0.0,
        ki: float = 0.0,
        leak: float = 0.0,
        f_cap: float = 15.0,
        touchdown: TouchdownSettings | None = None,
    ) -> None:
        self.s = settings
        self.dt = float(dt)
        pi = {
            "kp": check_gain("kp_force", kp, 0.0, 100.0),
            "ki": check_gain("ki_force", ki, 0.0, 1e4),
            "leak": check_gain("force_leak", leak, 0.0, 1e3),
            "cap": check_force_cap(f_cap),
        }
        values = {k: float(getattr(settings, k)) for k in PHASE_SETTINGS if k != "dt"}
        values.update(pi, dt=self.dt)
        td = TouchdownSettings(ramp_end_time=0.0) if touchdown is None else touchdown
        values.update(td.values())
        self._settings = np.array([values[k] for k in LAW_SETTINGS])
        self._state = np.zeros(len(LAW_STATE))
        self._inputs = np.zeros(len(LAW_INPUTS))
        self._next = np.zeros(len(LAW_STATE))
        self._u = np.zeros(1)
        self._bound = BoundFunction(  # keeps CasADi's buffer (and the arrays) alive
            compiled_law_function(),
            [self._state, self._inputs, self._settings],
            [self._next, self._u],
        )
        self._call = self._bound.call
        self.reset()

    def reset(self) -> None:
        """Back to APPROACH with no reference, no known contact height and no integral."""
        self._state[:] = 0.0
        self._read(self._state.tolist(), 0.0)

    def _read(self, state: list[float], u: float) -> None:
        phase, f_ref, c_h, has_c_h, lost, _above, _below, integral = state
        self.phase: ContactPhase = PHASES[int(phase)]
        self.f_ref = f_ref
        self.contact_height: float | None = c_h if has_c_h > 0.5 else None
        self.lost = lost > 0.5
        self.integral = integral
        self.u = u

    @property
    def in_contact(self) -> bool:
        """In RAMP_UP, DRAW or RAMP_DOWN."""
        return self.phase in _CONTACT

    @property
    def lift_height(self) -> float:
        """The hover height after a stroke, m above the believed plane: the contact height
        (0 before any contact) plus ``settings.hover``."""
        base = 0.0 if self.contact_height is None else self.contact_height
        return base + self.s.hover

    def update(
        self, f_des: float, f_meas: float, height: float, advance: float = 0.0
    ) -> ContactPhase:
        """Advance one tick: ``f_des`` desired force (N), ``f_meas`` measured force (N),
        ``height`` tip height above the believed plane (m), ``advance`` the predicted rise of
        the surface under the pen this tick (m). Returns the new phase."""
        inp = self._inputs
        inp[0], inp[1], inp[2], inp[3] = f_des, f_meas, height, advance
        self._call()
        self._state[:] = self._next
        self._read(self._next.tolist(), float(self._u[0]))
        return self.phase
