"""Retiming: a drawn path (a filtered human track, a letter, a polyline) → a reference within
the arm's Cartesian limits, by a time-optimal parameterisation along arc length.

**Geometry** (:mod:`kdtransfer.tracking.path_geometry`): the path comes to rest at its ends, at
every *corner* (an input vertex turning by more than ``corner_angle_deg``, measured between
chords of ``corner_scale``) and at every *pause* of
the input (samples that do not move); in between it is resampled every ``ds`` of arc length and
rounded by a Gaussian along arc length that stays within ``tolerance`` of the input polyline.
Corners are drawn exactly (the pen stops there); smaller turns are rounded within ``tolerance``.

**Time law** (:mod:`kdtransfer.tracking.path_timing`): a speed limit curve from the speed
limit, the curvature (centripetal acceleration and jerk), an optional ``speed_cap`` (e.g.
:func:`kdtransfer.tracking.joint_speed.joint_speed_cap`, the joint-speed limits for a surface
pose) and, with ``timing="human"``, the human's own speed at that point of the path (so a
feasible demonstration keeps its pace and is only slowed where it must be); forward/backward
passes under a tangential acceleration bound; then a moving average over T_w that bounds the
jerk. The limits' shares: tangential and normal acceleration ``ACC_SHARE`` · ā each
(√2 · 0.7 < 1), jerk ``JERK_T_SHARE`` · j̄ from s⃛ and ``JERK_N_SHARE`` · j̄ from the
curvature terms, speed ``SPEED_SHARE`` · v̄.

**Check and repair.** The limits (and ``speed_cap``) are checked on the sampled arrays (jerk by
finite differences of the sampled acceleration). The jerk filter averages over T_w, so next to
a point where the limit curve dips (high curvature, a low cap) the pen can be slightly too fast:
where a sample exceeds a limit by a factor r, the limit curve is lowered by
max(r_v, √r_a, ∛r_j) · ``REPAIR_MARGIN`` over the arc length that sample's window covered, and
the path planned again (at most ``MAX_ATTEMPTS`` times). A result outside the limits is never
returned: :class:`~kdtransfer.exceptions.RetimingError` is raised.

**Human time.** Every reference sample carries the human time τ of the input at the same point
of the path (``RetimingReport.human_t``, averaged by the same window), through which the force
is carried. With ``timing="fastest"`` the path is drawn as fast as the limits allow and τ still
maps the force along the path.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import NonFiniteError, ParameterError, RetimingError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.tracking.limits import CartesianLimits
from kdtransfer.tracking.path_geometry import (
    PathPiece,
    moving,
    path_pieces,
    polyline_distance,
    stop_vertices,
)
from kdtransfer.tracking.path_timing import (
    V_FLOOR,
    Budget,
    TimeLaw,
    filtered,
    passes,
    speed_limit,
)
from kdtransfer.tracking.reference import Reference

SpeedCap = Callable[[FloatArray, FloatArray], FloatArray]
SPEED_SHARE = 0.995
ACC_SHARE = 0.7
JERK_T_SHARE = 0.5
JERK_N_SHARE = 0.45
MAX_ATTEMPTS = 8
REPAIR_MARGIN = 1.05  # the curve is lowered 5 % more than the violation asks
CAP_SPACING_M = 2e-3  # m, the speed cap is evaluated every 2 mm of path (minimum of neighbours)
TIMINGS = ("human", "fastest")


@dataclass(frozen=True)
class RetimingReport:
    """What :func:`retime` did.

    Attributes:
        human_duration: duration of the input path, s.
        robot_duration: duration of the retimed motion (to rest), s.
        stretch_factor: ``robot_duration / human_duration`` (1 = real time).
        max_local_stretch: largest ratio human speed / planned speed where the plan is slower
            than the human (``timing="human"``; 1 when never slowed).
        stretched_intervals: human-time intervals (s, input clock) where the plan is more than
            1 % slower than the human.
        max_deviation: max over samples of ‖p(t) − p_h(τ(t))‖, m (against the input path at
            the sample's human time).
        rms_deviation: RMS of the same, m.
        max_path_distance: max distance of the samples to the input polyline, m.
        peak_speed, peak_acceleration, peak_jerk: maxima on the sampled arrays (m/s, m/s², m/s³;
            jerk by finite differences of the sampled acceleration).
        max_violation: per limit (``"speed"``, ``"acceleration"``, ``"jerk"``) the largest
            ``value - limit`` on the samples; <= 0 (always, else :func:`retime` raises).
        limits: the limits used.
        solve_time_s: wall time of the planning, s.
        attempts: plannings done (1 unless the sampled check lowered the shares).
        stops: points where the pen comes to rest (ends, corners, pauses).
        corners: input vertices treated as corners (turn > ``corner_angle_deg``).
        window_s: the jerk filter's window T_w, s.
        cap_limited_length: m of path where ``speed_cap`` is the binding speed limit.
        status: ``"ok"``, or ``"slowed by speed_cap"`` when the cap lowered the plan.
        human_t: human time τ (input clock) of every reference sample, s, (k,).
    """

    human_duration: float
    robot_duration: float
    stretch_factor: float
    max_local_stretch: float
    stretched_intervals: list[tuple[float, float]]
    max_deviation: float
    rms_deviation: float
    max_path_distance: float
    peak_speed: float
    peak_acceleration: float
    peak_jerk: float
    max_violation: dict[str, float]
    limits: CartesianLimits
    solve_time_s: float
    attempts: int
    stops: int
    corners: int
    window_s: float
    cap_limited_length: float
    status: str
    human_t: FloatArray = field(repr=False)

    @property
    def within_limits(self) -> bool:
        """True if every sampled value respects its limit."""
        return all(v <= 0.0 for v in self.max_violation.values())


# ---------------------------------------------------------------------- validation
def _validate(t: ArrayLike, p: ArrayLike) -> tuple[FloatArray, FloatArray]:
    tt = np.asarray(t, dtype=float)
    pp = np.asarray(p, dtype=float)
    if tt.ndim != 1 or tt.size < 2:
        raise ShapeError(f"retime: t must be a (k,) array with k >= 2, got shape {tt.shape}")
    if pp.shape != (tt.size, 2):
        raise ShapeError(
            f"retime: p must have shape ({tt.size}, 2) (surface xy, m), got {pp.shape}"
        )
    if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(pp))):
        raise NonFiniteError(
            "retime: t and p must be finite; drop the frames the filter marked invalid first"
        )
    d = np.diff(tt)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0])
        raise ParameterError(
            f"retime: t must be strictly increasing; t[{i + 1}] = {tt[i + 1]!r} s is not after "
            f"t[{i}] = {tt[i]!r} s"
        )
    return tt, pp


def _positive(name: str, val: float) -> float:
    if not (isinstance(val, int | float) and math.isfinite(val) and val > 0):
        raise ParameterError(f"retime: {name} must be a finite number > 0, got {val!r}")
    return float(val)


# ---------------------------------------------------------------------- the human clock
@dataclass
class HumanClock:
    """When the input was where: its moving vertices with arrival/departure times (a pause is
    departure > arrival) and cumulative arc length."""

    v: FloatArray
    arrive: FloatArray
    depart: FloatArray
    cum: FloatArray

    @classmethod
    def of(cls, t: FloatArray, p: FloatArray) -> HumanClock:
        keep = moving(p)
        idx = np.flatnonzero(keep)
        arrive = t[idx]
        depart = np.concatenate([t[idx[1:] - 1], [t[-1]]])
        v = p[idx]
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(v, axis=0), axis=1))])
        return cls(v, arrive, depart, cum)

    def time_at(self, s: FloatArray) -> FloatArray:
        """τ at arc length ``s`` of the input polyline (linear on each segment, moving part)."""
        j = np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, self.cum.size - 2)
        seg = np.maximum(self.cum[j + 1] - self.cum[j], 1e-300)
        u = np.clip((s - self.cum[j]) / seg, 0.0, 1.0)
        return self.depart[j] + u * (self.arrive[j + 1] - self.depart[j])

    def window_at(self, s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(arrival, departure) τ of the human at arc length ``s``: equal except at a pause
        vertex (within 1e-9 m), where the human stayed from arrival to departure."""
        hi = self.time_at(s)
        j = np.clip(np.searchsorted(self.cum, s), 1, self.cum.size - 1)
        j = np.where(np.abs(self.cum[j - 1] - s) < np.abs(self.cum[j] - s), j - 1, j)
        at = np.abs(self.cum[j] - s) <= 1e-9
        return np.where(at, self.arrive[j], hi), np.where(at, self.depart[j], hi)

    def speed_at(self, s: FloatArray) -> FloatArray:
        """The human's speed on the segment holding arc length ``s``, m/s."""
        j = np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, self.cum.size - 2)
        return (self.cum[j + 1] - self.cum[j]) / (self.arrive[j + 1] - self.depart[j])


