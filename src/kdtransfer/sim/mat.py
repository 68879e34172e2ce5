"""The simulated Kitronyx MS9717 pressure mat: 16 × 10 force cells read from MuJoCo contacts.

The mat lies on the drawing surface, centred on the surface frame's origin, cell rows along the
surface x axis and columns along y. A frame ``F`` has shape (rows, cols) = (16, 10): ``F[i, j]``
is the normal force (N) on the cell whose centre is at surface coordinates

    x_i = (i − (rows − 1)/2) · pitch_x,   y_j = (j − (cols − 1)/2) · pitch_y.

As in the paper, the robot's force is the sum of the cells, ``F_r = Σ_ij F[i, j]``.

A contact's normal force is shared among cells by ``spread``:

* ``"bilinear"`` (default): among the four cell centres around the contact point with bilinear
  weights (a stand-in for the load spreading through the mat's cover layer); inside the sensing
  area the weights sum to one, so F_r equals the contact's normal force;
* ``"point"``: all of it on the cell containing the contact point.

Contacts outside the sensing area (``rows·pitch_x × cols·pitch_y``) are not sensed. Each loaded
cell then gets a multiplicative gain error ``1 + noise_rel·N(0, 1)`` per frame, readings below
``threshold`` read zero (the force-sensitive resistor's dead band), readings are rounded to
``resolution`` and clipped at ``cell_max``. Frames are captured every ``1/rate`` s and reach a
reader ``latency`` s later.

The MS9717's pitch, frame rate and noise are not published with the paper; the defaults
(10 mm pitch → a 160 × 100 mm sensing area, 100 frames/s, 2 % per-cell gain noise, 5 mN
counts, 20 mN dead band) are our assumptions for a resistive mat of this size, all configurable.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from kdtransfer.exceptions import ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray

SPREAD_MODES = ("bilinear", "point")
NOISE_BLOCK = 4096  # gain-noise draws taken from the generator at a time
SLOT_SIZE = 7  # numbers per contact of the surface contact sensor: found, force (3), pos (3)
_SENSOR_DATA = (
    (1 << int(mujoco.mjtConDataField.mjCONDATA_FOUND))
    | (1 << int(mujoco.mjtConDataField.mjCONDATA_FORCE))
    | (1 << int(mujoco.mjtConDataField.mjCONDATA_POS))
)


@dataclass(frozen=True)
class MatSpec:
    """Geometry, timing and noise of the simulated mat (see the module docstring).

    Attributes:
        rows: cells along the surface x axis (16 for the MS9717).
        cols: cells along the surface y axis (10).
        pitch: cell pitch (x, y), m.
        rate: frame rate, Hz; the physics step (1 ms) must divide the frame period.
        latency: s from a frame's capture until a reader sees it.
        noise_rel: relative gain noise of a loaded cell, per frame (std, dimensionless).
        resolution: N per count (readings are rounded to it; 0 = no rounding).
        threshold: N; cells reading less than this read 0.
        cell_max: N; saturation of one cell.
        spread: ``"bilinear"`` or ``"point"``.
    """

    rows: int = 16
    cols: int = 10
    pitch: tuple[float, float] = (0.01, 0.01)
    rate: float = 100.0
    latency: float = 0.01
    noise_rel: float = 0.02
    resolution: float = 0.005
    threshold: float = 0.02
    cell_max: float = 40.0
    spread: str = "bilinear"

    def __post_init__(self) -> None:
        if not (isinstance(self.rows, int) and isinstance(self.cols, int)):
            raise ParameterError("MatSpec.rows and .cols must be integers")
        if not (1 <= self.rows <= 256 and 1 <= self.cols <= 256):
            raise ParameterError(f"MatSpec rows, cols must be in [1, 256], got {self.shape}")
        px, py = (float(v) for v in self.pitch)
        if not (1e-4 <= px <= 0.1 and 1e-4 <= py <= 0.1):
            raise ParameterError(f"MatSpec.pitch must be in [1e-4, 0.1] m, got {self.pitch}")
        checks = (
            ("rate", self.rate, 0.1, 1000.0),
            ("latency", self.latency, 0.0, 1.0),
            ("noise_rel", self.noise_rel, 0.0, 1.0),
            ("resolution", self.resolution, 0.0, 10.0),
            ("threshold", self.threshold, 0.0, 10.0),
            ("cell_max", self.cell_max, 1e-3, 1e4),
        )
        for name, val, lo, hi in checks:
            if not (np.isfinite(val) and lo <= val <= hi):
                raise ParameterError(f"MatSpec.{name} must be in [{lo}, {hi}], got {val}")
        if self.spread not in SPREAD_MODES:
            raise ParameterError(
                f"MatSpec.spread must be one of {SPREAD_MODES}, got {self.spread!r}"
            )

    @property
    def shape(self) -> tuple[int, int]:
        return (self.rows, self.cols)

    @property
    def size(self) -> tuple[float, float]:
        """Sensing area (x, y), m."""
        return (self.rows * self.pitch[0], self.cols * self.pitch[1])

    def cell_centres(self) -> tuple[FloatArray, FloatArray]:
        """Cell-centre coordinates along x (rows,) and y (cols,) in the surface frame, m."""
        i = np.arange(self.rows) - (self.rows - 1) / 2
        j = np.arange(self.cols) - (self.cols - 1) / 2
        return np.asarray(i * self.pitch[0], dtype=float), np.asarray(
            j * self.pitch[1], dtype=float
        )


def cell_weights(spec: MatSpec, x: float, y: float) -> list[tuple[int, int, float]]:
    """Cells sharing a unit load at surface point (x, y), m, as (row, col, weight).

    Empty outside the sensing area; inside it the weights sum to 1 (see ``MatSpec.spread``).
    """
    hx, hy = 0.5 * spec.rows * spec.pitch[0], 0.5 * spec.cols * spec.pitch[1]
    if not (-hx <= x <= hx and -hy <= y <= hy):
        return []
    px, py = spec.pitch
    rows, cols = spec.rows, spec.cols
    if spec.spread == "point":
        return [(min(int((x + hx) / px), rows - 1), min(int((y + hy) / py), cols - 1), 1.0)]
    # continuous cell index (cell centre i at u = i), clamped to the outermost centres
    u = min(max((x + hx) / px - 0.5, 0.0), rows - 1.0)
    w = min(max((y + hy) / py - 0.5, 0.0), cols - 1.0)
    i0 = min(int(u), rows - 2) if rows > 1 else 0
    j0 = min(int(w), cols - 2) if cols > 1 else 0
    a, b = u - i0, w - j0
    i1, j1 = min(i0 + 1, rows - 1), min(j0 + 1, cols - 1)
    return [
        (i0, j0, (1 - a) * (1 - b)),
        (i1, j0, a * (1 - b)),
        (i0, j1, (1 - a) * b),
        (i1, j1, a * b),
    ]


def cell_forces(
    spec: MatSpec, xy: ArrayLike, force: ArrayLike, out: FloatArray | None = None
) -> FloatArray:
    """Noise-free cell forces (rows, cols), N, of point loads ``force`` (k,) at ``xy`` (k, 2), m.

    Loads outside the sensing area are dropped; inside it the cells sum to the total load.
    """
    pts = np.asarray(xy, dtype=float).reshape(-1, 2)
    f = np.asarray(force, dtype=float).reshape(-1)
    if f.shape[0] != pts.shape[0]:
        raise ShapeError(f"cell_forces: {pts.shape[0]} points but {f.shape[0]} forces")
    grid = np.zeros(spec.shape) if out is None else out
    if out is not None:
        grid[:] = 0.0
    for (x, y), fk in zip(pts.tolist(), f.tolist(), strict=True):
        if fk > 0.0:
            for i, j, wk in cell_weights(spec, x, y):
                grid[i, j] += fk * wk
    return grid


def surface_contact_sensor(model: mujoco.MjModel, surface_geom: int) -> tuple[int, int]:
    """(sensordata address, slots) of a contact sensor that reports every contact of
    ``surface_geom`` (``geom1`` = it, no other criterion, ``data="found force pos"``,
    ``reduce="none"``), or (−1, 0) if the model has none."""
    for s in range(model.nsensor):
        if (
            model.sensor_type[s] == mujoco.mjtSensor.mjSENS_CONTACT
            and model.sensor_objtype[s] == mujoco.mjtObj.mjOBJ_GEOM
            and model.sensor_objid[s] == surface_geom
            and model.sensor_refid[s] == -1
            and list(model.sensor_intprm[s][:2]) == [_SENSOR_DATA, 0]
        ):
            return int(model.sensor_adr[s]), int(model.sensor_intprm[s][2])
    return -1, 0


class SimulatedMat:
    """Captures mat frames from a running MuJoCo simulation into preallocated buffers.

    Args:
        spec: the mat.
        model: the compiled MuJoCo scene; ``surface_geom``/``surface_body`` identify the mat's
            support. None for another engine, which feeds :meth:`capture_contacts` itself.
        dt: physics step, s.
        n_ticks: the most physics ticks the run can have (sizes the buffers).
        rng: noise source (only used if ``spec.noise_rel > 0``).

    Every contact of any geom with the surface geom loads the mat. The contacts are read from
    the model's contact sensor on the surface geom (the MJCF's ``surface_contacts``: any
    ``<contact>`` sensor with ``geom1`` = the surface and no other matching criterion,
    ``data="found force pos"``, ``reduce="none"``), which MuJoCo fills in C at every step with
    each contact's normal force and position; a model without one, or a step with more
    contacts than the sensor has slots, is read contact by contact from ``MjData.contact``
    through ``mj_contactForce`` (the same numbers, slower). Attributes (filled while
    running): ``frames`` (n, rows, cols) N, ``frame_t`` (n,) s, ``frame_sum`` (n,) N — trimmed
    to the captured count by :meth:`captured`.
    """

    def __init__(
        self,
        spec: MatSpec,
        model: mujoco.MjModel | None,
        surface_geom: int,
        surface_body: int,
        dt: float,
        n_ticks: int,
        rng: np.random.Generator,
    ) -> None:
        period = 1.0 / (spec.rate * dt)
        self.period = round(period)
        if self.period < 1 or abs(period - self.period) > 1e-6:
            raise ParameterError(
                f"mat rate {spec.rate} Hz: the frame period must be a whole number of physics "
                f"steps ({dt} s); e.g. 1000, 500, 200, 100 or 50 Hz"
            )
        self.latency_ticks = round(spec.latency / dt)
        self.spec = spec
        self.model = model
        self.surface_geom = surface_geom
        self.surface_body = surface_body
        self.rng = rng
        n = n_ticks // self.period + 2
        self.frames = np.zeros((n, *spec.shape))
        self.frame_t = np.zeros(n)
        self.frame_sum = np.zeros(n)
        self.count = 0
        self._f6 = np.zeros(6)
        self._noise: list[float] = []  # the current block of gain-noise draws
        self._cursor = 0
        # constants of the capture, bound once (same expressions as ``cell_weights``)
        self._hx, self._hy = 0.5 * spec.rows * spec.pitch[0], 0.5 * spec.cols * spec.pitch[1]
        self._bilinear = spec.spread == "bilinear" and spec.rows >= 2 and spec.cols >= 2
        # frame c, cell (i, j) at c·rows·cols + i·cols + j of the flat view
        self._flat = memoryview(self.frames).cast("B").cast("d")  # type: ignore[arg-type]
        self._cell_count = spec.rows * spec.cols
        # writes go to the arrays
        self._frame_t = memoryview(self.frame_t).cast("B").cast("d")  # type: ignore[arg-type]
        self._frame_sum = memoryview(self.frame_sum).cast("B").cast("d")  # type: ignore[arg-type]
        self.sensor_adr, self.sensor_slots = (
            (-1, 0) if model is None else surface_contact_sensor(model, surface_geom)
        )
        self._views: tuple | None = None  # (MjData, xpos row, xmat row, contacts, sensor block)

    def due(self, tick: int) -> bool:
        """Whether a frame is captured at physics tick ``tick``."""
        return tick % self.period == 0

    def _gain_noise(self) -> float:
        """The next N(0, 1) gain-noise draw (drawn from ``rng`` in blocks of 4096)."""
        if self._cursor >= len(self._noise):
            self._noise = self.rng.standard_normal(NOISE_BLOCK).tolist()
            self._cursor = 0
        self._cursor += 1
        return self._noise[self._cursor - 1]

    def _weights(self, x: float, y: float) -> list[tuple[int, int, float]]:
        """``cell_weights(self.spec, x, y)`` with the spec's constants bound once."""
        spec = self.spec
        if not self._bilinear:
            return cell_weights(spec, x, y)
        hx, hy = self._hx, self._hy
        if not (-hx <= x <= hx and -hy <= y <= hy):
            return []
        px, py = spec.pitch
        rows, cols = spec.rows, spec.cols
        # cell_weights' min/max clamps as comparisons (same values; the builtins cost ≈ 0.25 µs
        # a call on CPython 3.11)
        u = (x + hx) / px - 0.5
        u = 0.0 if u < 0.0 else (rows - 1.0 if u > rows - 1.0 else u)
        w = (y + hy) / py - 0.5
        w = 0.0 if w < 0.0 else (cols - 1.0 if w > cols - 1.0 else w)
        i0, j0 = int(u), int(w)
        if i0 > rows - 2:
            i0 = rows - 2
        if j0 > cols - 2:
            j0 = cols - 2
        a, b = u - i0, w - j0
        i1, j1 = i0 + 1, j0 + 1
        return [
            (i0, j0, (1 - a) * (1 - b)),
            (i1, j0, a * (1 - b)),
            (i0, j1, (1 - a) * b),
            (i1, j1, a * b),
        ]

    def _bind(self, d: mujoco.MjData) -> tuple:
        body, adr = self.surface_body, self.sensor_adr
        block = None
        if adr >= 0:
            block = memoryview(d.sensordata[adr : adr + SLOT_SIZE * self.sensor_slots])
        self._views = (d, d.xpos[body], d.xmat[body], d.contact, block)
        return self._views

    def surface_contacts(self, d: mujoco.MjData) -> list[tuple[float, float, float, float]]:
        """(normal force N, x, y, z m world) of every contact on the surface geom in ``d``
        with a positive normal force, in ``MjData.contact`` order."""
        views = self._views
        if views is None or views[0] is not d:
            views = self._bind(d)
        block = views[4]
        if block is not None:
            found = int(block[0])  # every filled slot's "found" is the number of matches
            if found <= self.sensor_slots:
                if not found:
                    return []
                v = block[: SLOT_SIZE * found].tolist()  # slot: found, force (3), pos (3)
                return [
                    (v[k + 1], v[k + 4], v[k + 5], v[k + 6])
                    for k in range(0, SLOT_SIZE * found, SLOT_SIZE)
                    if v[k + 1] > 0.0
                ]
        ncon = d.ncon  # no sensor, or more contacts than it has slots: one by one
        if not ncon:
            return []
        con = views[3]  # a live view of MjData: it always shows the current step
        sg, f6, out = self.surface_geom, self._f6, []
        pos = con.pos.tolist()
        for k, (g1, g2) in enumerate(con.geom.tolist()):
            if g1 == sg or g2 == sg:
                mujoco.mj_contactForce(self.model, d, k, f6)
                fn = f6.tolist()[0]
                if fn > 0.0:
                    out.append((fn, *pos[k]))
        return out

    def capture(self, d: mujoco.MjData, t: float) -> float:
        """Capture a frame from the contacts of ``d`` at time ``t`` (s); returns its F_r (N)."""
        contacts = self.surface_contacts(d)
        views = self._views
        assert views is not None
        return self.capture_contacts(contacts, views[1].tolist(), views[2].tolist(), t)

    def capture_contacts(
        self,
        contacts: list[tuple[float, float, float, float]],
        origin: list[float],
        rotation: list[float],
        t: float,
    ) -> float:
        """Capture a frame from point contacts at time ``t`` (s); returns its F_r (N).

        ``contacts`` are (normal force N, x, y, z m world) with positive forces, ``origin`` (3)
        and ``rotation`` (9, row-major world-from-surface) the surface frame in the world, so
        any engine can feed the mat. A contact at world point p lies at surface coordinates
        Rᵀ (p − o). Each contact's normal force is spread over the cells (``spread``); the loads
        of all contacts on a cell are **summed**; then each loaded cell gets its gain noise,
        dead band, rounding and saturation, in that order.
        """
        c = self.count
        total = 0.0
        if contacts:
            o0, o1, o2 = origin
            r0, r1, _, r3, r4, _, r6, r7, _ = rotation
            weights = self._weights
            if len(contacts) == 1:  # one contact: its cells are distinct
                scale, p0, p1, p2 = contacts[0]
                dx, dy, dz = p0 - o0, p1 - o1, p2 - o2
                # local = Rᵀ (p − o); load of cell (i, j) = fn · w
                loads = weights(r0 * dx + r3 * dy + r6 * dz, r1 * dx + r4 * dy + r7 * dz)
            else:  # several contacts may share cells: sum first, in first-seen order
                acc: dict[tuple[int, int], float] = {}
                for fn, p0, p1, p2 in contacts:
                    dx, dy, dz = p0 - o0, p1 - o1, p2 - o2
                    wts = weights(r0 * dx + r3 * dy + r6 * dz, r1 * dx + r4 * dy + r7 * dz)
                    for i, j, wk in wts:
                        acc[i, j] = acc.get((i, j), 0.0) + fn * wk
                scale, loads = 1.0, [(i, j, val) for (i, j), val in acc.items()]
            spec = self.spec
            noise, res, thr, cap = spec.noise_rel, spec.resolution, spec.threshold, spec.cell_max
            flat, cols, base = self._flat, spec.cols, c * self._cell_count
            draws, cur = self._noise, self._cursor
            if noise > 0.0 and cur + len(loads) > len(draws):  # rest of the block + a new one
                draws = self._noise = draws[cur:] + self.rng.standard_normal(NOISE_BLOCK).tolist()
                cur = 0
            for i, j, wk in loads:
                val = scale * wk
                if noise > 0.0:  # the stream's next draw, one per loaded cell
                    val *= 1.0 + noise * draws[cur]
                    cur += 1
                if val < thr:
                    continue
                if res > 0.0:
                    val = round(val / res) * res
                if val > cap:
                    val = cap
                flat[base + i * cols + j] = val  # frames[c, i, j], preallocated zeros
                total += val
            self._cursor = cur
        self._frame_t[c] = t
        self._frame_sum[c] = total
        self.count = c + 1
        return total

    def available_sum(self, tick: int) -> float:
        """F_r of the newest frame a reader has at physics tick ``tick`` (0 before the first)."""
        k = (tick - self.latency_ticks) // self.period
        if k < 0 or not self.count:
            return 0.0
        return float(self.frame_sum[min(k, self.count - 1)])

    def captured(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(frame_t (n,), frames (n, rows, cols), frame_sum (n,)) captured so far (views)."""
        c = self.count
        return self.frame_t[:c], self.frames[:c], self.frame_sum[:c]
