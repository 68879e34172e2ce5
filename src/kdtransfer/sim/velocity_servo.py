"""Joint-velocity servo of the simulated Gen2: 100 Hz velocity commands, a 1 kHz torque loop.

The real Gen2 takes joint-velocity commands at 100 Hz through its API and closes the loop in
its actuators at 1 kHz. This module plays the actuators' part in simulation: a command
``q̇*`` (rad/s, from ``ControlOutput.qdot``) is held between controller ticks (zero-order hold)
and every physics step turns it into motor torques with a PI law on the velocity error plus
gravity compensation from the *controller's* model (not the simulated one, so an unknown pen
or arm mass shows up as a disturbance the integral has to absorb, as on the real arm):

    e = q̇* − q̇
    I ← clip(I + e·dt, ±τ̄ / K_i)            (rad; anti-windup: K_i·I never exceeds τ̄)
    τ = clip(g(q) + K_v e + K_i I, ±τ̄)       (N·m; τ̄ = ``robot.limits.torque``)

I = ∫ e dt = q_ref − q is the distance between the integrated command and the joint, so the
loop is a PD position servo on the integrated velocity command. Gains follow from a per-joint
nominal inertia Î_j (kg·m²), a bandwidth ω (rad/s) and a damping ratio ζ:

    K_v = 2 ζ ω Î_j   (N·m·s/rad),   K_i = ω² Î_j   (N·m/rad)

Defaults (:data:`NOMINAL_INERTIA`, ``omega = 60 rad/s``, ``zeta = 1``): Î is the diagonal of
M(q) at the drawing posture (armature included) rounded up, measured with
``robot.mass_matrix(start_posture(robot, xy=(-0.06, 0), height=0.002))`` =
(0.390, 0.490, 0.355, 0.0139, 0.0394, 0.0058) kg·m². That gives

    joint          1      2      3      4      5      6
    K_v N·m·s/rad  48.0   60.0   43.2   1.80   4.80   0.72
    K_i N·m/rad    1440   1800   1296   54.0   144    21.6

ω·dt = 0.06 at 1 kHz, well inside the sampled loop's stability region (K_v·dt/Î = 0.12).
Kinova does not publish its actuator gains; these are our choice for a stiff, well-damped loop.
Measured on the free arm in the drawing scene (``tests/scenarios/test_admittance_scenarios.py``,
a step of (0.1, −0.1, 0.1, 0.2, −0.2, 0.2) rad/s from rest 5 cm above the mat): every joint
at ≥ 63 % of its command after 20 ms and past it after 30 ms, overshoot 15–37 % at ≈ 50 ms
(the integral recovers the position lag: no position error once settled), within 1 % after
130 ms. Pressing on the mat through this
servo, the force rises at k_eff·v with k_eff ≈ 1.8e3 N/m at 0.3 N, 5.5e3 at 2 N and 7.6e3 at
6.3 N (contact and servo in series; measured with a 0.2 mm/s normal velocity command).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from kdtransfer.exceptions import ParameterError, SimulationError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ControlOutput
from kdtransfer.robot.model import RobotModel

# Diagonal of M(q) at the drawing posture, kg·m², rounded up (see the module docstring).
NOMINAL_INERTIA = (0.40, 0.50, 0.36, 0.015, 0.04, 0.006)
SERVO_BANDWIDTH_RAD_S = 60.0
SERVO_DAMPING_RATIO = 1.0
PHYSICS_DT_S = 1e-3


@dataclass(frozen=True)
class ServoGains:
    """Per-joint PI gains of the velocity servo.

    Attributes:
        kv: proportional gain on the velocity error, N·m·s/rad, shape (nv,).
        ki: integral gain, N·m/rad (torque per rad of integrated velocity error), shape (nv,).
    """

    kv: FloatArray
    ki: FloatArray

    def __post_init__(self) -> None:
        kv = np.asarray(self.kv, dtype=float)
        ki = np.asarray(self.ki, dtype=float)
        if kv.ndim != 1 or kv.shape != ki.shape:
            raise ParameterError("ServoGains kv and ki must be vectors of the same length")
        if not (np.all(np.isfinite(kv)) and np.all(np.isfinite(ki))):
            raise ParameterError("ServoGains must be finite")
        if np.any(kv < 0.0) or np.any(ki <= 0.0):
            raise ParameterError("ServoGains need kv >= 0 and ki > 0 (N·m·s/rad, N·m/rad)")
        object.__setattr__(self, "kv", kv)
        object.__setattr__(self, "ki", ki)

    @classmethod
    def from_bandwidth(
        cls,
        inertia: tuple[float, ...] | FloatArray = NOMINAL_INERTIA,
        omega: float = SERVO_BANDWIDTH_RAD_S,
        zeta: float = SERVO_DAMPING_RATIO,
    ) -> ServoGains:
        """K_v = 2ζωÎ, K_i = ω²Î for nominal inertias Î (kg·m²), ω in (0, 500] rad/s, ζ in
        (0, 5]."""
        if not (np.isfinite(omega) and 0.0 < omega <= 500.0):
            raise ParameterError(f"servo bandwidth omega must be in (0, 500] rad/s, got {omega}")
        if not (np.isfinite(zeta) and 0.0 < zeta <= 5.0):
            raise ParameterError(f"servo damping ratio zeta must be in (0, 5], got {zeta}")
        inertia = np.asarray(inertia, dtype=float)
        if inertia.ndim != 1 or not np.all(inertia > 0.0):
            raise ParameterError("servo nominal inertias must be a vector of positive kg·m²")
        return cls(kv=2.0 * zeta * omega * inertia, ki=omega**2 * inertia)


class VelocityServo:
    """The ``"velocity"`` command mode of the runner (see :mod:`kdtransfer.sim.command`):
    ``ControlOutput.qdot`` held between controller ticks and servoed to motor torques at every
    physics step.

    Args:
        robot: the controller's model (gravity compensation, torque limits); joint i of the
            robot is ``qpos[i]`` / ``qvel[i]`` of the simulation.
        dt: physics step, s (the servo's period).
        gains: :class:`ServoGains` (default ``ServoGains.from_bandwidth()``).
    """

    name = "velocity"
    inner_loop = True
    reads_kinematics = False  # ``actuate`` reads qpos and qvel only

    def __init__(
        self, robot: RobotModel, dt: float = PHYSICS_DT_S, gains: ServoGains | None = None
    ) -> None:
        if not isinstance(robot, RobotModel):
            raise ParameterError("VelocityServo needs a kdtransfer RobotModel")
        if not (isinstance(dt, (int, float)) and 1e-5 <= dt <= 1e-2):
            raise ParameterError(f"servo period dt must be in [1e-5, 1e-2] s, got {dt}")
        self.robot = robot
        self.nv = nv = robot.nv
        self.gains = ServoGains.from_bandwidth() if gains is None else gains
        if not isinstance(self.gains, ServoGains) or self.gains.kv.shape != (nv,):
            raise ParameterError(f"gains must be ServoGains with {nv} entries")
        self.dt = float(dt)
        self.tau_max = robot.limits.torque.copy()
        self.i_max = self.tau_max / self.gains.ki  # rad, anti-windup bound of the integral
        self.qdot_cmd = np.zeros(nv)  # rad/s, the held command
        self.integral = np.zeros(nv)  # rad, ∫ (q̇* − q̇) dt
        self.tau = np.zeros(nv)  # N·m, the last motor torque
        self._e = np.zeros(nv)
        self._model, self._pdata = robot.model, robot.model.createData()

    def reset(self) -> None:
        """Zero command, zero integral."""
        self.qdot_cmd[:] = 0.0
        self.integral[:] = 0.0
        self.tau[:] = 0.0

    def set(self, out: ControlOutput, ctrl: FloatArray) -> FloatArray:
        """Take a new velocity command from ``out.qdot`` (held until the next call).

        Returns the last motor torque (N·m). Raises SimulationError if the controller gave no
        finite (nv,) velocity command.
        """
        qdot = getattr(out, "qdot", None)
        if qdot is None or getattr(qdot, "shape", None) != (self.nv,):
            raise SimulationError(
                f"velocity command mode needs ControlOutput.qdot of shape ({self.nv},), got "
                f"{getattr(qdot, 'shape', type(qdot).__name__)}"
            )
        if not np.all(np.isfinite(qdot)):
            raise SimulationError(f"controller returned a non-finite velocity command {qdot}")
        self.qdot_cmd[:] = qdot
        return self.tau.copy()

    def actuate(self, d: object) -> None:
        """One servo step on the state of ``d`` (an MjData): writes ``d.ctrl``."""
        nv = self.nv
        d.ctrl[:nv] = self.torque(d.qpos[:nv], d.qvel[:nv])  # type: ignore[attr-defined]

    def torque(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """Advance the integral one step for state (q, v) and return the clipped torque, N·m."""
        e = self._e
        np.subtract(self.qdot_cmd, v, out=e)
        integ = self.integral
        integ += e * self.dt
        np.clip(integ, -self.i_max, self.i_max, out=integ)
        tau = self.tau
        tau[:] = pin.computeGeneralizedGravity(self._model, self._pdata, q)
        tau += self.gains.kv * e
        tau += self.gains.ki * integ
        np.clip(tau, -self.tau_max, self.tau_max, out=tau)
        return tau