# ---------------------------------------------------------------------- planning
def _budget(lim: CartesianLimits) -> Budget:
    return Budget(
        v_max=SPEED_SHARE * lim.max_speed,
        a_t=ACC_SHARE * lim.max_acceleration,
        a_n=ACC_SHARE * lim.max_acceleration,
        j_t=JERK_T_SHARE * lim.max_jerk,
        j_n=JERK_N_SHARE * lim.max_jerk,
    )


def _cap_values(piece: PathPiece, cap: SpeedCap) -> FloatArray:
    """``cap`` at the piece's samples: evaluated every CAP_SPACING_M, the minimum of the two
    neighbouring evaluations in between."""
    n = max(2, math.ceil(piece.length / CAP_SPACING_M) + 1)
    s = np.linspace(0.0, piece.length, n)
    k = np.clip(np.searchsorted(piece.s, s), 0, piece.s.size - 1)
    c = np.asarray(cap(piece.p[k], piece.tangent[k]), dtype=float).reshape(-1)
    if c.shape != (n,) or not np.all(c >= 0):
        raise ParameterError(f"retime: speed_cap must return ({n},) speeds >= 0 m/s")
    lo = np.minimum(c[:-1], c[1:])
    j = np.clip(np.searchsorted(s, piece.s, side="right") - 1, 0, n - 2)
    return lo[j]


