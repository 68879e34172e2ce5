"""Force feedback for the controller: the pen/surface force as a real sensor would report it.

Three sources (``Scenario.force_source``), each seeded, noisy and delayed:

* ``"wrist"`` — a 6-axis force/torque sensor between link 6 and the pen (MuJoCo's
  ``wrist_force`` at site ``pen_mount``). It measures the force f_s the hand exerts on the pen,
  in the sensor frame. Quasi-static pen balance gives the surface force on the pen
  ``f = −R f_s − m̂ g`` with the *nominal* pen mass m̂ (an unknown pen mass therefore shows up as
  a force error, as on a real tool); the pen's inertial force is neglected. R f_s, the reading
  in world axes, is the engine's ``wrist_force`` (:mod:`kdtransfer.sim.engine`): in MuJoCo
  the force part of the pen body's ``cfrc_int``, where MuJoCo computes the sensor from (the
  sensor is its rotation into the site frame; the two agree to within 1e-12 N,
  ``tests/sim/test_sim_sensors.py``); in Drake the pen weld's reaction force. White noise
  ``noise_std`` (N, per axis; default 0.03 N, like a small strain-gauge F/T sensor), drawn in
  world axes: isotropic white noise has the same distribution in every frame, so this is the
  sensor-frame noise of a real sensor without rotating it every step. A transport delay
  (default 1 ms).
* ``"joint_torque"`` — what a real Gen2 has: an estimate from its joint torque sensors. We model
  a momentum observer on an exact model, whose residual is the external joint torque low-passed
  at the observer bandwidth, ``ṙ = K_O (τ_ext + n_τ − r)`` with K_O = 2π·``bandwidth``
  (default 50 Hz). τ_ext is the engine's ``constraint_torque`` (MuJoCo's ``qfrc_constraint``,
  Drake's generalised contact forces) plus ``g_model(q) − g_true(q)`` when the
  simulated masses differ from the model (pen or arm mass perturbations); n_τ is white
  torque-sensor noise ``noise_std`` (N·m per joint, default 0.05). The tip force follows by
  least squares through the tip position Jacobian, ``f = (J Jᵀ)⁻¹ J r``. Default delay 2 ms.
* ``"mat"`` — the simulated mat's F_r (sum of cells, its own frame rate, noise and latency,
  see :mod:`kdtransfer.sim.mat`); normal force only, no tangential force.

The controller receives the force along the normal it *believes* in (its nominal surface frame)
as ``RobotState.force``, clipped at 0 (≥ 0 by contract), and the in-plane part as
``RobotState.tangential`` (None for the mat). Every measurement is at least one physics step old:
the force at step k is the one the engine computed while integrating step k − 1.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel
from kdtransfer.robot.pen import PenTool
from kdtransfer.sim.engine import SimEngine
from kdtransfer.sim.mat import SimulatedMat

FORCE_SOURCES = ("wrist", "joint_torque", "mat")


@dataclass(frozen=True)
class SensorSpec:
    """Noise and delay of a force source (units depend on the source, see the module docstring).

    Attributes:
        noise_std: white-noise std: N per axis ("wrist"), N·m per joint ("joint_torque");
            not used by "mat" (its noise is per cell, in :class:`MatSpec`).
        delay: transport delay, s, rounded to physics steps (at least one step); for "mat"
            it is added to the mat's own latency.
        bandwidth: observer bandwidth, Hz ("joint_torque"); first-order low-pass of the
            reading for "wrist" if given (None = unfiltered).
    """

    noise_std: float = 0.0
    delay: float = 0.001
    bandwidth: float | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.noise_std) and 0.0 <= self.noise_std <= 10.0):
            raise ParameterError(f"SensorSpec.noise_std must be in [0, 10], got {self.noise_std}")
        if not (np.isfinite(self.delay) and 0.0 <= self.delay <= 1.0):
            raise ParameterError(f"SensorSpec.delay must be in [0, 1] s, got {self.delay}")
        if self.bandwidth is not None and not (0.1 <= self.bandwidth <= 1e4):
            raise ParameterError(
                f"SensorSpec.bandwidth must be None or in [0.1, 1e4] Hz, got {self.bandwidth}"
            )


DEFAULT_SENSORS = {
    "wrist": SensorSpec(noise_std=0.03, delay=0.001, bandwidth=None),
    "joint_torque": SensorSpec(noise_std=0.05, delay=0.002, bandwidth=50.0),
    "mat": SensorSpec(noise_std=0.0, delay=0.0, bandwidth=None),
}


def default_sensor(source: str) -> SensorSpec:
    """The default :class:`SensorSpec` of a force source."""
    if source not in DEFAULT_SENSORS:
        raise ParameterError(f"force_source must be one of {FORCE_SOURCES}, got {source!r}")
    return DEFAULT_SENSORS[source]


class _Delayed:
    """Ring of per-tick values; ``get(i)`` returns the one put at tick ``i − lag`` (lag >= 1)."""

    def __init__(self, lag: int, empty: object) -> None:
        self.lag = max(1, lag)
        self.n = self.lag + 1
        self.buf: list[object] = [empty] * self.n
        self.empty = empty

    def put(self, i: int, value: object) -> None:
        self.buf[i % self.n] = value

    def get(self, i: int) -> Any:
        j = i - self.lag
        return self.empty if j < 0 else self.buf[j % self.n]


class ForceSource:
    """Base: ``record(i)`` after each physics step, ``read(i)`` at a control tick.

    Both read the live arrays of the :class:`~kdtransfer.sim.engine.SimEngine` given at
    construction. ``read`` returns
    ``(normal_force, tangential)`` in the nominal surface frame; ``tangential`` is None or the
    reused (2,) array ``tangential_out`` (overwritten by the next read).
    """

    name = "base"
    has_tangential = True
    reads_kinematics = False  # True: ``read`` needs the engine's kinematics of this step

    def __init__(self, nominal: SurfaceFrame) -> None:
        r = nominal.rotation
        # rows of Rᵀ: surface x, y, n̂ in world coordinates
        self._axes = tuple(tuple(float(v) for v in r[:, k]) for k in range(3))
        self._axes9 = tuple(v for axis in self._axes for v in axis)
        self.tangential_out = np.zeros(2)

    def record(self, i: int) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def read(self, i: int) -> tuple[float, FloatArray | None]:
        raise NotImplementedError  # pragma: no cover - interface

    def _project(self, f0: float, f1: float, f2: float) -> tuple[float, FloatArray]:
        (x0, x1, x2), (y0, y1, y2), (n0, n1, n2) = self._axes
        tan = self.tangential_out
        tan[0] = x0 * f0 + x1 * f1 + x2 * f2
        tan[1] = y0 * f0 + y1 * f1 + y2 * f2
        fn = n0 * f0 + n1 * f1 + n2 * f2
        return (fn if fn > 0.0 else 0.0), tan


class WristForceSource(ForceSource):
    """Wrist F/T sensor with nominal pen-weight compensation (see the module docstring)."""

    name = "wrist"

    def __init__(
        self,
        engine: SimEngine,
        nominal: SurfaceFrame,
        spec: SensorSpec,
        nominal_pen_mass: float,
        dt: float,
        n_ticks: int,
        rng: np.random.Generator,
    ) -> None:
        super().__init__(nominal)
        # R f_s: the engine's wrist force, world axes (a live view, e.g. into MjData)
        self._fw = memoryview(engine.wrist_force)  # type: ignore[arg-type]
        w = -nominal_pen_mass * np.asarray(engine.gravity, dtype=float)  # −m̂ g
        noise = spec.noise_std * rng.standard_normal((n_ticks + 1, 3))
        # per tick, in the nominal frame (rows x, y, n̂): the weight compensation minus the
        # noise, P (w − n_k) with P = Rᵀ of the nominal surface (linear, so projecting before
        # the filter below gives the filter's output projected)
        axes = np.array(self._axes)
        self._offset = ((w - noise) @ axes.T).tolist()
        # delay line of (normal, tangential x, y) in the nominal frame, ``lag`` steps deep
        self._lag = max(1, round(spec.delay / dt))
        self._ring_n = self._lag + 1
        empty = self._project(0.0, 0.0, 0.0)  # what is read before the first reading
        self._empty = (empty[0], *empty[1].tolist())
        self._ring = [self._empty] * self._ring_n
        # writes through this view go to the array handed to the controller
        self._mtan = memoryview(self.tangential_out)  # type: ignore[arg-type]
        bw = spec.bandwidth
        self._alpha = 1.0 if bw is None else 1.0 - float(np.exp(-2 * np.pi * bw * dt))
        self._state = (0.0, 0.0, 0.0)

    def record(self, i: int) -> None:
        """This step's reading → surface force in the nominal frame, filtered, queued:
        ``P f = P (w − n_k) − P (R f_s)`` with w = −m̂ g, the first term tabulated per tick."""
        c0, c1, c2 = self._fw.tolist()
        b0, b1, b2 = self._offset[i]
        x0, x1, x2, y0, y1, y2, n0, n1, n2 = self._axes9
        fx = b0 - (x0 * c0 + x1 * c1 + x2 * c2)
        fy = b1 - (y0 * c0 + y1 * c1 + y2 * c2)
        fn = b2 - (n0 * c0 + n1 * c1 + n2 * c2)
        al = self._alpha
        if al < 1.0:
            sx, sy, sn = self._state
            fx, fy, fn = sx + al * (fx - sx), sy + al * (fy - sy), sn + al * (fn - sn)
            self._state = (fx, fy, fn)
        self._ring[i % self._ring_n] = (fn if fn > 0.0 else 0.0, fx, fy)

    def read(self, i: int) -> tuple[float, FloatArray | None]:
        j = i - self._lag
        fn, self._mtan[0], self._mtan[1] = self._ring[j % self._ring_n] if j >= 0 else self._empty
        return fn, self.tangential_out


def gravity_error(
    robot: RobotModel, tool_mass: float | None, arm_mass_scale: float
) -> tuple[pin.Model, pin.Data] | None:
    """A Pinocchio model with the *simulated* masses, or None when they equal the nominal ones.

    Needs a :class:`~kdtransfer.robot.kinova.KinovaGen2` (it knows its link inertias without the
    pen); other robots get None (no correction).
    """
    if tool_mass is None and arm_mass_scale == 1.0:
        return None
    arm = getattr(robot, "arm_inertias", None)
    pen = robot.pen
    if arm is None or pen is None:
        return None
    true_pen = pen
    if tool_mass is not None:
        true_pen = PenTool(tool_mass, pen.length, pen.radius, pen.tip_beyond_grasp)
    model = pin.Model(robot.model)
    for j in range(1, model.njoints):
        a = arm[j - 1]
        inertia = pin.Inertia(a.mass * arm_mass_scale, a.lever, a.inertia * arm_mass_scale)
        if j == model.njoints - 1:
            inertia = inertia + true_pen.inertia()
        model.inertias[j] = inertia
    return model, model.createData()


JACOBIAN_REFRESH_TICKS = 10  # the least-squares map from joint torque to tip force is re-made


class JointTorqueForceSource(ForceSource):
    """Tip force from joint torques through a momentum observer (see the module docstring).

    The map P = (J Jᵀ)⁻¹ J from the observer residual to the tip force is refreshed every
    ``JACOBIAN_REFRESH_TICKS`` reads (10 ms at 1 kHz: the tip moves < 1 mm in that time).
    """

    name = "joint_torque"
    reads_kinematics = True  # the Jacobian at the state being controlled

    def __init__(
        self,
        engine: SimEngine,
        nominal: SurfaceFrame,
        spec: SensorSpec,
        robot: RobotModel,
        true_model: tuple[pin.Model, pin.Data] | None,
        dt: float,
        n_ticks: int,
        rng: np.random.Generator,
    ) -> None:
        super().__init__(nominal)
        self.engine = engine
        nv = engine.nv
        self._qfrc = engine.constraint_torque
        self._qpos = engine.qpos
        self._noise = (spec.noise_std * rng.standard_normal((n_ticks + 1, nv))).tolist()
        bw = 50.0 if spec.bandwidth is None else spec.bandwidth
        self._alpha = 1.0 - float(np.exp(-2 * np.pi * bw * dt))
        self._line = _Delayed(round(spec.delay / dt), np.zeros(nv))
        self._ring = np.zeros((self._line.n, nv))
        self._ring_rows = list(self._ring)  # row views, the delay line's entries
        self.robot_model = robot.model
        self.robot_data = robot.model.createData()  # own data: the controller uses robot.data
        self.true_model = true_model
        self._r = [0.0] * nv  # the observer's residual, N·m, as Python floats
        self._tmp = np.zeros(nv)
        self._jac = np.zeros((3, nv))
        self._map = np.zeros((3, nv))
        self._reads = 0

    def record(self, i: int) -> None:
        """One observer step, r ← r + α (τ_ext + n_τ − r) with α = 1 − exp(−K_O·dt), elementwise
        in Python floats (at nv = 6 cheaper than NumPy's per-call overhead; same operations in
        the same order, so the same numbers)."""
        if self.true_model is None:
            ext = self._qfrc.tolist()
        else:
            tmp = self._tmp
            q = self._qpos  # already advanced by one step; g(q) changes negligibly in 1 ms
            np.add(self._qfrc, self._noise[i], out=tmp)
            tmp += pin.computeGeneralizedGravity(self.robot_model, self.robot_data, q)
            tmp -= pin.computeGeneralizedGravity(self.true_model[0], self.true_model[1], q)
            ext = tmp.tolist()
        al = self._alpha
        if self.true_model is None:
            self._r = r = [
                rj + ((e + n) - rj) * al
                for rj, e, n in zip(self._r, ext, self._noise[i], strict=False)
            ]
        else:
            self._r = r = [rj + (e - rj) * al for rj, e in zip(self._r, ext, strict=False)]
        row = self._ring_rows[i % self._line.n]
        row[...] = r
        self._line.put(i, row)

    def read(self, i: int) -> tuple[float, FloatArray | None]:
        r = self._line.get(i)
        if self._reads % JACOBIAN_REFRESH_TICKS == 0:
            jac = self._jac
            self.engine.tip_jacobian(jac)
            self._map[:] = np.linalg.solve(jac @ jac.T, jac)
        self._reads += 1
        f0, f1, f2 = (self._map @ r).tolist()
        return self._project(f0, f1, f2)


class MatForceSource(ForceSource):
    """The mat's F_r as force feedback: normal force only, at the mat's frame rate."""

    name = "mat"
    has_tangential = False

    def __init__(self, mat: SimulatedMat, nominal: SurfaceFrame, spec: SensorSpec, dt: float):
        super().__init__(nominal)
        self.mat = mat
        self.extra = round(spec.delay / dt)

    def record(self, i: int) -> None:
        return None  # the runner captures the mat frames

    def read(self, i: int) -> tuple[float, FloatArray | None]:
        return self.mat.available_sum(i - self.extra), None


def make_source(
    source: str,
    engine: SimEngine,
    nominal: SurfaceFrame,
    spec: SensorSpec | None,
    robot: RobotModel,
    mat: SimulatedMat,
    tool_mass: float | None,
    arm_mass_scale: float,
    dt: float,
    n_ticks: int,
    rng: np.random.Generator,
) -> ForceSource:
    """Build the force source named ``source`` (one of :data:`FORCE_SOURCES`)."""
    spec = default_sensor(source) if spec is None else spec
    if source == "wrist":
        pen_mass = robot.pen.mass if robot.pen is not None else engine.pen_mass
        return WristForceSource(engine, nominal, spec, pen_mass, dt, n_ticks, rng)
    if source == "joint_torque":
        true_model = gravity_error(robot, tool_mass, arm_mass_scale)
        return JointTorqueForceSource(engine, nominal, spec, robot, true_model, dt, n_ticks, rng)
    return MatForceSource(mat, nominal, spec, dt)
