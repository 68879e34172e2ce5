"""A video of a simulated trial: ``kd.sim.simulate(scenario, video="trial.mp4")``.

Each frame shows the arm and pen (:mod:`kdtransfer.sim.render`, offscreen), the *ink trail*
(capsules through the pen-tip positions of every physics tick with contact force above
``CONTACT_EPS_N``, kept where the tip has moved at least ``INK_STEP_M`` since the last
point, drawn just above the real surface), the mat's cells coloured by their force in the
latest mat frame (viridis from 0 to ``max(1 N, the largest cell force so far)``; the
sensing area faint grey, unloaded cells not drawn), and a text overlay: F̂ (the setpoint
force the controller was given), F_r (the mat's sum of cells), the time and the contact phase.

Frames are taken every ``round(1 / (fps · dt))`` physics ticks (dt = 1 ms), so the video
plays in real time at ``fps``. Files ending in ``.mp4`` are H.264 through imageio with the
ffmpeg binary of ``imageio-ffmpeg``; ``.gif`` through imageio's Pillow plugin. Both are the
optional ``video`` extra (``pip install "kdtransfer[video]"``). A file ending in ``.png`` is a
*still*: only the first frame (after the first physics tick: the arm at its start posture
above the mat) is rendered and saved, through matplotlib (no extra needed); the recorder
observes no later tick. Posters and stills are written by :func:`write_png`.

Default size and rate (``VideoSpec``): 320 × 240 at 25 frames/s. Software EGL rendering of a
640 × 480 frame costs about ten times a 320 × 240 one with shadows and reflections off (see
``benchmarks/results/sweep_throughput.md``), and a 4–5 s trial at 25 frames/s is ~120 frames.

The recorder is called by the closed loop (``ClosedLoop.observer``) after the physics step of
the ticks it asks for; it never changes the simulation (a run with video is bit-identical to
one without). Its own time is kept out of the trial's ``wall_time``/``rtf``. It renders the
MuJoCo engine's model and ``MjData`` (``loop.engine.model`` / ``.d``), so ``simulate`` refuses
``video`` with another engine.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from kdtransfer.exceptions import ParameterError, RenderError
from kdtransfer.sim.metrics import CONTACT_EPS_N
from kdtransfer.sim.render import OffscreenRenderer

FORMATS = (".mp4", ".gif", ".png")  # .png: the first frame only (a still)
INK_STEP_M = 0.0005  # m between ink-trail points
INK_RGBA = np.array([0.05, 0.1, 0.45, 1.0], dtype=np.float32)
INK_RADIUS_M = 0.0012
CELL_IDLE_RGBA = np.array([0.6, 0.6, 0.6, 0.25], dtype=np.float32)
CELL_THICKNESS_M = 0.0003
LOOK_OFFSET = np.array([-0.12, 0.0, 0.18])  # m, camera target relative to the mat centre
VIDEO_HINT = 'pip install "kdtransfer[video]"  (imageio and imageio-ffmpeg)'


@dataclass(frozen=True)
class VideoSpec:
    """Where and how to record (see the module docstring).

    Attributes:
        path: ``.mp4`` or ``.gif`` file, or ``.png`` for a still of the first frame only.
        width, height: pixels (MP4 needs both even; 16-multiples avoid rescaling).
        fps: frames per second of simulated time (the video plays in real time).
        distance, azimuth, elevation: camera (m, degrees) looking at ``LOOK_OFFSET`` from the
            mat centre (between the arm and the mat: both in view).
        overlay: draw the F̂ / F_r / time / phase text.
        poster: also save the first frame as this PNG (None: no poster).
    """

    path: Path
    width: int = 320
    height: int = 240
    fps: float = 25.0
    distance: float = 1.2
    azimuth: float = 120.0
    elevation: float = -28.0
    overlay: bool = True
    poster: Path | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))
        if self.poster is not None:
            object.__setattr__(self, "poster", Path(self.poster))
        if self.path.suffix.lower() not in FORMATS:
            raise ParameterError(f"video file must end in {FORMATS}, got {self.path.name!r}")
        if not (isinstance(self.fps, (int, float)) and 1.0 <= self.fps <= 200.0):
            raise ParameterError(f"video fps must be in [1, 200], got {self.fps!r}")
        for name in ("width", "height"):
            v = getattr(self, name)
            if not (isinstance(v, int) and 16 <= v <= 1280 and v % 2 == 0):
                raise ParameterError(
                    f"video {name} must be an even integer in [16, 1280], got {v!r}"
                )

    @property
    def still(self) -> bool:
        """True when only the first frame is rendered (``path`` ends in ``.png``)."""
        return self.path.suffix.lower() == ".png"


def write_png(path: Path, frame: np.ndarray) -> None:
    """Save an RGB frame (height, width, 3) uint8 as a PNG file (matplotlib's Pillow writer)."""
    from matplotlib import image

    path.parent.mkdir(parents=True, exist_ok=True)
    image.imsave(path, frame)


def as_video_spec(video: Any) -> VideoSpec:
    """A :class:`VideoSpec` from a path or a spec."""
    if isinstance(video, VideoSpec):
        return video
    if isinstance(video, (str, Path)):
        return VideoSpec(Path(video))
    raise ParameterError(f"video must be a file path or a VideoSpec, got {type(video).__name__}")


def open_writer(spec: VideoSpec) -> Any:
    """An imageio writer for the spec's file (``RenderError`` without imageio / ffmpeg)."""
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise RenderError(f"writing a video needs imageio: {VIDEO_HINT}") from None
    spec.path.parent.mkdir(parents=True, exist_ok=True)
    if spec.path.suffix.lower() == ".gif":
        return imageio.get_writer(spec.path, mode="I", duration=1000.0 / spec.fps, loop=0)
    try:
        import imageio_ffmpeg  # noqa: F401  (the bundled ffmpeg binary)
    except ImportError:
        raise RenderError(f"writing MP4 needs imageio-ffmpeg: {VIDEO_HINT}") from None
    return imageio.get_writer(
        spec.path,
        fps=spec.fps,
        codec="libx264",
        quality=6,
        macro_block_size=1,
        ffmpeg_log_level="error",
    )


def _viridis() -> np.ndarray:
    from matplotlib import colormaps

    return np.asarray(colormaps["viridis"](np.linspace(0, 1, 256)), dtype=np.float32)


class VideoRecorder:
    """The closed loop's observer that renders and writes the frames (see the module docstring).

    ``start(loop)`` is called before the first tick and returns the first tick to observe;
    ``observe(i)`` after tick i's physics step returns the next one; ``close()`` finishes the
    file. ``seconds`` is the time spent rendering and encoding.
    """

    def __init__(self, spec: VideoSpec) -> None:
        self.spec = spec
        self.frames = 0
        self.seconds = 0.0
        self._renderer: OffscreenRenderer | None = None
        self._writer: Any = None

    def start(self, loop: Any) -> int:
        t0 = time.perf_counter()
        self.loop = loop
        eng = loop.engine  # the MuJoCo engine: its model and MjData are rendered
        dt = eng.dt
        self.every = max(1, round(1.0 / (self.spec.fps * dt)))
        self.dt = dt
        self._surface = eng.surface
        o = eng.surface.origin + LOOK_OFFSET
        self._renderer = OffscreenRenderer(
            eng.model,
            self.spec.width,
            self.spec.height,
            (float(o[0]), float(o[1]), float(o[2])),
            self.spec.distance,
            self.spec.azimuth,
            self.spec.elevation,
        )
        self._writer = None if self.spec.still else open_writer(self.spec)
        mat = loop.mat
        xs, ys = mat.spec.cell_centres()
        rot = eng.surface.rotation
        lift = CELL_THICKNESS_M * rot[:, 2]
        self._cell_pos = [
            (eng.surface.origin + rot @ np.array([x, y, 0.0]) + lift) for x in xs for y in ys
        ]
        px, py = mat.spec.pitch
        self._cell_size = np.array([0.46 * px, 0.46 * py, CELL_THICKNESS_M])
        sx, sy = mat.spec.size
        self._area_size = np.array([0.5 * sx, 0.5 * sy, 0.5 * CELL_THICKNESS_M])
        self._area_pos = eng.surface.origin + 0.5 * lift
        self._rot = rot.ravel().copy()
        self._lut = _viridis()
        self._peak = 1.0
        self._ink: list[np.ndarray] = []
        self._ink_from = 0
        self.seconds += time.perf_counter() - t0
        return 0

    def _update_ink(self, i: int) -> None:
        log = self.loop.log
        lo, hi = self._ink_from, i + 1
        self._ink_from = hi
        n = self._surface.normal
        force = log.contact_world[lo:hi] @ n
        touching = np.flatnonzero(force > CONTACT_EPS_N)
        for k in touching:
            p = log.tip_pos[lo + k]
            h = float((p - self._surface.origin) @ n) - self.loop.surface_shift
            p = p - (h - 2 * CELL_THICKNESS_M) * n  # on the surface, above the mat cells
            if not self._ink or np.linalg.norm(p - self._ink[-1]) >= INK_STEP_M:
                self._ink.append(p)

    def observe(self, i: int) -> int:
        t0 = time.perf_counter()
        r = self._renderer
        assert r is not None
        loop = self.loop
        self._update_ink(i)
        r.update(loop.engine.d)
        mat = loop.mat
        box = mujoco.mjtGeom.mjGEOM_BOX
        f_r = 0.0
        if mat.count:
            frame = mat.frames[mat.count - 1].ravel()
            f_r = float(mat.frame_sum[mat.count - 1])
            self._peak = max(self._peak, float(frame.max()))
            for k in np.flatnonzero(frame > 0).tolist():
                rgba = self._lut[min(255, int(255 * frame[k] / self._peak))]
                r.add_geom(box, self._cell_size, self._cell_pos[k], self._rot, rgba)
        r.add_geom(box, self._area_size, self._area_pos, self._rot, CELL_IDLE_RGBA)
        ink = self._ink
        for a, b in itertools.pairwise(ink):
            if not r.add_segment(a, b, INK_RADIUS_M, INK_RGBA):
                break
        text = None
        if self.spec.overlay:
            hold = loop.hold
            k = i - i % hold  # the last controller tick
            f_hat = float(loop.log.setpoint_force[k])
            code = int(loop.log.phase[k])
            from kdtransfer.sim.result import PHASES

            phase = PHASES[code].value if 0 <= code < len(PHASES) else "-"
            text = (
                "F_hat\nF_r\nt\nphase",
                f"{_n(f_hat)} N\n{_n(f_r)} N\n{(i + 1) * self.dt:.2f} s\n{phase}",
            )
        frame = r.render(text)
        self.frames += 1
        if self.spec.still:
            write_png(self.spec.path, frame)
            self.seconds += time.perf_counter() - t0
            return -1  # a still: no later tick is observed
        self._writer.append_data(frame)
        if self.frames == 1 and self.spec.poster is not None:
            write_png(self.spec.poster, frame)
        self.seconds += time.perf_counter() - t0
        return i + self.every

    def close(self) -> None:
        t0 = time.perf_counter()
        try:
            if self._writer is not None:
                self._writer.close()
        finally:
            self._writer = None
            if self._renderer is not None:
                self._renderer.close()
                self._renderer = None
            self.seconds += time.perf_counter() - t0


def _n(x: float) -> str:
    return "nan" if not math.isfinite(x) else f"{x:5.2f}"