class _Planner:
    """The speed limit curves of all pieces on one global arc-length grid, the time law they
    give, and its local repair (module docstring)."""

    def __init__(self, pieces, clock, budget, cap, timing):
        self.pieces, self.clock, self.budget = pieces, clock, budget
        self.offsets = np.concatenate([[0.0], np.cumsum([pc.length for pc in pieces])])
        self.sizes = [pc.s.size for pc in pieces]
        self.s_glob = np.concatenate(
            [o + pc.s for o, pc in zip(self.offsets, pieces, strict=False)]
        )
        caps, lims, hs = [], [], []
        for pc in pieces:
            c_ext = _cap_values(pc, cap) if cap is not None else None
            caps.append(np.full(pc.s.size, np.inf) if c_ext is None else c_ext)
            lims.append(speed_limit(pc.kappa, pc.dkappa, budget, c_ext))
            hs.append(pc.source_arc(pc.p))
        self.cap = np.concatenate(caps)
        self.hard = np.concatenate(lims)
        if np.min(self.hard) < V_FLOOR:
            raise RetimingError(
                f"retime: the speed limit falls to {np.min(self.hard):.2e} m/s somewhere on the "
                f"path (speed_cap or curvature; at least {V_FLOOR} m/s is needed)"
            )
        self.human_s = np.concatenate(hs)
        self.human_v = (
            clock.speed_at(np.minimum(self.human_s, clock.cum[-1] - 1e-12))
            if timing == "human"
            else np.full(self.hard.size, np.inf)
        )
        self.lim = np.minimum(self.hard, self.human_v)

    def law(self, dwells) -> TimeLaw:
        profiles, k = [], 0
        for pc, n in zip(self.pieces, self.sizes, strict=True):
            h = float(pc.s[1] - pc.s[0])
            v = passes(self.lim[k : k + n], h, self.budget.a_t)
            profiles.append((pc.s, v, self.clock.time_at(self.human_s[k : k + n])))
            k += n
        return TimeLaw.build(profiles, dwells)

    def human_arc(self, s: FloatArray) -> FloatArray:
        """Input-polyline arc length at global (planned) arc lengths ``s`` (non-decreasing in
        ``s``, which the time law is)."""
        k = np.clip(np.searchsorted(self.offsets, s, side="right") - 1, 0, len(self.pieces) - 1)
        out = np.zeros(s.size)
        for i, pc in enumerate(self.pieces):
            m = k == i
            if m.any():
                out[m] = pc.source_arc(pc.evaluate(s[m] - self.offsets[i])[0])
        return np.minimum(out, self.clock.cum[-1])

    def cap_at(self, s: FloatArray) -> FloatArray:
        """``speed_cap`` at global arc lengths ``s`` (the grid's value to the left)."""
        k = np.clip(np.searchsorted(self.s_glob, s, side="right") - 1, 0, self.s_glob.size - 1)
        return np.minimum(self.cap[k], self.cap[np.minimum(k + 1, self.cap.size - 1)])

    def repair(self, law: TimeLaw, ts: FloatArray, window: float, need: FloatArray) -> None:
        """Lower the curve by ``need`` (> 1) over the arc length each violating sample's window
        covered, [s_u(t − T_w), s_u(t)]."""
        bad = np.flatnonzero(need > 1.0)
        edges = np.flatnonzero(np.diff(bad) > 1)
        for run in np.split(bad, edges + 1):
            lo = float(law.position(np.array([ts[run[0]] - window]))[0])
            hi = float(law.position(np.array([ts[run[-1]]]))[0])
            m = (self.s_glob >= lo - 1e-12) & (self.s_glob <= hi + 1e-12)
            self.lim[m] = np.maximum(self.lim[m] / (need[run].max() * REPAIR_MARGIN), V_FLOOR)

    def cap_limited_length(self) -> float:
        """m of path where the cap is the binding hard limit (below the speed limit)."""
        h = np.diff(self.s_glob, append=self.s_glob[-1])
        binding = (self.cap <= 1.0001 * self.hard) & (self.cap < self.budget.v_max)
        return float(np.sum(h[binding]))


