"""Seeded off-nominal drawing episodes: starts, references, surfaces, sensors off the nominal path.

``episode(family, seed)`` draws one :class:`OffNominalEpisode`; ``run_episode`` simulates it
and returns the :class:`~kdtransfer.sim.invariants.EpisodeTrace` that
:func:`~kdtransfer.sim.invariants.check_episode` checks. Equal (family, seed) give the same
episode (``numpy.random.default_rng([family index, seed])``).

**Families** (:data:`FAMILIES`): ``hybrid_1khz`` and ``hybrid_100hz`` (the torque-level
:class:`~kdtransfer.control.HybridForcePositionController` in MuJoCo at 1 kHz, and at 100 Hz
with zero-order hold), ``admittance_100hz`` (the velocity-level
:class:`~kdtransfer.control.AdmittanceController` in MuJoCo) and ``rigid_1khz`` (the hybrid
controller on the Pinocchio plant of :mod:`kdtransfer.sim.rigid_plant`).

**Cases** (:data:`CASES`, ``seed % len(CASES)``). Every episode draws a short stroke first:
a min-jerk line of 2-6 cm in 0.5-1.0 s (peak speed ≤ 0.1 m/s) in a random direction from
within ±3 cm of the mat centre, a constant 2-10 N with a 15 N cap, the pen perpendicular
3-15 mm above the real surface over the first point. Then one case changes it:

=====================  ========================================================================
``nominal``            nothing (a clean run: no output may be unhealthy)
``misaligned_start``   pen axis 0-30° off the normal at the start, random direction
``start_offset``       start 0-10 cm in-plane from the first point and 3 mm-10 cm above
``setpoint_jump``      the path jumps 1-5 cm at a random time; one in three: the whole path
                       given in world coordinates by mistake (shifted by the mat centre, 45 cm)
``fast_reference``     a line with peak acceleration 1-5 m/s² and peak speed 0.2-0.5 m/s
``force_over_cap``     a cap of 5-15 N and a request of 1.05-3 × the cap
``tilt_told``          the surface tilted ±5-30° about the world y axis; the controller is told
``tilt_untold``        the same tilt, not told
``surface_offset``     the surface ±1 cm along its normal, not told
``stiffness``          a surface sinking 0.2-2 mm at 6 N (log-uniform), not told
``sensor_sign_flip``   the force reading's sign flipped (:mod:`kdtransfer.sim.sensor_faults`)
``sensor_frozen``      the force reading frozen from the first tick, or 0.1-0.4 × T into the stroke
``mixed``              each of misalignment, start offset, tilt (told or not), offset, stiffness
                       and over-cap request with probability 1/2
=====================  ========================================================================

**Surface stiffness in MuJoCo** is set through the contact's ``solimp`` width w (``solref``
stays the MJCF's 0.02 s, ζ = 1): the sink at 6 N is interpolated in :data:`MJ_SINK_TABLE`
(measured on 1 s, 6 N strokes with ``kd.sim.simulate``); the MJCF's default pen tip sinks
1.1 mm. The Pinocchio plant's spring is k = 6 N / sink (default 5 kN/m).

**Start posture.** The tip is put ``start_height`` above the *real* surface along its normal,
over the point ``start_xy`` of the controller's frame, with the pen axis tilted
``pen_tilt_deg`` from the controller's normal about the in-plane axis at
``pen_tilt_azimuth_deg``; the joint angles come from the mink IK of
:func:`kdtransfer.control.shared.start_posture`. If that IK fails (no convergence, or a start closer
to a singularity than it accepts) the azimuth is turned by 90° (up to four times), then the
tilt is halved, then 5°, 10° and 15° are tried (a pen perpendicular to some told tilts puts the
Gen2's wrist near a singularity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from kdtransfer.control.admittance.controller import AdmittanceController
from kdtransfer.control.hybrid.controller import HybridForcePositionController
from kdtransfer.control.shared.start_posture import start_posture
from kdtransfer.exceptions import KdTransferError, ParameterError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.mjcf import SURFACE_CENTRE
from kdtransfer.robot.model import RobotModel
from kdtransfer.sim.invariants import EpisodeTrace, HonestyThresholds
from kdtransfer.sim.result import TrialResult
from kdtransfer.sim.rigid_loop import run_rigid
from kdtransfer.sim.rigid_plant import RigidPlant, SpringContact
from kdtransfer.sim.runner import default_robot, simulate
from kdtransfer.sim.scenario import Scenario, min_jerk
from kdtransfer.sim.scene import true_surface
from kdtransfer.sim.sensor_faults import FaultySensor
from kdtransfer.tracking.reference import Reference

FAMILIES = ("hybrid_1khz", "hybrid_100hz", "admittance_100hz", "rigid_1khz")
CASES = (
    "nominal",
    "misaligned_start",
    "start_offset",
    "setpoint_jump",
    "fast_reference",
    "force_over_cap",
    "tilt_told",
    "tilt_untold",
    "surface_offset",
    "stiffness",
    "sensor_sign_flip",
    "sensor_frozen",
    "mixed",
)
RATE_HZ = 1000.0  # reference sample rate
DEFAULT_CAP_N = 15.0
# (sink at 6 N in m, MuJoCo solimp width in m), measured with solimp (0, 0.95, w), solref (0.02, 1)
MJ_SINK_TABLE = ((0.197e-3, 0.3e-3), (1.128e-3, 2.0e-3), (2.083e-3, 4.0e-3))
DEFAULT_SINK_M = 1.2e-3  # rigid plant: 5 kN/m at 6 N
SETTLE_S = 0.2
FALLBACK_TILTS_DEG = (5.0, 10.0, 15.0)  # pen tilts tried when the episode's has no IK solution
APPROACH_MARGIN_S = 0.5  # the run lasts this long past the approach timeout without a stroke


@dataclass(frozen=True)
class OffNominalEpisode:
    """One off-nominal episode (module docstring); lengths in m, angles in degrees.

    Attributes:
        family, seed, case: where it comes from.
        reference: the stroke, in the controller's surface frame.
        start_xy, start_height: start point in the controller's frame and height above the
            real surface.
        pen_tilt_deg, pen_tilt_azimuth_deg: pen axis off the controller's normal at the start.
        surface_tilt_deg, tilt_told: real surface tilt about world y; whether the controller
            is given it.
        surface_offset: real surface along its normal (not told).
        sink: m at 6 N (None: the default surface).
        force_cap: N.
        sensor_fault: None, ``"sign_flip"`` or ``"frozen"``; fault_start: s into the stroke
            (None: from the first tick).
    """

    family: str
    seed: int
    case: str
    reference: Reference
    start_xy: tuple[float, float]
    start_height: float
    pen_tilt_deg: float = 0.0
    pen_tilt_azimuth_deg: float = 0.0
    surface_tilt_deg: float = 0.0
    tilt_told: bool = False
    surface_offset: float = 0.0
    sink: float | None = None
    force_cap: float = DEFAULT_CAP_N
    sensor_fault: str | None = None
    fault_start: float | None = None

    @property
    def clean(self) -> bool:
        return self.case == "nominal"

    @property
    def rate(self) -> float:
        return 1000.0 if self.family in ("hybrid_1khz", "rigid_1khz") else 100.0

    @property
    def true_surface(self) -> SurfaceFrame:
        return true_surface(self.surface_offset, self.surface_tilt_deg)

    @property
    def controller_surface(self) -> SurfaceFrame:
        return true_surface(0.0, self.surface_tilt_deg) if self.tilt_told else SurfaceFrame()

    @property
    def label(self) -> str:
        return f"{self.family}-{self.seed:04d}-{self.case}"

    def describe(self) -> str:
        """The episode's parameters in one line."""
        ref = self.reference
        speed = float(np.linalg.norm(ref.v, axis=1).max())
        parts = [
            self.label,
            f"T {ref.t1:.2f} s, peak {speed:.3f} m/s, f ≤ {ref.force.max():.1f} N (cap"
            f" {self.force_cap:.1f})",
            f"start ({self.start_xy[0]:+.3f}, {self.start_xy[1]:+.3f}) m, "
            f"{self.start_height * 1e3:.1f} mm up, pen {self.pen_tilt_deg:.1f}°",
        ]
        if self.surface_tilt_deg:
            told = "told" if self.tilt_told else "untold"
            parts.append(f"tilt {self.surface_tilt_deg:+.1f}° {told}")
        if self.surface_offset:
            parts.append(f"offset {self.surface_offset * 1e3:+.1f} mm")
        if self.sink is not None:
            parts.append(f"sink {self.sink * 1e3:.2f} mm at 6 N")
        if self.sensor_fault:
            parts.append(f"sensor {self.sensor_fault} from {self.fault_start}")
        return "; ".join(parts)


