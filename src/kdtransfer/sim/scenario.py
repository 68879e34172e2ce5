"""The drawing task to simulate: reference, perturbations the controller is not told about, faults.

A :class:`Scenario` is immutable; derive variants with :meth:`Scenario.replace`. Field names of
the perturbations are part of the public API (``surface_offset``, ``surface_tilt_deg``,
``friction``, ``tool_mass``, ``controller_rate``); scripts rely on them.

**Clocks.** The runner starts the arm at rest ``start_height`` above the reference's first
contact point and holds the reference at that sample while the controller approaches and ramps
the force up; the *stroke clock* starts when the controller reports DRAW. Every fault time below
is in seconds on the stroke clock (time since drawing started); faults never fire before the
stroke has started.

**Faults.**

* ``surface_removed_at`` — the surface stops colliding at that time (the pen falls through).
* ``surface_step`` — ``(time, offset)``: the surface jumps ``offset`` m along its normal.
* ``sensor_dropout`` — ``(start, end)``: the force reading the controller gets is NaN
  (``sensor_dropout_mode="nan"``) or frozen at its last value (``"frozen"``).
* ``stale_reference`` — ``(start, end)``: the setpoint is not updated, its time stamp
  ``Setpoint.t`` is frozen.
* ``nan_reference`` — ``(start, end)``: every field of the setpoint but its time is NaN.
* ``force_step`` — ``(time, value)``: from that time to the end of the reference the setpoint
  force is ``value`` N.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.mjcf import PEN_FRICTION
from kdtransfer.robot.model import RobotModel
from kdtransfer.sim.mat import MatSpec
from kdtransfer.sim.sensors import FORCE_SOURCES, SensorSpec
from kdtransfer.sim.surfaces import SurfaceShape, true_frame
from kdtransfer.tracking.reference import Reference

PHYSICS_RATE_HZ = 1000.0  # MuJoCo step 1 ms (robot/mjcf.py TIMESTEP_S)
DROPOUT_MODES = ("nan", "frozen")
START_CLEARANCE_M = 0.003  # the pen starts at least this far above an untold surface
ForceProfile = float | Callable[[FloatArray], ArrayLike]


def min_jerk(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Minimum-jerk blend σ(s) = 10s³ − 15s⁴ + 6s⁵ on s ∈ [0, 1], with dσ/ds and d²σ/ds²."""
    s = np.clip(s, 0.0, 1.0)
    pos = s**3 * (10 - 15 * s + 6 * s**2)
    vel = 30 * s**2 * (1 - s) ** 2
    acc = 60 * s * (1 - s) * (1 - 2 * s)
    return pos, vel, acc


def line_reference(
    force: ForceProfile = 8.0,
    length: float = 0.12,
    duration: float = 3.0,
    centre: tuple[float, float] = (0.0, 0.0),
    sample_rate: float = PHYSICS_RATE_HZ,
) -> Reference:
    """A straight left-to-right stroke along surface x, minimum-jerk timed, at rest at both ends.

    x(t) = x_c − L/2 + L σ(t/T), y = y_c, with σ the minimum-jerk blend; v and a are its exact
    derivatives. ``force`` is a constant (N) or a function of the stroke time t ∈ [0, T]
    (array → array, N, every value >= 0).
    """
    if not (0.0 < length <= 0.3):
        raise ParameterError(f"line length must be in (0, 0.3] m, got {length}")
    if not (0.05 <= duration <= 120.0):
        raise ParameterError(f"line duration must be in [0.05, 120] s, got {duration}")
    if not (10.0 <= sample_rate <= 10_000.0):
        raise ParameterError(f"sample_rate must be in [10, 1e4] Hz, got {sample_rate}")
    n = round(duration * sample_rate) + 1
    t = np.linspace(0.0, duration, n)
    pos, vel, acc = min_jerk(t / duration)
    p = np.zeros((n, 2))
    v = np.zeros((n, 2))
    a = np.zeros((n, 2))
    p[:, 0] = centre[0] - length / 2 + length * pos
    p[:, 1] = centre[1]
    v[:, 0] = length / duration * vel
    a[:, 0] = length / duration**2 * acc
    if callable(force):
        f = np.asarray(force(t), dtype=float).reshape(-1)
        if f.shape != (n,):
            raise ParameterError(f"force profile must return shape ({n},), got {f.shape}")
    else:
        if not (math.isfinite(force) and force >= 0.0):
            raise ParameterError(f"force must be finite and >= 0 N, got {force}")
        f = np.full(n, float(force))
    return Reference(t, p, v, a, f)


