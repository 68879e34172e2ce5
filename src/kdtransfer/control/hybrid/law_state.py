"""Read-only views of the hybrid controller's contact-law state.

The state lives in the compiled kernel's parameter vector only (group ``state``,
:data:`~kdtransfer.control.shared.contact_laws.STATE`), advanced on valid ticks; these
properties read it there, so there is one source of truth.
"""

from __future__ import annotations

from kdtransfer.control.hybrid.outputs import TorqueOutput
from kdtransfer.control.hybrid.tick_output import STATE_INDEX
from kdtransfer.control.shared.contact_laws import PHASES
from kdtransfer.control.shared.setpoint_clock import SetpointClock
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase


class LawStateReadout:
    """Mixed into the hybrid controller: read-only views of its law state (``_state``, the
    kernel's slice), its last output (``output``), setpoint clock and QP solution (``_x``)."""

    _state: FloatArray
    _x: FloatArray
    output: TorqueOutput
    clock: SetpointClock

    @property
    def phase(self) -> ContactPhase:
        """The contact phase (the kernel's law state)."""
        return PHASES[int(self._state[STATE_INDEX.phase])]

    @property
    def f_ref(self) -> float:
        """The rate-limited force reference, N."""
        return float(self._state[STATE_INDEX.f_ref])

    @property
    def lost(self) -> bool:
        """Contact lost or surface not found (latched until the requested force is 0)."""
        return bool(self._state[STATE_INDEX.lost] > 0.5)

    @property
    def contact_height(self) -> float | None:
        """Tip height above the believed plane where contact was found (tracked), m."""
        s = self._state
        return float(s[STATE_INDEX.contact_height]) if s[STATE_INDEX.has_contact_height] else None

    @property
    def force_integral(self) -> float:
        """The force PI's integral, N·s."""
        return float(self._state[STATE_INDEX.integral])

    @property
    def tau_prev(self) -> FloatArray | None:
        """The last torque sent (the rate box's centre), N·m; None before the first."""
        return self.output.tau_prev

    @property
    def latched(self) -> bool:
        """A latched fault (references stale for ``latch_timeout``): holds until ``reset()``."""
        return self.clock.latched

    @property
    def solution(self) -> FloatArray:
        """The last solved tick's QP solution x = [q̈ (rad/s²), τ (N·m), f_n (N)], from the
        closed form or the backend (a live view: copy it to keep it)."""
        return self._x