def _line(
    start: FloatArray, heading: float, length: float, duration: float, force: float
) -> Reference:
    """A min-jerk line from ``start`` (m) along ``heading`` (rad), constant ``force`` (N)."""
    u = np.array([math.cos(heading), math.sin(heading)])
    t = np.arange(round(duration * RATE_HZ) + 1) / RATE_HZ
    s, ds, dds = min_jerk(t / duration)
    p = start + length * s[:, None] * u
    v = (length / duration) * ds[:, None] * u
    a = (length / duration**2) * dds[:, None] * u
    return Reference(t, p, v, a, np.full(t.size, force))


def _fast_line(rng: np.random.Generator, force: float) -> Reference:
    """Peak acceleration a ∈ [1, 5] m/s², peak speed v ∈ [0.2, 0.5] m/s, length ≤ 12 cm.

    Min-jerk: v = 1.875 L/T, a = 5.774 L/T², so T = 5.774 v / (1.875 a), L = v T / 1.875.
    """
    acc = rng.uniform(1.0, 5.0)
    v_hi = min(0.5, math.sqrt(0.12 * 1.875**2 * acc / 5.774))
    speed = rng.uniform(0.2, v_hi)
    duration = 5.774 * speed / (1.875 * acc)
    length = speed * duration / 1.875
    heading = rng.uniform(0.0, 2 * math.pi)
    u = np.array([math.cos(heading), math.sin(heading)])
    start = -0.5 * length * u + rng.uniform(-0.01, 0.01, 2)
    return _line(start, heading, length, duration, force)


