"""A stand-in controller for testing the simulator's mechanics without the real controller.

``PressStandin``: gravity compensation + joint PD to the posture with the pen tip touching the
nominal surface at ``xy`` (pen vertical) + a feed-forward pressing force ``Jᵀ(−f(t) n̂)``. It
presses the pen into the surface and holds still. Its ``phase`` follows a script of
(time s, ContactPhase) switches (default: DRAW from the start); ``tau_override(t)`` may replace
the torque (return None to keep the PD one); ``feedback`` adds a proportional term on the
measured force error, so that the sensor's noise reaches the torques. Every call is recorded
in ``calls``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.interface.messages import ContactPhase, ControllerStatus, ControlOutput
from kdtransfer.interface.surface import SurfaceFrame

KP = np.array([60.0, 60.0, 60.0, 8.0, 8.0, 8.0])  # N·m/rad
KD = np.array([6.0, 6.0, 6.0, 0.6, 0.6, 0.6])  # N·m·s/rad


class PressStandin:
    def __init__(
        self,
        robot,
        dt: float = 1e-3,
        xy=(-0.06, 0.0),
        force: float | Callable[[float], float] = 0.0,
        phase_script=None,
        tau_override: Callable[[float, np.ndarray], np.ndarray | None] | None = None,
        feedback: float = 0.0,
    ) -> None:
        self.robot = robot
        self.dt = dt
        self.surface = SurfaceFrame()
        self.q_ref = start_posture(robot, self.surface, xy=xy, height=0.0)
        self.force = force
        self.script = phase_script or [(0.0, ContactPhase.DRAW)]
        self.tau_override = tau_override
        self.feedback = feedback  # proportional gain on the measured force error
        self.resets = 0
        self.reset()

    def reset(self) -> None:
        self.phase = self.script[0][1]
        self.calls: list[tuple] = []
        self.resets += 1

    def step(self, state, setpoint):
        t = state.t
        for ts, ph in self.script:
            if t >= ts - 1e-12:
                self.phase = ph
        self.calls.append(
            (t, state.force, setpoint.t, setpoint.p.copy(), setpoint.force, state.q.copy())
        )
        if self.tau_override is not None:
            tau = self.tau_override(t, state.q)
            if tau is not None:
                return ControlOutput(np.asarray(tau, dtype=float), ControllerStatus.OK, {})
        q, v = state.q, state.v
        tau = self.robot.gravity(q) + KP * (self.q_ref - q) - KD * v
        f = self.force(t) if callable(self.force) else self.force
        if self.feedback and np.isfinite(state.force):
            f += self.feedback * (f - state.force)
        if f:
            jac = self.robot.tip_jacobian(q)[:3]
            tau += jac.T @ (-f * self.surface.normal)
        return ControlOutput(tau, ControllerStatus.OK, {"phase": self.phase})