def _evaluate(pieces: list[PathPiece], s: FloatArray, sd: FloatArray, sdd: FloatArray):
    """p, v = p' ṡ, a = p'' ṡ² + p' s̈ at global arc lengths ``s`` (pieces end to end)."""
    offs = np.concatenate([[0.0], np.cumsum([pc.length for pc in pieces])])
    k = np.clip(np.searchsorted(offs, s, side="right") - 1, 0, len(pieces) - 1)
    p = np.zeros((s.size, 2))
    d1 = np.zeros((s.size, 2))
    d2 = np.zeros((s.size, 2))
    for i, pc in enumerate(pieces):
        m = k == i
        if m.any():
            p[m], d1[m], d2[m] = pc.evaluate(s[m] - offs[i])
    v = d1 * sd[:, None]
    a = d2 * (sd**2)[:, None] + d1 * sdd[:, None]
    return p, v, a


def _force(force, force_t, tt: FloatArray, tau: FloatArray) -> FloatArray:
    if force is None:
        return np.zeros(tau.size)
    if np.ndim(force) == 0:
        return np.full(tau.size, max(0.0, float(force)))
    fv = np.asarray(force, dtype=float)
    ft = tt if force_t is None else np.asarray(force_t, dtype=float)
    if fv.ndim != 1 or ft.shape != fv.shape:
        raise ShapeError(f"retime: force {fv.shape} and its time stamps {ft.shape} must match")
    if not (np.all(np.isfinite(fv)) and np.all(np.isfinite(ft))):
        raise NonFiniteError("retime: force and force_t must be finite")
    return np.clip(np.interp(tau, ft, fv), 0.0, None)


STRETCH_WINDOW_S = 0.1  # s of human time over which the local stretch is measured


def _stretch(law: TimeLaw, t0: float, t1: float) -> tuple[list[tuple[float, float]], float]:
    """Human-time intervals where the plan spends > 1 % more time than the human over
    STRETCH_WINDOW_S, and the largest such ratio (robot time / human time per window)."""
    tau = law.tau + 1e-12 * np.arange(law.tau.size)  # strictly increasing for interp
    grid = np.arange(t0, max(t1 - STRETCH_WINDOW_S, t0) + 1e-12, STRETCH_WINDOW_S / 4)
    if grid.size == 0:
        return [], 1.0
    rt = np.interp(grid + STRETCH_WINDOW_S, tau, law.T) - np.interp(grid, tau, law.T)
    ratio = rt / STRETCH_WINDOW_S
    bad = ratio > 1.01
    out: list[tuple[float, float]] = []
    for i in np.flatnonzero(bad):
        a, b = float(grid[i]), float(grid[i] + STRETCH_WINDOW_S)
        if out and a <= out[-1][1]:
            out[-1] = (out[-1][0], b)
        else:
            out.append((a, b))
    return out, float(max(1.0, ratio.max()))


