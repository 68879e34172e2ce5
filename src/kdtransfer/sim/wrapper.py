"""The base of controller wrappers: something that stands between the runner and a controller.

A :class:`ControllerWrapper` holds ``controller`` and is run by
:func:`kdtransfer.sim.simulate` like the controller itself: ``phase`` and every attribute it
does not define itself (``dt``, ``command``, ``force_cap`` ...) are read from the wrapped
controller, and ``reset()`` forgets the wrapper's own state (:meth:`reset_own`) and then resets
the wrapped controller. Subclasses override ``step``; wrappers nest in any order.
"""

from __future__ import annotations

from typing import Any

from kdtransfer.interface.messages import ControlOutput, RobotState, Setpoint


class ControllerWrapper:
    """Passes every call to ``controller`` (module docstring)."""

    def __init__(self, controller: Any) -> None:
        self.controller = controller

    def reset_own(self) -> None:
        """Forget this wrapper's own state (nothing here)."""

    def reset(self) -> None:
        self.reset_own()
        if hasattr(self.controller, "reset"):
            self.controller.reset()

    @property
    def phase(self) -> Any:
        return getattr(self.controller, "phase", None)

    def __getattr__(self, name: str) -> Any:
        try:
            inner = self.__dict__["controller"]
        except KeyError:
            raise AttributeError(name) from None
        return getattr(inner, name)

    def step(self, state: RobotState, setpoint: Setpoint) -> ControlOutput:
        return self.controller.step(state, setpoint)