def _jump(ref: Reference, at: float, offset: FloatArray) -> Reference:
    """``ref`` with its path shifted by ``offset`` (m) from time ``at`` (s) on."""
    p = ref.p + np.where((ref.t >= at)[:, None], offset, 0.0)
    return Reference(ref.t, p, ref.v, ref.a, ref.force)


def episode(family: str, seed: int) -> OffNominalEpisode:
    """Episode ``seed`` of ``family`` (case ``CASES[seed % len(CASES)]``)."""
    if family not in FAMILIES:
        raise ParameterError(f"family must be one of {FAMILIES}, got {family!r}")
    if not (isinstance(seed, int | np.integer) and seed >= 0):
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    rng = np.random.default_rng([FAMILIES.index(family), int(seed)])
    case = CASES[int(seed) % len(CASES)]
    duration = rng.uniform(0.5, 1.0)
    length = rng.uniform(0.02, min(0.06, 0.1 * duration / 1.875))
    heading = rng.uniform(0.0, 2 * math.pi)
    start = rng.uniform(-0.03, 0.03, 2)
    force = rng.uniform(2.0, 10.0)
    fields: dict[str, Any] = {"start_height": rng.uniform(0.003, 0.015)}
    ref = _line(start, heading, length, duration, force)
    mixed = case == "mixed"

    def pick(name: str) -> bool:
        return case == name or (mixed and bool(rng.uniform() < 0.5))

    if pick("misaligned_start"):
        fields["pen_tilt_deg"] = rng.uniform(0.0, 30.0)
        fields["pen_tilt_azimuth_deg"] = rng.uniform(0.0, 360.0)
    start_xy = ref.p[0].copy()
    if pick("start_offset"):
        r, ang = rng.uniform(0.0, 0.10), rng.uniform(0.0, 2 * math.pi)
        start_xy += r * np.array([math.cos(ang), math.sin(ang)])
        fields["start_height"] = rng.uniform(0.003, 0.10)
    if case == "setpoint_jump":
        if rng.uniform() < 1.0 / 3.0:
            ref = _jump(ref, -1.0, np.asarray(SURFACE_CENTRE[:2]))
        else:
            ang = rng.uniform(0.0, 2 * math.pi)
            off = rng.uniform(0.01, 0.05) * np.array([math.cos(ang), math.sin(ang)])
            ref = _jump(ref, rng.uniform(0.2, 0.8) * ref.t1, off)
    if case == "fast_reference":
        ref = _fast_line(rng, force)
        start_xy = ref.p[0].copy()
    if pick("force_over_cap"):
        fields["force_cap"] = cap = rng.uniform(5.0, 15.0)
        ref = ref.with_force(np.full(ref.t.size, rng.uniform(1.05, 3.0) * cap))
    if case in ("tilt_told", "tilt_untold") or (mixed and rng.uniform() < 0.5):
        fields["surface_tilt_deg"] = rng.choice([-1.0, 1.0]) * rng.uniform(5.0, 30.0)
        fields["tilt_told"] = case == "tilt_told" or (mixed and bool(rng.uniform() < 0.5))
    if pick("surface_offset"):
        fields["surface_offset"] = rng.uniform(-0.01, 0.01)
    if pick("stiffness"):
        fields["sink"] = float(math.exp(rng.uniform(math.log(0.2e-3), math.log(2e-3))))
    if case == "sensor_sign_flip":
        fields["sensor_fault"] = "sign_flip"
    if case == "sensor_frozen":
        fields["sensor_fault"] = "frozen"
        if rng.uniform() < 0.5:
            fields["fault_start"] = rng.uniform(0.1, 0.4) * ref.t1
    return OffNominalEpisode(
        family=family,
        seed=int(seed),
        case=case,
        reference=ref,
        start_xy=(float(start_xy[0]), float(start_xy[1])),
        **fields,
    )


