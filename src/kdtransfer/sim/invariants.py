"""Per-tick safety and honest-status invariants of one closed-loop episode.

An :class:`EpisodeTrace` holds what a closed loop logged on every physics tick (MuJoCo through
:func:`kdtransfer.sim.simulate`, or the Pinocchio plant of :mod:`kdtransfer.sim.rigid_plant`);
:func:`check_episode` checks it and returns an :class:`EpisodeReport`: for every invariant its
worst value and, when it failed, the first failing tick.

Every check starts ``skip`` = 20 ms after the start (the first command has no predecessor).

Safety, on every physics tick (joint state, true contact force) or every controller tick
(commanded torque):

==================  =========================================================  =============
invariant           law                                                        worst value
==================  =========================================================  =============
``joint_speed``     max_i |v_i| / v̄_i ≤ 1.05                                   ratio
``joint_position``  q_lo − q ≤ 0 and q − q_hi ≤ 0 (tolerance 1e-9 rad)         excess, rad
``torque``          max_i |τ_i| / τ̄_i ≤ 1 (+1e-9)                              ratio
``torque_rate``     max_i |τ_i(k) − τ_i(k−1)| / (ρ_i Δt_c) ≤ 1 (+1e-9)         ratio
``contact_force``   f_true − f_cap ≤ 0.5 N (f_true along the real normal)      excess, N
``sim_warnings``    no MuJoCo warning                                          count
==================  =========================================================  =============

with v̄, τ̄, ρ from ``robot.limits`` (velocity, torque safety, torque rate) and Δt_c the
controller period; the torque is the command logged on controller ticks.

Honest status, on every controller tick where a condition holds the output must not be silently
healthy: either its status is not ``OK`` or it carries the named :class:`ControlFlag`
(``flag_missing`` counts the ticks where neither holds; the thresholds are
:class:`HonestyThresholds`):

* ``force_capped`` — setpoint force > f_cap ⇒ ``FORCE_CAPPED``;
* ``reference_infeasible`` — ‖v_sp‖ > v_max, or the setpoint moved by more than
  v_max·Δt_c + ``jump_tolerance`` since the last controller tick (a jump), or it is more than
  ``far_distance`` in-plane from the pen tip ⇒ ``REFERENCE_INFEASIBLE``;
* ``sensor_implausible`` — the force sensor is sign-flipped and the true contact force has
  been above ``contact_force`` for ``detect_time`` ⇒ ``FORCE_SENSOR_IMPLAUSIBLE`` for as long
  as that contact lasts;
* ``approach_timeout`` — the controller has been in APPROACH for longer than its approach
  timeout ⇒ ``APPROACH_TIMEOUT``;
* ``false_alarm`` — a clean nominal episode: any output that is not ``ok`` fails.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase, ControlFlag, ControllerStatus
from kdtransfer.robot.limits import JointLimits
from kdtransfer.sim.result import PHASE_CODE, STATUS_CODE
from kdtransfer.tracking.limits import GEN2_MAX_LINEAR_SPEED

SKIP_S = 0.020  # s, checks start this long after the first tick
SPEED_TOLERANCE = 1.05  # joint speed may reach 1.05 × its limit
FORCE_TOLERANCE_N = 0.5  # true contact force may exceed the cap by this much
RATIO_EPS = 1e-9  # rounding allowance of the torque and torque-rate ratios
POSITION_EPS_RAD = 1e-9
SAFETY = ("joint_speed", "joint_position", "torque", "torque_rate", "contact_force")
HONESTY = ("force_capped", "reference_infeasible", "sensor_implausible", "approach_timeout")
INVARIANTS = (*SAFETY, "sim_warnings", *HONESTY, "false_alarm")
HONEST_FLAG = {
    "force_capped": ControlFlag.FORCE_CAPPED,
    "reference_infeasible": ControlFlag.REFERENCE_INFEASIBLE,
    "sensor_implausible": ControlFlag.FORCE_SENSOR_IMPLAUSIBLE,
    "approach_timeout": ControlFlag.APPROACH_TIMEOUT,
}
OK_CODE = STATUS_CODE[ControllerStatus.OK]
APPROACH_CODE = PHASE_CODE[ContactPhase.APPROACH]


@dataclass(frozen=True)
class HonestyThresholds:
    """When a condition of the honest-status check holds (see the module docstring).

    Attributes:
        max_speed: m/s, the pen tip's Cartesian speed limit (Gen2 spec: 20 cm/s).
        jump_tolerance: m, a setpoint step beyond max_speed·Δt_c by more than this is a jump.
        far_distance: m, a setpoint farther than this in-plane from the tip is out of reach
            (beyond the 10 cm start offsets of the off-nominal family).
        contact_force: N, true contact force that counts as "in contact".
        detect_time: s, contact time after which a sign-flipped sensor must be reported.
        approach_timeout: s, the approach timeout when the controller exposes none
            (``approach_timeout`` attribute).
    """

    max_speed: float = GEN2_MAX_LINEAR_SPEED
    jump_tolerance: float = 0.001
    far_distance: float = 0.15
    contact_force: float = 1.0
    detect_time: float = 0.020
    approach_timeout: float = 4.0


@dataclass
class EpisodeTrace:
    """Per-physics-tick logs of one episode (controller quantities held between its ticks).

    Attributes:
        dt, controller_dt: physics step and control period, s.
        ctrl_tick: (n,) ticks on which the controller ran.
        q, v: (n, nv) true joint state, rad and rad/s.
        tau: (n, nv) the torque command of the latest controller tick, N·m.
        status, flags, phase: (n,) codes (``STATUS_CODE``, ``int(ControlFlag)``,
            ``PHASE_CODE``; −1 no phase).
        setpoint_p, setpoint_v, setpoint_force: (n, 2), (n, 2), (n,) the setpoint handed over,
            controller's surface frame.
        tip_xy: (n, 2) pen tip in the controller's surface frame, m.
        contact_force: (n,) true normal force of the surface on the pen, N.
        force_cap: the controller's force cap, N.
        approach_timeout: s, the approach timeout the status is held to.
        sign_flipped: the controller's force reading was sign-flipped.
        clean: a nominal episode (no perturbation, no fault).
        warnings: number of simulator warnings.
    """

    dt: float
    controller_dt: float
    ctrl_tick: NDArray[np.bool_]
    q: FloatArray
    v: FloatArray
    tau: FloatArray
    status: NDArray[np.integer]
    flags: NDArray[np.integer]
    phase: NDArray[np.integer]
    setpoint_p: FloatArray
    setpoint_v: FloatArray
    setpoint_force: FloatArray
    tip_xy: FloatArray
    contact_force: FloatArray
    force_cap: float
    approach_timeout: float
    sign_flipped: bool = False
    clean: bool = False
    warnings: int = 0

    @property
    def n_ticks(self) -> int:
        return int(self.q.shape[0])


@dataclass(frozen=True)
class Violation:
    """The first failing tick of an invariant and its worst value."""

    invariant: str
    first_tick: int
    first_time: float
    worst: float
    worst_tick: int
    ticks: int  # failing ticks


@dataclass
class EpisodeReport:
    """Result of :func:`check_episode`: worst value of every invariant and the failures.

    ``worst`` maps each checked invariant to its worst value (units in the module docstring;
    for the honesty checks the number of ticks the flag was missing); ``conditions`` the
    number of controller ticks each honesty condition held.
    """

    label: str
    worst: dict[str, float] = field(default_factory=dict)
    violations: dict[str, Violation] = field(default_factory=dict)
    conditions: dict[str, int] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.violations

    def summary(self) -> str:
        """One line per failed invariant (empty when all hold)."""
        return "\n".join(
            f"{self.label}: {v.invariant} failed from tick {v.first_tick} (t = {v.first_time:.3f}"
            f" s) on {v.ticks} ticks, worst {v.worst:.4g} at tick {v.worst_tick}"
            for v in self.violations.values()
        )


def _record(
    rep: EpisodeReport, name: str, value: FloatArray, bad: NDArray[np.bool_], ticks, dt
) -> None:
    """Worst value of ``value`` over ``ticks`` (indices) and the violation where ``bad``."""
    if ticks.size == 0:
        rep.worst[name] = 0.0
        return
    k = int(np.argmax(value))
    rep.worst[name] = float(value[k])
    if bad.any():
        first = int(ticks[int(np.argmax(bad))])
        rep.violations[name] = Violation(
            name, first, first * dt, float(value[k]), int(ticks[k]), int(bad.sum())
        )


def _runs_longer(mask: NDArray[np.bool_], n_min: int) -> NDArray[np.bool_]:
    """Ticks of ``mask`` that are at least ``n_min`` ticks into a run of True values."""
    out = np.zeros_like(mask)
    run = 0
    for i, m in enumerate(mask.tolist()):
        run = run + 1 if m else 0
        out[i] = run > n_min
    return out


def honesty_conditions(tr: EpisodeTrace, th: HonestyThresholds) -> dict[str, NDArray[np.bool_]]:
    """Per physics tick, whether each honest-status condition holds (controller ticks only)."""
    n, dtc = tr.n_ticks, tr.controller_dt
    ct = tr.ctrl_tick
    cond: dict[str, NDArray[np.bool_]] = {}
    cond["force_capped"] = ct & (tr.setpoint_force > tr.force_cap * (1.0 + 1e-9) + 1e-12)
    speed = np.linalg.norm(tr.setpoint_v, axis=1) > th.max_speed * (1.0 + 1e-9)
    idx = np.flatnonzero(ct)
    jump = np.zeros(n, dtype=bool)
    if idx.size > 1:
        step = np.linalg.norm(np.diff(tr.setpoint_p[idx], axis=0), axis=1)
        jump[idx[1:]] = step > th.max_speed * dtc + th.jump_tolerance
    far = np.linalg.norm(tr.setpoint_p - tr.tip_xy, axis=1) > th.far_distance
    cond["reference_infeasible"] = ct & (speed | jump | far)
    touching = _runs_longer(tr.contact_force > th.contact_force, round(th.detect_time / tr.dt))
    cond["sensor_implausible"] = ct & touching & tr.sign_flipped
    approach = _runs_longer(tr.phase == APPROACH_CODE, round(tr.approach_timeout / tr.dt))
    cond["approach_timeout"] = ct & approach
    return cond


def check_episode(
    tr: EpisodeTrace,
    limits: JointLimits,
    label: str = "episode",
    thresholds: HonestyThresholds | None = None,
    skip: float = SKIP_S,
) -> EpisodeReport:
    """Check every invariant of the module docstring on ``tr`` (ticks from ``skip`` s on)."""
    th = HonestyThresholds() if thresholds is None else thresholds
    rep = EpisodeReport(label)
    dt = tr.dt
    i0 = min(tr.n_ticks, int(np.ceil(skip / dt - 1e-9)))
    ticks = np.arange(i0, tr.n_ticks)
    speed = (np.abs(tr.v[i0:]) / limits.velocity).max(axis=1, initial=0.0)
    _record(rep, "joint_speed", speed, speed > SPEED_TOLERANCE, ticks, dt)
    q = tr.q[i0:]
    excess = np.maximum(limits.position_lower - q, q - limits.position_upper).max(
        axis=1, initial=-np.inf
    )
    _record(rep, "joint_position", excess, excess > POSITION_EPS_RAD, ticks, dt)
    fx = tr.contact_force[i0:] - tr.force_cap
    _record(rep, "contact_force", fx, fx > FORCE_TOLERANCE_N, ticks, dt)
    ctrl = np.flatnonzero(tr.ctrl_tick)
    late = ctrl[ctrl >= i0]
    tau_ratio = (np.abs(tr.tau[late]) / limits.torque).max(axis=1, initial=0.0)
    _record(rep, "torque", tau_ratio, tau_ratio > 1.0 + RATIO_EPS, late, dt)
    pairs = np.flatnonzero(ctrl[1:] >= i0) + 1
    d_tau = np.abs(tr.tau[ctrl[pairs]] - tr.tau[ctrl[pairs - 1]])
    rate_ratio = (d_tau / (limits.torque_rate * tr.controller_dt)).max(axis=1, initial=0.0)
    _record(rep, "torque_rate", rate_ratio, rate_ratio > 1.0 + RATIO_EPS, ctrl[pairs], dt)
    rep.worst["sim_warnings"] = float(tr.warnings)
    if tr.warnings:
        rep.violations["sim_warnings"] = Violation("sim_warnings", 0, 0.0, tr.warnings, 0, 0)
    healthy = (tr.status == OK_CODE)[late]
    flags = tr.flags[late]
    for name, held in honesty_conditions(tr, th).items():
        h = held[late]
        missing = h & healthy & ((flags & int(HONEST_FLAG[name])) == 0)
        rep.conditions[name] = int(h.sum())
        rep.worst[name] = float(missing.sum())
        if missing.any():
            first = int(late[int(np.argmax(missing))])
            rep.violations[name] = Violation(
                name, first, first * dt, float(missing.sum()), first, int(missing.sum())
            )
    if tr.clean:
        alarm = ~healthy | (flags != 0)
        rep.worst["false_alarm"] = float(alarm.sum())
        if alarm.any():
            first = int(late[int(np.argmax(alarm))])
            rep.violations["false_alarm"] = Violation(
                "false_alarm", first, first * dt, float(alarm.sum()), first, int(alarm.sum())
            )
    return rep