def _window(name: str, w: Any) -> None:
    if w is None:
        return
    if len(w) != 2 or not all(math.isfinite(x) for x in w) or not (0.0 <= w[0] < w[1]):
        raise ParameterError(
            f"{name} must be None or (start, end) s with 0 <= start < end, got {w}"
        )


class OffMatWarning(UserWarning):
    """A stroke fed back by the mat leaves the mat's sensing area."""


def _warn_off_mat(ref: Reference, mat: MatSpec) -> None:
    """Warn when the pen, with ``force_source="mat"``, would leave the mat's cells (it then
    reads no force there and the controller loses contact)."""
    hx, hy = mat.rows * mat.pitch[0] / 2, mat.cols * mat.pitch[1] / 2
    drawn = ref.force > 0.0
    off = drawn & ((np.abs(ref.p[:, 0]) > hx) | (np.abs(ref.p[:, 1]) > hy))
    if off.any():
        i = int(np.flatnonzero(off)[0])
        warnings.warn(
            f"force_source='mat' but the stroke leaves the {2 * hx * 100:g} × {2 * hy * 100:g} cm "
            f"mat at t = {ref.t[i]:.3f} s (p = {ref.p[i].round(4).tolist()} m): no force is "
            "measured there and the stroke will abort",
            OffMatWarning,
            stacklevel=4,
        )


