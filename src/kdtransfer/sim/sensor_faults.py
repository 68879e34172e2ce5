"""Force-sensor faults injected between the plant and a controller.

:class:`FaultySensor` wraps any controller (``step(RobotState, Setpoint)``) and corrupts the
measured force before the controller sees it; everything else passes through unchanged.

* ``"sign_flip"`` — the reading's sign is wrong: ``force → −force``, ``tangential →
  −tangential`` (a sensor mounted or calibrated the wrong way round), from the first tick.
* ``"bias"`` — the normal reading is off by a constant: ``force → force + bias`` (N), from the
  first tick (a sensor tared under a different load); the tangential force is unchanged.
* ``"frozen"`` — the reading stops changing: from ``start`` s after the controller first
  reports DRAW (``start=None``: from the first tick) the force and tangential force stay at the
  last value read before that.

The wrapper keeps its own :class:`RobotState` (the caller's is not modified) and, as a
:class:`~kdtransfer.sim.wrapper.ControllerWrapper`, forwards ``phase``, ``dt``, ``reset()`` and
every other attribute to the wrapped controller, so :func:`kdtransfer.sim.simulate` runs it
like the controller itself.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.messages import ContactPhase, ControlOutput, RobotState, Setpoint
from kdtransfer.sim.wrapper import ControllerWrapper

SENSOR_FAULTS = ("sign_flip", "bias", "frozen")


class FaultySensor(ControllerWrapper):
    """A controller whose force feedback passes through a faulty sensor (module docstring)."""

    def __init__(
        self, controller: Any, mode: str, start: float | None = None, bias: float = 0.0
    ) -> None:
        if mode not in SENSOR_FAULTS:
            raise ParameterError(f"sensor fault mode must be one of {SENSOR_FAULTS}, got {mode!r}")
        if not math.isfinite(bias) or (bias != 0.0 and mode != "bias"):
            raise ParameterError(
                f"sensor fault bias must be a finite force (N) and only given with mode 'bias', "
                f"got bias={bias!r} with mode {mode!r}"
            )
        self.bias = float(bias)
        if start is not None and not (math.isfinite(start) and start >= 0.0):
            raise ParameterError(f"sensor fault start must be None or a time >= 0 s, got {start}")
        super().__init__(controller)
        self.mode = mode
        self.start = start
        self._state = RobotState(q=np.zeros(0), v=np.zeros(0))
        self._tan = np.zeros(2)
        self.reset_fault()

    def reset_fault(self) -> None:
        """Forget the frozen value and the stroke start."""
        self._frozen: tuple[float, np.ndarray | None] | None = None
        self._t_draw = math.inf if self.start is not None else -math.inf

    def reset_own(self) -> None:
        self.reset_fault()

    def _corrupt(self, state: RobotState) -> tuple[float, np.ndarray | None]:
        f, tan = state.force, state.tangential
        if self.mode == "sign_flip":
            if tan is not None:
                np.negative(tan, out=self._tan)
                tan = self._tan
            return -f, tan
        if self.mode == "bias":
            return f + self.bias, tan
        if self._t_draw == math.inf and self.phase is ContactPhase.DRAW:
            self._t_draw = state.t
        if self._frozen is None and state.t >= self._t_draw + (self.start or 0.0):
            self._frozen = (f, None if tan is None else np.array(tan, dtype=float))
        return (f, tan) if self._frozen is None else self._frozen

    def step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        """The wrapped controller's step on the state with the corrupted force reading."""
        s = self._state
        s.q, s.v, s.t = state.q, state.v, state.t
        s.force, s.tangential = self._corrupt(state)
        return self.controller.step(s, setpoint)