def _dot(tt, pp, force, force_t, lim, rate, start):
    """A path that never moves: the point held for the input's duration."""
    n = math.ceil((tt[-1] - tt[0]) * rate - 1e-9) + 1
    ts = tt[0] + np.arange(n) / rate
    tau = np.minimum(ts, tt[-1])
    ref = Reference(
        ts,
        np.tile(pp[0], (n, 1)),
        np.zeros((n, 2)),
        np.zeros((n, 2)),
        _force(force, force_t, tt, tau),
    )
    T = float(ts[-1] - ts[0])
    T_h = float(tt[-1] - tt[0])
    zero = {"speed": -lim.max_speed, "acceleration": -lim.max_acceleration, "jerk": -lim.max_jerk}
    return ref, RetimingReport(
        human_duration=T_h,
        robot_duration=T,
        stretch_factor=T / T_h,
        max_local_stretch=1.0,
        stretched_intervals=[],
        max_deviation=0.0,
        rms_deviation=0.0,
        max_path_distance=0.0,
        peak_speed=0.0,
        peak_acceleration=0.0,
        peak_jerk=0.0,
        max_violation=zero,
        limits=lim,
        solve_time_s=time.perf_counter() - start,
        attempts=1,
        stops=1,
        corners=0,
        window_s=0.0,
        cap_limited_length=0.0,
        status="ok",
        human_t=tau,
    )


