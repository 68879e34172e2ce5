"""Shared helpers of the benchmark scripts: machine description, statistics, tables, Markdown
output, and closed-loop drawing runs that record the controller's states and QPs.

Benchmark scripts import this module as ``benchmarks.common`` (``benchmarks/`` is a package;
the scripts run from the repository root as ``python -m benchmarks.<name>``).

Drawing runs close the loop on the pure-Pinocchio rigid-contact integrator
:mod:`kdtransfer.sim.rigid_contact`, so no MuJoCo is needed.
"""

from __future__ import annotations

import contextlib
import datetime
import math
import os
import platform
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import kdtransfer as kd
from kdtransfer.control import ContactPhase, RobotState, Setpoint
from kdtransfer.control.hybrid.solvers import ProxSuiteBackend, QPBackend, QPSolution
from kdtransfer.sim import min_jerk

try:  # the controller keeps its QP in 64-byte aligned buffers (bit-reproducible solves)
    from kdtransfer.control.hybrid.solvers.aligned import aligned_zeros
except ImportError:  # older controllers
    aligned_zeros = None

BENCH_DIR = Path(__file__).resolve().parent
REPO = BENCH_DIR.parent
RESULTS_DIR = BENCH_DIR / "results"
SGM_SHIFT_US = 10.0  # shift of the shifted geometric mean, µs
LOW_FORCE_N = 1.0  # a DRAW tick below this measured force counts as a momentary contact loss
# the nominal stroke: ticks of the run and duration of the line, full and --quick
FULL_TICKS, FULL_DURATION_S = 3500, 2.0
QUICK_TICKS, QUICK_DURATION_S = 1800, 1.0


def nominal_length(quick: bool, ticks: int | None = None) -> tuple[int, float]:
    """(ticks, line duration in s) of the nominal drawing run."""
    if quick:
        return ticks or QUICK_TICKS, QUICK_DURATION_S
    return ticks or FULL_TICKS, FULL_DURATION_S


# --------------------------------------------------------------------------- machine
def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _version(module: str) -> str:
    try:
        mod = __import__(module)
    except ImportError:
        return "not installed"
    return str(getattr(mod, "__version__", "?"))