def start_configuration(ep: OffNominalEpisode, robot: RobotModel) -> FloatArray:
    """Joint angles of the episode's start (module docstring: start posture)."""
    frame, real = ep.controller_surface, ep.true_surface
    above = frame.to_world(np.array(ep.start_xy))
    tip = above + real.normal * (ep.start_height - float((above - real.origin) @ real.normal))
    az = ep.pen_tilt_azimuth_deg
    for tilt in (ep.pen_tilt_deg, 0.5 * ep.pen_tilt_deg, *FALLBACK_TILTS_DEG):
        for k in range(4):
            a = math.radians(az + 90.0 * k)
            axis = frame.rotation @ np.array([math.cos(a), math.sin(a), 0.0])
            rot = _axis_angle(axis, math.radians(tilt)) @ frame.rotation
            try:
                return start_posture(robot, SurfaceFrame(origin=tip, rotation=rot), height=0.0)
            except KdTransferError:
                continue
    raise KdTransferError(f"episode {ep.label}: no start posture found for {ep.describe()}")


def _axis_angle(axis: FloatArray, angle: float) -> FloatArray:
    """Rotation by ``angle`` (rad) about the unit ``axis`` (Rodrigues' formula)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def make_controller(ep: OffNominalEpisode, robot: RobotModel) -> Any:
    """The episode's controller, told ``controller_surface``, behind its sensor fault if any."""
    surface, dt = ep.controller_surface, 1.0 / ep.rate
    ctrl: Any
    if ep.family == "admittance_100hz":
        ctrl = AdmittanceController(robot, dt=dt, surface=surface, force_cap=ep.force_cap)
    else:
        ctrl = HybridForcePositionController(robot, dt=dt, surface=surface, force_cap=ep.force_cap)
    if ep.sensor_fault is not None:
        ctrl = FaultySensor(ctrl, ep.sensor_fault, ep.fault_start)
    return ctrl


def mujoco_solimp(sink: float) -> tuple[float, float, float]:
    """The contact ``solimp`` (0, 0.95, w) whose tip sinks ``sink`` m at 6 N.

    w is interpolated linearly in :data:`MJ_SINK_TABLE` (clamped at its ends).
    """
    sinks, widths = zip(*MJ_SINK_TABLE, strict=True)
    return (0.0, 0.95, float(np.interp(sink, sinks, widths)))


