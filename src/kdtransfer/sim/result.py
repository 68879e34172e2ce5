"""Per-tick logs of a simulated trial and the :class:`TrialResult` handed back by ``simulate``.

Logs are allocated once for the longest possible run (:class:`TickLog`), filled in place by the
runner and trimmed at the end. Rows are physics ticks (1 ms); at a controller rate below 1 kHz
the controller's quantities (τ, status, phase, setpoint, measured force) are held between its
ticks (zero-order hold) and ``ctrl_tick`` marks the ticks where it actually ran.

Enums are stored as small integer codes: ``status`` indexes :data:`STATUSES`, ``phase`` indexes
:data:`PHASES` (−1: the controller reports no phase).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase, ControllerStatus
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.sim.surfaces import SurfaceShape

STATUSES: tuple[ControllerStatus, ...] = tuple(ControllerStatus)
PHASES: tuple[ContactPhase, ...] = tuple(ContactPhase)
STATUS_CODE = {s: i for i, s in enumerate(STATUSES)}
PHASE_CODE = {p: i for i, p in enumerate(PHASES)}
NO_PHASE = -1

# (name, per-row shape, dtype) of every per-tick log
LOG_FIELDS: tuple[tuple[str, tuple[int | str, ...], Any], ...] = (
    ("t", (), float),  # s
    ("q", ("nv",), float),  # rad
    ("v", ("nv",), float),  # rad/s
    ("tau", ("nv",), float),  # N·m, the controller's own output
    ("ctrl_tick", (), bool),
    ("status", (), np.int8),
    ("flags", (), np.int32),  # int(ControlOutput.flags), a ControlFlag bit set (0: none)
    ("phase", (), np.int8),
    ("tip_pos", (3,), float),  # m, world
    ("tip_rot", (3, 3), float),  # world from tip
    ("contact_world", (3,), float),  # N, force of the surface on the pen, world
    ("measured_force", (), float),  # N, what the controller received
    ("measured_tangential", (2,), float),  # N (NaN when the source has none)
    ("mat_force", (), float),  # N, F_r of the latest captured mat frame (held)
    ("ref_clock", (), float),  # s, reference time that was sampled
    ("setpoint_p", (2,), float),  # m, surface frame
    ("setpoint_v", (2,), float),  # m/s
    ("setpoint_force", (), float),  # N
    ("setpoint_t", (), float),  # s (NaN: None)
)
HELD_FIELDS = (
    "tau",
    "status",
    "flags",
    "phase",
    "measured_force",
    "measured_tangential",
    "ref_clock",
    "setpoint_p",
    "setpoint_v",
    "setpoint_force",
    "setpoint_t",
)


class TickLog:
    """Preallocated per-tick arrays (one attribute per entry of :data:`LOG_FIELDS`)."""

    def __init__(self, n: int, nv: int) -> None:
        self.capacity = n
        for name, shape, dtype in LOG_FIELDS:
            full = (n, *(nv if s == "nv" else s for s in shape))
            setattr(self, name, np.zeros(full, dtype=dtype))

    def finish(self, n: int) -> dict[str, np.ndarray]:
        """Trim to ``n`` rows and forward-fill the controller's held quantities.

        The trimmed arrays are views of the buffers (no copy: a 10-minute run at 1 kHz holds
        ≈ 380 B per tick, ≈ 230 MB); the log must not be filled again afterwards.
        """
        out = {name: getattr(self, name)[:n] for name, _, _ in LOG_FIELDS}
        ticks = out["ctrl_tick"]
        if n and not ticks.all():
            src = np.maximum.accumulate(np.where(ticks, np.arange(n), 0))
            for name in HELD_FIELDS:
                out[name] = out[name][src]
        return out


@dataclass
class TrialResult:
    """Everything a simulated trial produced.

    Times are simulation seconds from the start (arm at rest above the surface).

    Attributes:
        scenario: the :class:`~kdtransfer.sim.Scenario` simulated; ``seed`` its noise seed.
        dt, controller_dt: physics step and control period, s.
        surface: the surface frame the controller was given (nominal).
        true_surface: where the surface really was at the start.
        t, q, v, tau, ctrl_tick, status, flags, phase, tip_pos, tip_rot, contact_world,
        measured_force, measured_tangential, mat_force, ref_clock, setpoint_p, setpoint_v,
        setpoint_force, setpoint_t: per-tick logs (see :data:`LOG_FIELDS`).
        height: (ticks,) m, pen tip above the real surface plane (negative: below it).
        mat_t, mat_frames, mat_sum: mat frames (frames, rows, cols) N at their capture times.
        stroke_start, stroke_end: s, when drawing started / the reference ended (NaN: never).
        events: fault name → time it was applied, s.
        warnings: MuJoCo warnings seen (name and count).
        wall_time: s spent in the simulation loop; ``metrics`` the numbers of
            :func:`kdtransfer.sim.metrics.compute_metrics`.
        stroke_failure: why the stroke never started ("" when it did), see
            :func:`kdtransfer.sim.metrics.stroke_failure`.
        surface_shape: the true surface's pose and shape (None: the plane ``true_surface``).
    """

    scenario: Any
    seed: int
    dt: float
    controller_dt: float
    surface: SurfaceFrame
    true_surface: SurfaceFrame
    t: FloatArray
    q: FloatArray
    v: FloatArray
    tau: FloatArray
    ctrl_tick: NDArray[np.bool_]
    status: NDArray[np.int8]
    flags: NDArray[np.int32]
    phase: NDArray[np.int8]
    tip_pos: FloatArray
    tip_rot: FloatArray
    contact_world: FloatArray
    measured_force: FloatArray
    measured_tangential: FloatArray
    mat_force: FloatArray
    ref_clock: FloatArray
    setpoint_p: FloatArray
    setpoint_v: FloatArray
    setpoint_force: FloatArray
    setpoint_t: FloatArray
    height: FloatArray
    mat_t: FloatArray
    mat_frames: FloatArray
    mat_sum: FloatArray
    stroke_start: float
    stroke_end: float
    events: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    wall_time: float = 0.0
    metrics: dict[str, float] = field(default_factory=dict)
    stroke_failure: str = ""
    surface_shape: SurfaceShape | None = None

    @property
    def n_ticks(self) -> int:
        return int(self.t.shape[0])

    @property
    def contact_force(self) -> FloatArray:
        """(ticks,) N, true normal force of the surface on the pen, along the real normal (at
        the pen tip's point of a curved surface)."""
        if self.surface_shape is None or self.surface_shape.shape == "plane":
            return self.contact_world @ self.true_surface.normal
        n = self.surface_shape.normal_at(self.tip_pos)
        return np.einsum("ij,ij->i", self.contact_world, n)

    @property
    def tip_surface(self) -> FloatArray:
        """(ticks, 3) m, pen tip in the nominal surface frame (x, y, height above it)."""
        s = self.surface
        return (self.tip_pos - s.origin) @ s.rotation

    @property
    def tip_true_surface(self) -> FloatArray:
        """(ticks, 3) m, pen tip in the true surface's coordinates (x, y on its tangent plane at
        the apex, height above the surface; :meth:`SurfaceShape.coordinates`); the coordinates
        the path metrics are scored in."""
        if self.surface_shape is not None:
            return self.surface_shape.coordinates(self.tip_pos)
        s = self.true_surface
        return (self.tip_pos - s.origin) @ s.rotation

    @property
    def statuses(self) -> list[ControllerStatus]:
        return [STATUSES[c] for c in self.status]

    @property
    def phases(self) -> list[ContactPhase | None]:
        return [None if c == NO_PHASE else PHASES[c] for c in self.phase]

    def phase_mask(self, *phases: ContactPhase) -> NDArray[np.bool_]:
        """Ticks in any of ``phases``."""
        return np.isin(self.phase, [PHASE_CODE[p] for p in phases])

    def status_mask(self, *statuses: ControllerStatus) -> NDArray[np.bool_]:
        """Ticks with any of ``statuses``."""
        return np.isin(self.status, [STATUS_CODE[s] for s in statuses])

    def summary(self) -> str:
        """One line per metric."""
        return "\n".join(f"{k:>28s}: {v:.6g}" for k, v in self.metrics.items())