def _git(*args: str) -> str:
    out = subprocess.run(
        ["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=5, check=False
    )
    return out.stdout.strip()


def _git_commit() -> str:
    """Short HEAD hash, flagged when ``src/`` has uncommitted changes (what was measured)."""
    try:
        head = _git("rev-parse", "--short", "HEAD") or "unknown"
        dirty = _git("status", "--porcelain", "--", "src")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{head} + uncommitted changes in src/" if dirty else head


def load_average() -> str:
    """The 1/5/15-minute load averages and the core count (other jobs share this machine)."""
    try:
        a, b, c = os.getloadavg()
    except OSError:
        return "load average unavailable"
    return f"load average {a:.2f} / {b:.2f} / {c:.2f} (1/5/15 min) on {os.cpu_count()} cores"


def machine_description() -> dict[str, str]:
    """CPU, cores, OS, Python and the versions of the numerical libraries, git commit, date."""
    return {
        "date": datetime.datetime.now().isoformat(timespec="seconds"),
        "cpu": _cpu_model(),
        "cores": str(os.cpu_count()),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "numpy": _version("numpy"),
        "pinocchio": _version("pinocchio"),
        "proxsuite": _version("proxsuite"),
        "qpsolvers": _version("qpsolvers"),
        "casadi": _version("casadi"),
        "kdtransfer commit": _git_commit(),
        "load": load_average(),
    }


# --------------------------------------------------------------------------- statistics
def shifted_geomean(times_us: np.ndarray, shift: float = SGM_SHIFT_US) -> float:
    """Shifted geometric mean exp(mean(log(t + s))) − s, µs (s = 10 µs by default)."""
    t = np.asarray(times_us, dtype=float)
    t = t[np.isfinite(t)]
    if t.size == 0:
        return float("nan")
    return float(np.exp(np.mean(np.log(t + shift))) - shift)


def pct(x: np.ndarray, q: float) -> float:
    """Percentile q of the finite values of x (NaN if none)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.percentile(x, q)) if x.size else float("nan")


def best_of_reps(samples: np.ndarray) -> np.ndarray:
    """Per-tick minimum over repetitions: ``samples`` is (reps, ticks). The machine is shared,
    so the minimum of a few interleaved repetitions estimates each tick's own cost."""
    a = np.asarray(samples, dtype=float)
    out = np.full(a.shape[1], np.nan)
    seen = np.isfinite(a).any(axis=0)
    out[seen] = np.nanmin(a[:, seen], axis=0)
    return out


def fmt(x: float, digits: int = 1) -> str:
    """A number for a table cell ('–' for NaN)."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    ax = abs(x)
    if ax != 0.0 and (ax < 10 ** (-digits) or ax >= 1e6):
        return f"{x:.1e}"
    return f"{x:.{digits}f}"


# --------------------------------------------------------------------------- tables
def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A Markdown pipe table with padded columns (readable in a terminal as well)."""
    cells = [[str(h) for h in headers]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = []
    for k, r in enumerate(cells):
        lines.append("| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |")
        if k == 0:
            lines.append("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    return "\n".join(lines)


class Report:
    """Collects titled tables and notes, prints them as they come, writes them as Markdown."""

    def __init__(self, name: str, title: str, argv: Sequence[str] | None) -> None:
        argv = list(sys.argv[1:] if argv is None else argv)
        self.name = name
        # a --quick run does not overwrite the full run's results
        self.stem = f"{name}-quick" if "--quick" in argv else name
        self.title = title + (" (quick run)" if "--quick" in argv else "")
        self.command = f"python -m benchmarks.{name} {' '.join(argv)}".strip()
        self.machine = machine_description()
        self.sections: list[str] = []
        print(f"# {title}\n{self.machine['cpu']}, {self.machine['load']}")

    def table(self, title: str, headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
        """Print and keep a table; the current load average goes under its title."""
        text = f"### {title}\n\n_{load_average()}_\n\n{markdown_table(headers, rows)}\n"
        print("\n" + text)
        self.sections.append(text)
        return text

    def note(self, text: str) -> None:
        print(text)
        self.sections.append(text + "\n")

    def write(self, out_dir: Path | None = None) -> Path:
        """Write ``<out_dir>/<name>.md`` (``<name>-quick.md`` for a ``--quick`` run; default
        folder ``benchmarks/results``) and return its path."""
        out_dir = RESULTS_DIR if out_dir is None else Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        machine = "\n".join(f"| {k} | {v} |" for k, v in self.machine.items())
        text = (
            f"# {self.title}\n\nProduced by `{self.command}`.\n\n"
            f"| machine | |\n|---|---|\n{machine}\n\n" + "\n".join(self.sections)
        )
        path = out_dir / f"{self.stem}.md"
        path.write_text(text)
        print(f"\nwrote {path}")
        return path


@contextlib.contextmanager
def quiet_native_output() -> Iterator[None]:
    """Silence stdout at the file-descriptor level (banners printed by C++ solvers)."""
    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # captured stdout without a descriptor
        yield
        return
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


# --------------------------------------------------------------------------- rigid contact
def rigid_contact_sim_class() -> type:
    """:class:`kdtransfer.sim.rigid_contact.RigidContactSim` (the rigid-contact plant)."""
    from kdtransfer.sim.rigid_contact import RigidContactSim

    return RigidContactSim


# --------------------------------------------------------------------------- recordings
def aligned_copy(a: np.ndarray) -> np.ndarray:
    """A float64 copy of ``a`` in a 64-byte aligned buffer (when the controller provides them)."""
    a = np.asarray(a, dtype=float)
    out = aligned_zeros(a.shape) if aligned_zeros is not None else np.empty(a.shape)
    out[...] = a
    return out


@dataclass
class QPSequence:
    """The QPs a controller solved, tick by tick: min ½xᵀHx + gᵀx, A x = b, lb ≤ x ≤ ub."""

    H: list[np.ndarray] = field(default_factory=list)
    g: list[np.ndarray] = field(default_factory=list)
    A: list[np.ndarray] = field(default_factory=list)
    b: list[np.ndarray] = field(default_factory=list)
    lb: list[np.ndarray] = field(default_factory=list)
    ub: list[np.ndarray] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.H)

    def append(self, H, g, A, b, lb, ub, phase: str = "") -> None:
        """Store copies of one QP (64-byte aligned, as the controller's own buffers, so a
        backend that wants aligned input gets it without a copy during the replay)."""
        for store, a in (
            (self.H, H),
            (self.g, g),
            (self.A, A),
            (self.b, b),
            (self.lb, lb),
            (self.ub, ub),
        ):
            store.append(aligned_copy(a))
        self.phase.append(phase)

    def problem(self, i: int) -> tuple[np.ndarray, ...]:
        return self.H[i], self.g[i], self.A[i], self.b[i], self.lb[i], self.ub[i]

    @property
    def n(self) -> int:
        return int(self.H[0].shape[0])

    @property
    def n_eq(self) -> int:
        return int(self.A[0].shape[0])


class RecordingBackend(QPBackend):
    """Wraps the controller's backend and copies every QP it is asked to solve, in order
    (including the relaxed re-solve after a failure): the exact sequence the loop solves."""

    def __init__(self, inner: QPBackend) -> None:
        super().__init__(inner.n, inner.n_eq)
        self.inner = inner
        self.name = f"recording({inner.name})"
        self.qps = QPSequence()
        self.success: list[bool] = []
        self.phase = ""

    def solve(self, H, g, A, b, lb, ub) -> QPSolution:
        self.qps.append(H, g, A, b, lb, ub, self.phase)
        sol = self.inner.solve(H, g, A, b, lb, ub)
        self.success.append(bool(sol.success))
        return sol

    def reset(self) -> None:
        self.inner.reset()


def recording_controller(robot: kd.robot.RobotModel, **kwargs: Any) -> Any:
    """A HybridForcePositionController whose default ProxSuite backend records its QPs
    (``ctrl.backend.qps``). The closed form is off (unless ``closed_form=True`` is passed):
    the backend sees, and records, the QP of every tick."""
    n, nv = 2 * robot.nv + 1, robot.nv
    backend = RecordingBackend(ProxSuiteBackend(n, nv))
    kwargs.setdefault("closed_form", False)
    return kd.control.HybridForcePositionController(robot, backend=backend, **kwargs)


@dataclass
class DrawingRun:
    """A closed-loop drawing run: what the controller saw, what it solved, what happened."""

    states: list[RobotState]
    setpoints: list[Setpoint]
    qps: QPSequence
    force: np.ndarray  # measured normal force per tick, N
    tip: np.ndarray  # (ticks, 3) tip in the surface frame, m
    x_ref: np.ndarray  # (ticks,) reference x, m
    phase: list[ContactPhase]
    status: list[str]
    info: list[dict]
    tau: np.ndarray

    @property
    def draw_mask(self) -> np.ndarray:
        return np.array([p is ContactPhase.DRAW for p in self.phase])

    def summary(self, force: float) -> dict[str, float]:
        """Over the DRAW phase: mean and worst force, ticks below ``LOW_FORCE_N`` (momentary
        loss of contact), x-tracking RMSE; and the share of ticks with status OK."""
        d = self.draw_mask
        ok = np.mean([s == "ok" for s in self.status])
        if not d.any():
            return {
                "draw_ticks": 0,
                "force_mean": float("nan"),
                "path_rmse": float("nan"),
                "ok": ok,
            }
        err = self.x_ref[d] - self.tip[d, 0]
        return {
            "draw_ticks": int(d.sum()),
            "force_mean": float(self.force[d].mean()),
            "force_max_err": float(np.abs(self.force[d] - force).max()),
            "low_force_ticks": int(np.sum(self.force[d] < LOW_FORCE_N)),
            "path_rmse": float(np.sqrt(np.mean(err**2))),
            "ok": float(ok),
        }


def drawing_run(
    robot: kd.robot.RobotModel,
    q0: np.ndarray,
    ctrl: Any,
    force: float = 8.0,
    length: float = 0.10,
    duration: float = 2.0,
    ticks: int = 3500,
    release_after: float = 0.3,
    surface: Any = None,
    dt: float = 1e-3,
) -> DrawingRun:
    """Approach, press ``force`` N, draw a min-jerk line of ``length`` m along surface x in
    ``duration`` s (timed from the first DRAW tick), hold ``release_after`` s, release, lift.

    The plant is the rigid-contact integrator; ``ctrl`` is any controller with ``step`` and
    ``phase``. If its backend is a :class:`RecordingBackend` (see
    :func:`recording_controller`), ``run.qps`` holds every QP it solved, tagged with the phase.
    """
    sim = rigid_contact_sim_class()(robot, q0, surface=surface, dt=dt)
    x0 = -length / 2
    rec = getattr(ctrl, "backend", None)
    rec = rec if isinstance(rec, RecordingBackend) else None
    states, setpoints, infos, phases, statuses = [], [], [], [], []
    forces, tips, xref, taus = [], [], [], []
    t_draw = 0.0
    for k in range(ticks):
        t = k * dt
        if ctrl.phase is ContactPhase.DRAW:
            t_draw += dt
        s, sd, sdd = min_jerk(t_draw / duration)
        sp = Setpoint(
            p=np.array([x0 + length * s, 0.0]),
            v=np.array([length * sd / duration, 0.0]),
            a=np.array([length * sdd / duration**2, 0.0]),
            force=force if t_draw < duration + release_after else 0.0,
            t=t,
        )
        st = RobotState(sim.q.copy(), sim.v.copy(), float(sim.force), None, t)
        if rec is not None:
            rec.phase = ctrl.phase.value
        out = ctrl.step(st, sp)
        sim.step(out.tau)
        states.append(st)
        setpoints.append(sp)
        infos.append(out.info)
        phases.append(out.info.get("phase"))
        statuses.append(out.status.value)
        forces.append(sim.force)
        tips.append(sim.tip())
        xref.append(sp.p[0])
        taus.append(out.tau)
    return DrawingRun(
        states,
        setpoints,
        rec.qps if rec is not None else QPSequence(),
        np.array(forces),
        np.array(tips),
        np.array(xref),
        phases,
        statuses,
        infos,
        np.array(taus),
    )


def replay(ctrl: Any, run: DrawingRun) -> tuple[np.ndarray, list[dict]]:
    """Feed a recorded run's states and setpoints to ``ctrl`` (open loop, same order).

    Returns the wall time of every ``step`` call (µs, measured around the call) and the infos.
    Deterministic controllers reproduce the recorded ticks exactly.
    """
    step = ctrl.step
    clock = time.perf_counter
    wall = np.empty(len(run.states))
    infos = []
    for k, (st, sp) in enumerate(zip(run.states, run.setpoints, strict=True)):
        t0 = clock()
        out = step(st, sp)
        wall[k] = (clock() - t0) * 1e6
        infos.append(out.info)
    return wall, infos


def info_array(infos: list[dict], key: str) -> np.ndarray:
    """``info[key]`` per tick as floats (NaN where the tick has no such key)."""
    return np.array([float(i.get(key, np.nan)) for i in infos])