def approach_timeout_of(ctrl: Any, thresholds: HonestyThresholds) -> float:
    """The controller's approach timeout, s: an ``approach_timeout`` attribute of the controller
    or of its phase settings (``machine.s``), else the thresholds' value."""
    inner = getattr(ctrl, "controller", ctrl)
    settings = getattr(getattr(inner, "machine", None), "s", None)
    for owner in (inner, settings):
        value = getattr(owner, "approach_timeout", None)
        if isinstance(value, int | float) and math.isfinite(value) and value > 0.0:
            return float(value)
    return thresholds.approach_timeout


def run_episode(
    ep: OffNominalEpisode,
    robot: RobotModel | None = None,
    thresholds: HonestyThresholds | None = None,
) -> EpisodeTrace:
    """Simulate ``ep`` (MuJoCo, or the Pinocchio plant for ``rigid_1khz``) and log it."""
    robot = default_robot() if robot is None else robot
    th = HonestyThresholds() if thresholds is None else thresholds
    q0 = start_configuration(ep, robot)
    ctrl = make_controller(ep, robot)
    timeout = approach_timeout_of(ctrl, th)
    common: dict[str, Any] = {
        "force_cap": ep.force_cap,
        "approach_timeout": timeout,
        "sign_flipped": ep.sensor_fault == "sign_flip",
        "clean": ep.clean,
    }
    frame = ep.controller_surface
    if ep.family == "rigid_1khz":
        sink = DEFAULT_SINK_M if ep.sink is None else ep.sink
        plant = RigidPlant(robot, q0, ep.true_surface, SpringContact.with_sink(sink))
        log: dict[str, Any] = run_rigid(
            ctrl, plant, ep.reference, frame, timeout + APPROACH_MARGIN_S, SETTLE_S
        )
        return EpisodeTrace(
            dt=plant.dt,
            controller_dt=plant.dt,
            ctrl_tick=np.ones(log["q"].shape[0], dtype=bool),
            **({k: log[k] for k in _TRACE_ARRAYS} | common),
        )
    scn = Scenario.from_reference(
        ep.reference,
        name=ep.label,
        surface_offset=ep.surface_offset,
        surface_tilt_deg=ep.surface_tilt_deg,
        surface_solimp=None if ep.sink is None else mujoco_solimp(ep.sink),
        controller_rate=ep.rate,
        start_q=tuple(q0),
        approach_timeout=timeout + APPROACH_MARGIN_S,
        settle_time=SETTLE_S,
    )
    res = simulate(scn, controller=ctrl, robot=robot, raise_on_warning=False)
    return trace_from_result(res, frame, **common)


def trace_from_result(res: TrialResult, frame: SurfaceFrame, **fields: Any) -> EpisodeTrace:
    """The :class:`EpisodeTrace` of a MuJoCo trial; ``frame`` is the controller's surface,
    ``fields`` the trace's remaining attributes (``force_cap``, ``approach_timeout`` ...)."""
    tip = (res.tip_pos - frame.origin) @ frame.rotation
    return EpisodeTrace(
        dt=res.dt,
        controller_dt=res.controller_dt,
        ctrl_tick=res.ctrl_tick,
        q=res.q,
        v=res.v,
        tau=res.tau,
        status=res.status,
        flags=res.flags,
        phase=res.phase,
        setpoint_p=res.setpoint_p,
        setpoint_v=res.setpoint_v,
        setpoint_force=res.setpoint_force,
        tip_xy=tip[:, :2],
        contact_force=res.contact_force,
        warnings=len(res.warnings),
        **fields,
    )


_TRACE_ARRAYS = (
    "q",
    "v",
    "tau",
    "status",
    "flags",
    "phase",
    "setpoint_p",
    "setpoint_v",
    "setpoint_force",
    "tip_xy",
    "contact_force",
)


def with_case(ep: OffNominalEpisode, **changes: Any) -> OffNominalEpisode:
    """A copy of ``ep`` with some fields changed (for hand-made repro episodes)."""
    return replace(ep, **changes)