# ---------------------------------------------------------------------- public entry point
def retime(
    t: ArrayLike,
    p: ArrayLike,
    force: ArrayLike | float | None = None,
    *,
    force_t: ArrayLike | None = None,
    limits: CartesianLimits | None = None,
    rate: float = 1000.0,
    tolerance: float = 1e-3,
    corner_angle_deg: float = 30.0,
    corner_scale: float = 1e-3,
    timing: str = "human",
    speed_cap: SpeedCap | None = None,
    ds: float = 2.5e-4,
) -> tuple[Reference, RetimingReport]:
    """Retime a drawn path into a :class:`Reference` that respects ``limits``.

    Args:
        t: time stamps of the input, s, (k,), strictly increasing, k >= 2.
        p: path in the surface frame, m, (k, 2) (e.g. :meth:`SurfaceCalibration.to_drawing`).
        force: normal force, N: None (zero), a scalar, or samples at ``force_t`` (default
            ``t``); carried through the human time τ of each sample and clipped at 0.
        force_t: time stamps of ``force``, s (input clock).
        limits: Cartesian limits (default ``CartesianLimits()``, the drawing limits).
        rate: sample rate of the reference, Hz (the controller rate).
        tolerance: largest distance of the rounded path from the input polyline, m.
        corner_angle_deg: an input vertex turning by more than this is a corner (a stop),
            the turn measured between chords of ``corner_scale`` m on either side (so a
            tracking hook or jitter shorter than that is rounded or slowed, not stopped at).
        corner_scale: m, see ``corner_angle_deg``; no corner lies closer than this to an end.
        timing: ``"human"`` — never faster than the input at the same point of the path;
            ``"fastest"`` — as fast as the limits allow.
        speed_cap: optional ``cap(points (n, 2), unit tangents (n, 2)) -> (n,)`` m/s, a speed
            bound along the path (e.g. :func:`~kdtransfer.tracking.joint_speed.joint_speed_cap`).
        ds: arc-length step of the planning grid, m.

    Returns:
        ``(reference, report)``; the reference starts at ``t[0]`` at rest on ``p[0]`` and ends
        at rest on ``p[-1]``.

    Raises:
        RetimingError: the sampled result would break a limit, or a cap is ~0 somewhere.
    """
    tt, pp = _validate(t, p)
    lim = limits if limits is not None else CartesianLimits()
    rate = _positive("rate", rate)
    tolerance = _positive("tolerance", tolerance)
    ds = _positive("ds", ds)
    corner_scale = _positive("corner_scale", corner_scale)
    if not (isinstance(corner_angle_deg, int | float) and 0.0 < corner_angle_deg < 180.0):
        raise ParameterError(
            f"retime: corner_angle_deg must be in (0, 180), got {corner_angle_deg!r}"
        )
    if timing not in TIMINGS:
        raise ParameterError(f"retime: timing must be one of {TIMINGS}, got {timing!r}")
    if ds > tolerance:
        raise ParameterError(f"retime: ds ({ds} m) must be <= tolerance ({tolerance} m)")
    t0h = float(tt[0])
    start = time.perf_counter()
    clock = HumanClock.of(tt, pp)
    dt = 1.0 / rate
    if clock.v.shape[0] < 2:  # a dot: hold the point for the input's duration
        return _dot(tt, pp, force, force_t, lim, rate, start)
    stops = stop_vertices(clock.v, math.radians(corner_angle_deg), corner_scale)
    corners = int(stops.size - 2)
    stop_set = set(stops.tolist())
    paused = [i for i in range(clock.v.shape[0]) if clock.depart[i] > clock.arrive[i]]
    stops = np.array(sorted(stop_set | set(paused)), dtype=np.int64)
    pieces = path_pieces(clock.v, stops, ds, tolerance)
    budget = _budget(lim)
    w = budget.window
    planner = _Planner(pieces, clock, budget, speed_cap, timing)
    dwells = [
        (
            clock.depart[stops[0]] - clock.arrive[stops[0]],
            clock.arrive[stops[0]],
            clock.depart[stops[0]],
        )
    ]
    for i in stops[1:]:
        d = float(clock.depart[i] - clock.arrive[i])
        dwells.append((max(w, d) if i != stops[-1] else d, clock.arrive[i], clock.depart[i]))
    attempts = 0
    while True:
        attempts += 1
        law = planner.law(dwells)
        n_s = math.ceil((law.duration + w) * rate - 1e-9) + 1
        ts = np.arange(n_s, dtype=float) * dt
        s, sd, sdd, tau = filtered(law, ts, w)
        ps, vs, as_ = _evaluate(pieces, s, sd, sdd)
        speed = np.linalg.norm(vs, axis=1)
        acc = np.linalg.norm(as_, axis=1)
        jerk = np.zeros(n_s)
        jerk[1:] = np.linalg.norm(np.diff(as_, axis=0), axis=1) / dt
        jerk[:-1] = np.maximum(jerk[:-1], jerk[1:])  # a difference blames both its samples
        ratios = (
            speed / np.minimum(lim.max_speed, planner.cap_at(s)),
            acc / lim.max_acceleration,
            jerk / lim.max_jerk,
        )
        worst = [float(r.max()) for r in ratios]
        if max(worst) <= 1.0:
            break
        if attempts >= MAX_ATTEMPTS:
            names = ("speed (or speed_cap)", "acceleration", "jerk")
            k = int(np.argmax(worst))
            raise RetimingError(
                f"retime: the sampled {names[k]} stays {worst[k]:.3f}x its limit after "
                f"{MAX_ATTEMPTS} plannings (expected <= 1); lower ds or raise rate"
            )
        # speed ∝ ṡ, acceleration ∝ ṡ² and jerk ∝ ṡ³ where the curvature terms dominate
        need = np.maximum.reduce([ratios[0], np.sqrt(ratios[1]), np.cbrt(ratios[2])])
        planner.repair(law, ts, w, need)
    # the human time at the pen's point of the path; inside a pause, the window's average
    lo, hi = clock.window_at(planner.human_arc(s))
    tau = np.clip(tau, lo, hi)
    solve = time.perf_counter() - start
    cap_len = planner.cap_limited_length() if speed_cap is not None else 0.0
    ps[-1], vs[-1], as_[-1] = pp[-1], 0.0, 0.0
    fs = _force(force, force_t, tt, tau)
    ref = Reference(ts + t0h, ps, vs, as_, fs)
    human = np.stack([np.interp(tau, tt, pp[:, c]) for c in range(2)], axis=1)
    dev = np.linalg.norm(ps - human, axis=1)
    stretched, max_stretch = _stretch(law, float(tt[0]), float(tt[-1]))
    T_r = float(ts[-1])
    T_h = float(tt[-1] - tt[0])
    return ref, RetimingReport(
        human_duration=T_h,
        robot_duration=T_r,
        stretch_factor=T_r / T_h,
        max_local_stretch=max_stretch,
        stretched_intervals=stretched,
        max_deviation=float(dev.max()),
        rms_deviation=float(np.sqrt(np.mean(dev**2))),
        max_path_distance=float(polyline_distance(ps, clock.v).max()),
        peak_speed=float(speed.max()),
        peak_acceleration=float(acc.max()),
        peak_jerk=float(jerk.max()),
        max_violation={
            "speed": float(speed.max() - lim.max_speed),
            "acceleration": float(acc.max() - lim.max_acceleration),
            "jerk": float(jerk.max() - lim.max_jerk),
        },
        limits=lim,
        solve_time_s=solve,
        attempts=attempts,
        stops=int(stops.size),
        corners=corners,
        window_s=w,
        cap_limited_length=cap_len,
        status="slowed by speed_cap" if cap_len > 0 else "ok",
        human_t=tau,
    )