def _range(name: str, value: Any, lo: float, hi: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
        raise ParameterError(f"{name} must be in [{lo}, {hi}], got {value!r}")


@dataclass(frozen=True)
class Scenario:
    """One simulated drawing trial (see the module docstring for clocks and faults).

    Attributes:
        reference: the stroke (surface frame); None = ``line_reference()`` (12 cm, 8 N, 3 s).
        name: label used in reports.
        robot: the arm to simulate (None: the one given to ``simulate``, else the Gen2; a
            controller's own ``robot`` is only checked against it, see
            :func:`kdtransfer.sim.runner.resolve_robot`).
        surface: the drawing surface as the controller is told about it, world frame (None:
            the robot's ``default_surface()``); the scene places the surface and the mat there,
            and the start posture, the force feedback and the metrics use its frame.
        surface_offset: m along the normal, + = towards the pen (surface higher than believed).
        surface_tilt_deg: tilt of the surface about the in-plane axis of the nominal surface
            at ``surface_tilt_axis_deg``, through its origin, degrees, not told to the
            controller.
        surface_tilt_axis_deg: direction of the tilt axis from the nominal surface's x axis,
            degrees (90 = its own y axis, the default; for the default surface the world y
            axis; 0 = its x axis, i.e. across a stroke along x).
        surface_shape: ``"plane"``, ``"cylinder"`` or ``"sphere"`` (tangent to the tilted,
            offset plane at the nominal surface's origin; see :mod:`kdtransfer.sim.surfaces`).
        surface_radius: m, radius of the cylinder or sphere (>= 0.1).
        surface_axis_deg: in-plane direction of the cylinder's axis from surface x, degrees
            (90: along y, a stroke along x goes over its crown).
        friction: pen-on-surface sliding friction coefficient.
        tool_mass: simulated pen mass, kg (None = the model's 0.05 kg).
        surface_stiffness: MuJoCo solref (time constant s, damping ratio) of the contact
            (None = the MJCF's (0.02, 1)); smaller time constant = stiffer.
        surface_solimp: MuJoCo solimp (d0, d_width, width m[, midpoint, power]) of the contact
            (None = the MJCF's compliant pen tip; MuJoCo's default (0.9, 0.95, 0.001) is stiff).
        arm_mass_scale: simulated link masses and inertias relative to the model.
        controller_rate: Hz, 1000 (every physics step) or 100 (zero-order hold of 10 steps);
            any rate whose period is a whole number of 1 ms steps is accepted.
        force_source: "wrist", "joint_torque" or "mat" (see :mod:`kdtransfer.sim.sensors`).
        sensor: noise/delay of the force source (None = its defaults).
        mat: the simulated mat.
        start_height: m above the nominal surface where the arm starts, at rest (raised to
            3 mm above an untold surface that rises higher: :meth:`start_height_above_told`).
        start_q: joint angles (rad) the arm starts from, at rest, instead of the pen-vertical
            posture ``start_height`` above the first contact sample (None: that posture).
        approach_timeout: s the runner waits for the stroke to start before giving up, plus
            the time the approach needs to reach an untold surface below the told one and the
            onset ramp (:func:`approach_budget`).
        settle_time: s after the reference ends before the run stops at the latest.
        lift_clearance: m above the real surface at which a lifting pen ends the run.
    """

    reference: Reference | None = None
    name: str = "scenario"
    robot: RobotModel | None = None
    surface: SurfaceFrame | None = None
    surface_offset: float = 0.0
    surface_tilt_deg: float = 0.0
    surface_tilt_axis_deg: float = 90.0
    surface_shape: str = "plane"
    surface_radius: float | None = None
    surface_axis_deg: float = 90.0
    friction: float = PEN_FRICTION
    tool_mass: float | None = None
    surface_stiffness: tuple[float, float] | None = None
    surface_solimp: tuple[float, ...] | None = None
    arm_mass_scale: float = 1.0
    controller_rate: float = 1000.0
    force_source: str = "wrist"
    sensor: SensorSpec | None = None
    mat: MatSpec = field(default_factory=MatSpec)
    surface_removed_at: float | None = None
    surface_step: tuple[float, float] | None = None
    sensor_dropout: tuple[float, float] | None = None
    sensor_dropout_mode: str = "nan"
    stale_reference: tuple[float, float] | None = None
    nan_reference: tuple[float, float] | None = None
    force_step: tuple[float, float] | None = None
    start_height: float = 0.015
    start_q: tuple[float, ...] | None = None
    approach_timeout: float = 3.0
    settle_time: float = 1.0
    lift_clearance: float = 0.005

    def __post_init__(self) -> None:
        if self.reference is not None and not isinstance(self.reference, Reference):
            raise ParameterError("Scenario.reference must be a kdtransfer Reference or None")
        if self.robot is not None and not isinstance(self.robot, RobotModel):
            raise ParameterError(
                f"Scenario.robot must be a kdtransfer RobotModel or None, got "
                f"{type(self.robot).__name__}"
            )
        if self.surface is not None and not isinstance(self.surface, SurfaceFrame):
            raise ParameterError(
                f"Scenario.surface must be a SurfaceFrame or None, got "
                f"{type(self.surface).__name__}"
            )
        _range("surface_offset", self.surface_offset, -0.05, 0.05)
        _range("surface_tilt_deg", self.surface_tilt_deg, -30.0, 30.0)
        _range("surface_tilt_axis_deg", self.surface_tilt_axis_deg, -360.0, 360.0)
        _range("surface_axis_deg", self.surface_axis_deg, -360.0, 360.0)
        if self.surface_shape != "plane" and self.surface_radius is None:
            raise ParameterError(f"surface_shape {self.surface_shape!r} needs surface_radius (m)")
        self.true_shape()  # validates surface_shape and surface_radius
        _range("friction", self.friction, 0.0, 2.0)
        if self.tool_mass is not None:
            _range("tool_mass", self.tool_mass, 1e-3, 2.0)
        if self.surface_stiffness is not None:
            tc, zeta = self.surface_stiffness
            _range("surface_stiffness time constant", tc, 0.002, 1.0)
            _range("surface_stiffness damping ratio", zeta, 0.05, 10.0)
        if self.surface_solimp is not None:
            imp = tuple(self.surface_solimp)
            if len(imp) not in (3, 5):
                raise ParameterError("surface_solimp needs 3 or 5 numbers (d0, d_width, width ...)")
            _range("surface_solimp d0", imp[0], 0.0, 0.9999)
            _range("surface_solimp d_width", imp[1], 0.0, 0.9999)
            _range("surface_solimp width", imp[2], 0.0, 0.1)
        _range("arm_mass_scale", self.arm_mass_scale, 0.5, 2.0)
        _range("controller_rate", self.controller_rate, 1.0, PHYSICS_RATE_HZ)
        hold = PHYSICS_RATE_HZ / self.controller_rate
        if abs(hold - round(hold)) > 1e-9:
            raise ParameterError(
                f"controller_rate {self.controller_rate} Hz: 1000 Hz / rate must be a whole "
                "number of physics steps (e.g. 1000, 500, 100)"
            )
        if self.force_source not in FORCE_SOURCES:
            raise ParameterError(
                f"force_source must be one of {FORCE_SOURCES}, got {self.force_source!r}"
            )
        if self.force_source == "mat" and self.reference is not None:
            _warn_off_mat(self.reference, self.mat)
        if self.sensor is not None and not isinstance(self.sensor, SensorSpec):
            raise ParameterError("Scenario.sensor must be a SensorSpec or None")
        if not isinstance(self.mat, MatSpec):
            raise ParameterError("Scenario.mat must be a MatSpec")
        if self.surface_removed_at is not None:
            _range("surface_removed_at", self.surface_removed_at, 0.0, 1e4)
        for name in ("surface_step", "force_step"):
            val = getattr(self, name)
            if val is not None and len(val) != 2:
                raise ParameterError(f"{name} must be None or (time, value)")
        if self.surface_step is not None:
            _range("surface_step time", self.surface_step[0], 0.0, 1e4)
            _range("surface_step offset", self.surface_step[1], -0.05, 0.05)
        if self.force_step is not None:
            _range("force_step time", self.force_step[0], 0.0, 1e4)
            _range("force_step value", self.force_step[1], 0.0, 1e3)
        for name in ("sensor_dropout", "stale_reference", "nan_reference"):
            _window(name, getattr(self, name))
        if self.sensor_dropout_mode not in DROPOUT_MODES:
            raise ParameterError(
                f"sensor_dropout_mode must be one of {DROPOUT_MODES}, got "
                f"{self.sensor_dropout_mode!r}"
            )
        _range("start_height", self.start_height, 0.002, 0.1)
        if self.start_q is not None:
            q = tuple(float(x) for x in self.start_q)
            if not (q and all(math.isfinite(x) for x in q)):
                raise ParameterError(f"start_q must be None or finite joint angles, got {q}")
            object.__setattr__(self, "start_q", q)
        _range("approach_timeout", self.approach_timeout, 0.01, 60.0)
        _range("settle_time", self.settle_time, 0.0, 60.0)
        _range("lift_clearance", self.lift_clearance, 0.0, 0.1)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def line_drawing(
        cls,
        force: ForceProfile = 8.0,
        length: float = 0.12,
        duration: float = 3.0,
        centre: tuple[float, float] = (0.0, 0.0),
        robot: RobotModel | None = None,
        surface: SurfaceFrame | None = None,
        plan_joint_speed: bool = True,
        **fields: Any,
    ) -> Scenario:
        """A line along surface x centred on the mat (see :func:`line_reference`).

        ``force`` is a constant (N) or a profile ``f(t)`` of the stroke time; ``robot`` and
        ``surface`` choose the arm and where the surface is (see the attributes); ``fields``
        are any other Scenario fields (perturbations, faults, rate, force source ...). With
        ``plan_joint_speed`` a line too fast for the joint speed limits of ``robot`` (None: the
        Gen2) on ``surface`` (None: that robot's ``default_surface()``) is slowed
        (:func:`kdtransfer.sim.feasibility.feasible_line_duration`, with a
        ``JointSpeedWarning``); False draws it as asked (e.g. to test the controller's limits).
        """
        from kdtransfer.sim.feasibility import feasible_line_duration

        if plan_joint_speed:
            duration, _ = feasible_line_duration(
                length, duration, centre, surface=surface, robot=robot
            )
        ref = line_reference(force, length, duration, centre)
        fields.setdefault(
            "name",
            f"line {length * 100:g} cm" + (f" at {force:g} N" if not callable(force) else ""),
        )
        return cls(reference=ref, robot=robot, surface=surface, **fields)

    @classmethod
    def ramp_force(
        cls, f_start: float = 2.0, f_end: float = 8.0, duration: float = 3.0, **fields: Any
    ) -> Scenario:
        """A line whose force changes linearly from ``f_start`` to ``f_end`` N over the stroke."""
        for name, v in (("f_start", f_start), ("f_end", f_end)):
            _range(name, v, 0.0, 1e3)
        fields.setdefault("name", f"line, force ramp {f_start:g}→{f_end:g} N")
        return cls.line_drawing(
            force=lambda t: f_start + (f_end - f_start) * t / duration, duration=duration, **fields
        )

    @classmethod
    def sine_force(
        cls,
        mean: float = 5.0,
        amplitude: float = 3.0,
        frequency: float = 1.0,
        duration: float = 3.0,
        **fields: Any,
    ) -> Scenario:
        """A line with force ``mean + amplitude·sin(2π f t)`` N (requires amplitude <= mean).

        The reference changes at up to 2π f · amplitude N/s; a controller that rate-limits its
        force reference in DRAW (the hybrid controller's ``PhaseSettings.force_rate``) follows
        it undistorted only while that is below its rate limit. ``benchmarks/force_bandwidth.py``
        measures the gain and phase lag per frequency.
        """
        _range("mean", mean, 0.0, 1e3)
        _range("amplitude", amplitude, 0.0, mean)
        _range("frequency", frequency, 0.0, 50.0)
        fields.setdefault("name", f"line, force {mean:g}±{amplitude:g} N at {frequency:g} Hz")
        return cls.line_drawing(
            force=lambda t: mean + amplitude * np.sin(2 * np.pi * frequency * t),
            duration=duration,
            **fields,
        )

    @classmethod
    def from_reference(
        cls,
        reference: Reference,
        robot: RobotModel | None = None,
        surface: SurfaceFrame | None = None,
        **fields: Any,
    ) -> Scenario:
        """A scenario drawing a given :class:`Reference` (e.g. from the pipeline) with
        ``robot`` on ``surface`` (see the attributes)."""
        return cls(reference=reference, robot=robot, surface=surface, **fields)

    # ------------------------------------------------------------------ helpers
    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def resolved_reference(self) -> Reference:
        """The reference to draw (the default line if ``reference`` is None)."""
        return line_reference() if self.reference is None else self.reference

    @property
    def hold_steps(self) -> int:
        """Physics steps per controller tick (1 at 1 kHz, 10 at 100 Hz)."""
        return round(PHYSICS_RATE_HZ / self.controller_rate)

    def true_shape(self, nominal: SurfaceFrame | None = None) -> SurfaceShape:
        """The true surface's pose and shape (:class:`kdtransfer.sim.surfaces.SurfaceShape`):
        the perturbation fields applied to the ``nominal`` surface (the one the controller is
        told about; None: :attr:`surface`, else ``robot.default_surface()``, else the Gen2's
        mat). ``simulate`` passes the surface it resolved for the simulated robot."""
        if nominal is None:
            nominal = self.surface
        if nominal is None and self.robot is not None:
            nominal = self.robot.default_surface()
        frame = true_frame(
            self.surface_offset, self.surface_tilt_deg, self.surface_tilt_axis_deg, nominal
        )
        radius = math.inf if self.surface_radius is None else float(self.surface_radius)
        return SurfaceShape(frame, self.surface_shape, radius, float(self.surface_axis_deg))

    def _first_point(self, nominal: SurfaceFrame | None) -> tuple[SurfaceShape, float, float]:
        """(true shape, e, cos φ) at the told plane's first stroke point p₀: e the height of
        the true surface above p₀ along the told normal, −h / cos φ (h the signed distance of
        p₀ from the true shape, + = outside; exact for a plane), φ the angle between the
        normals."""
        if nominal is None:
            nominal = self.surface
        if nominal is None and self.robot is not None:
            nominal = self.robot.default_surface()
        if nominal is None:
            nominal = true_frame()  # the Gen2's mat
        shape = self.true_shape(nominal)
        ref = self.resolved_reference()
        positive = np.flatnonzero(ref.force > 0.0)
        xy = ref.p[int(positive[0]) if positive.size else 0]
        p0 = nominal.origin + nominal.rotation[:, :2] @ np.asarray(xy, dtype=float)
        cos = max(float(abs(shape.normal_at(p0) @ nominal.rotation[:, 2])), 0.1)
        return shape, -float(shape.distance(p0)) / cos, cos

    def start_height_above_told(self, nominal: SurfaceFrame | None = None) -> float:
        """m above the told plane's first stroke point where the runner starts the pen (when
        ``start_q`` is None): ``start_height``, raised where an untold surface rises so high
        that the pen would start less than c = min(``START_CLEARANCE_M``, start_height) above
        it, max(start_height, e + c) (e from :meth:`_first_point`; on the told surface, e = 0,
        it is start_height), so the pen never starts inside the surface (a +15° tilt about y
        puts the mat 16 mm above the told plane under the start of the 12 cm line)."""
        _, e, _ = self._first_point(nominal)
        h = float(self.start_height)
        return max(h, e + min(START_CLEARANCE_M, h))

    def approach_budget(self, nominal: SurfaceFrame | None = None) -> float:
        """s the runner waits for the stroke to start: ``approach_timeout`` plus the extra
        descent an untold surface asks for, max(0, −e) / (cos φ · v_touch) (e, φ from
        :meth:`_first_point`: the depth of the true surface below the told plane at the first
        stroke point, measured along its normal, over the cosine between the normals), with
        v_touch the hybrid controller's approach speed (``APPROACH_SPEED_M_S``, 10 mm/s: the
        impact-bounded speed at which the pen meets a surface); plus the onset ramp, F₀ / ḟ
        (F₀ the first positive reference force, ḟ the default ``PhaseSettings.force_rate``,
        20 N/s: 1.5 s for a 30 N stroke). A true surface at or above the told plane there adds
        no descent. It decides only when an unstarted run stops, never a started one."""
        from kdtransfer.control.hybrid.defaults import APPROACH_SPEED_M_S
        from kdtransfer.control.shared.phases import PhaseSettings

        _, e, cos = self._first_point(nominal)
        depth = max(0.0, -e) * cos  # along the true normal
        ref = self.resolved_reference()
        positive = np.flatnonzero(ref.force > 0.0)
        f0 = float(ref.force[int(positive[0])]) if positive.size else 0.0
        ramp = f0 / PhaseSettings().force_rate
        return float(self.approach_timeout + depth / (cos * APPROACH_SPEED_M_S) + ramp)

    @property
    def perturbed(self) -> bool:
        """Whether the simulated world differs from the controller's model."""
        return (
            self.surface_offset != 0.0
            or self.surface_tilt_deg != 0.0
            or self.surface_shape != "plane"
            or self.friction != PEN_FRICTION
            or self.tool_mass is not None
            or self.surface_stiffness is not None
            or self.surface_solimp is not None
            or self.arm_mass_scale != 1.0
        )
