"""Sweep throughput (issue 20): episodes per second on the local pool and on Ray, Ray's overhead
once warm and its start-up; the cost of a video frame; the demo with and without video.

Usage:
    python -m benchmarks.sweep_throughput                 # 7 interleaved repetitions of 100
                                                          # episodes per configuration
    python -m benchmarks.sweep_throughput --quick         # 1 repetition of 16 episodes, no demo
    python -m benchmarks.sweep_throughput --demo          # also time `kdtransfer demo --quick`
                                                          # without rendering, with its
                                                          # first frames and with --video
    python -m benchmarks.sweep_throughput --demo-only     # only the demo timings

Episodes: a random design over friction [0.1, 1.0] and surface tilt [−10°, 10°] on a 4 cm,
2 N, 0.5 s line starting 3 mm above the mat (≈ 1 s of simulated time each), seed 0, in chunks
of ``--chunk-size`` (10) episodes. Every sweep runs the *same* episodes; every table is
compared with the inline one (timing columns excluded).

Configurations: ``inline`` (``executor="inline"`` in this process, once, the baseline),
``local × w`` (the spawned process pool with w = 1, 2 workers, a new pool per sweep) and
``ray × w`` (one Ray task per chunk, at most w in flight, on a local Ray with 2 CPUs started
once by this script). Ray's start-up is reported apart: ``ray.init`` and a first, untimed Ray
sweep that starts Ray's worker processes and loads the kernels into them.

*Repetitions*: the four pool/Ray configurations run ``--reps`` times, interleaved (the order
reversed every other repetition), so a change of the machine's load hits all of them alike;
tables give the median and the interquartile range over the repetitions and their load
average; the overhead lines also give the full range.

*Warm* time per episode leaves out each sweep's start-up: with t_k the time the k-th chunk
was delivered, it is (t_last − t_w) / (episodes after the first w chunks). Ray's per-episode
overhead once warm, at w workers, is (warm time of Ray) / (warm time of the local pool) − 1
within the same repetition (paired); its median and range are the result. On a machine shared
with other jobs the wall time also measures how much CPU the sweep was given, so two measures
less sensitive to that are reported too: the *warm CPU time* per episode, the CPU seconds
(user + system) of the whole process tree — this process, its reaped children and every live
descendant (pool workers, Ray's daemons and workers), read from Linux's ``/proc`` — used over
the same warm window per episode, and the *dispatch* cost, w × warm time − the episode's own
wall time inside the worker (which contains the scheduling), i.e. what dispatch, pickling,
result transfer and the table add per episode.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import kdtransfer as kd
from benchmarks.common import RESULTS_DIR, load_average, machine_description, markdown_table

BASE = {"force": 2.0, "length": 0.04, "duration": 0.5, "start_height": 0.003, "settle_time": 0.2}
DESIGN = {"friction": ("uniform", 0.1, 1.0), "surface_tilt_deg": ("uniform", -10.0, 10.0)}
TARGET_OVERHEAD = 0.10


CONFIGS = (("local", 1), ("ray", 1), ("local", 2), ("ray", 2))
TICK_S = 1.0 / os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 0.01


def tree_cpu_s() -> float:
    """CPU seconds (user + system) used so far by this process, its reaped children and every
    live descendant (pool workers, Ray's daemons and workers), read from Linux's /proc
    (``utime`` + ``stime`` of /proc/PID/stat); NaN where /proc is missing."""
    t = os.times()
    total = t.user + t.system + t.children_user + t.children_system
    proc = Path("/proc")
    if not (proc / "self" / "stat").is_file():
        return math.nan
    parent: dict[int, int] = {}
    used: dict[int, float] = {}
    for d in proc.iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue  # the process ended meanwhile
        parent[int(d.name)] = int(fields[1])
        used[int(d.name)] = (int(fields[11]) + int(fields[12])) * TICK_S
    todo, seen = [os.getpid()], set()
    while todo:
        pid = todo.pop()
        for child, par in parent.items():
            if par == pid and child not in seen:
                seen.add(child)
                todo.append(child)
                total += used[child]
    return total


def timed_sweep(n: int, executor: str, workers: int, chunk: int | None) -> dict:
    """Run the design; the table, the delivery times (s after the call) and the timings."""
    times: list[tuple[float, int]] = []
    cpu: list[float] = []
    cpu_start = tree_cpu_s()
    start = time.perf_counter()

    def mark(rows: list) -> None:
        times.append((time.perf_counter() - start, len(rows)))
        cpu.append(tree_cpu_s())

    table = kd.sim.sweep(
        DESIGN,
        n=n,
        base=BASE,
        seed=0,
        executor=executor,
        workers=workers,
        chunk_size=chunk,
        progress=False,
        on_rows=mark,
    )
    total = time.perf_counter() - start
    k = min(workers, len(times) - 1)
    t_k = times[k - 1][0] if k >= 1 else 0.0
    after = sum(c for _, c in times[k:])
    warm = (times[-1][0] - t_k) / after if after and times[-1][0] > t_k else math.nan
    cpu_k = cpu[k - 1] if k >= 1 else cpu_start
    warm_cpu = (cpu[-1] - cpu_k) / after if after else math.nan
    episode_s = float(sum(r["wall_time"] for r in table.rows) / len(table))
    return {
        "table": table,
        "total": total,
        "first": times[0][0],
        "rate": n / total,
        "warm_s": warm,
        "warm_cpu_s": warm_cpu,
        "episode_s": episode_s,
        "dispatch_s": workers * warm - episode_s,
        "load": os.getloadavg()[0],
    }


def name_of(executor: str, workers: int) -> str:
    return executor if executor == "inline" else f"{executor} × {workers}"


def repeated_sweeps(n: int, reps: int, chunk: int | None, ray: bool) -> dict[str, list[dict]]:
    """The pool/Ray configurations ``reps`` times, interleaved (order reversed every other
    repetition); one list of :func:`timed_sweep` results per configuration."""
    configs = [c for c in CONFIGS if ray or c[0] != "ray"]
    runs: dict[str, list[dict]] = {name_of(*c): [] for c in configs}
    for r in range(reps):
        order = configs if r % 2 == 0 else configs[::-1]
        for executor, w in order:
            res = timed_sweep(n, executor, w, chunk)
            runs[name_of(executor, w)].append(res)
            print(
                f"  rep {r + 1}/{reps} {name_of(executor, w):9s} warm "
                f"{1e3 * res['warm_s']:6.1f} ms/episode, in worker "
                f"{1e3 * res['episode_s']:6.1f} ms, load {res['load']:.2f}",
                flush=True,
            )
    return runs


def spread(values: Sequence[float], scale: float = 1.0, fmt: str = ".1f") -> str:
    """``median [q25 … q75]`` of the values times ``scale`` (the value alone when one)."""
    v = np.asarray(values, dtype=float) * scale
    if v.size == 1:
        return f"{v[0]:{fmt}}"
    q25, q50, q75 = np.percentile(v, [25, 50, 75])
    return f"{q50:{fmt}} [{q25:{fmt}} … {q75:{fmt}}]"


def full_range(values: Sequence[float], scale: float = 100.0) -> str:
    v = np.asarray(values, dtype=float) * scale
    return f"{v.min():+.1f} … {v.max():+.1f}"


def paired_overhead(runs: dict[str, list[dict]], w: int) -> dict[str, np.ndarray]:
    """Per repetition: Ray's warm time per episode relative to the pool's, minus 1, and the
    difference of their dispatch costs relative to the pool's in-worker episode time."""
    loc, ray_r = runs[f"local × {w}"], runs[f"ray × {w}"]
    return {
        "time": np.array(
            [r["warm_s"] / lo["warm_s"] - 1 for lo, r in zip(loc, ray_r, strict=True)]
        ),
        "cpu": np.array(
            [r["warm_cpu_s"] / lo["warm_cpu_s"] - 1 for lo, r in zip(loc, ray_r, strict=True)]
        ),
        "dispatch": np.array(
            [
                (r["dispatch_s"] - lo["dispatch_s"]) / lo["episode_s"]
                for lo, r in zip(loc, ray_r, strict=True)
            ]
        ),
    }


def frame_costs(frames: int) -> list[list[str]]:
    """ms per frame: render only, and render + the recorder's geoms + MP4 encoding."""
    import mujoco
    import numpy as np

    from kdtransfer.control import start_posture
    from kdtransfer.sim.render import OffscreenRenderer
    from kdtransfer.sim.scene import build_scene
    from kdtransfer.sim.video import VideoSpec

    scene = build_scene()
    d = mujoco.MjData(scene.model)
    d.qpos[:] = start_posture(kd.sim.default_robot(), xy=(0.0, 0.0), height=0.003)
    mujoco.mj_forward(scene.model, d)
    rows = []
    for w, h in ((320, 240), (640, 480)):
        r = OffscreenRenderer(scene.model, w, h, (0.33, 0.0, 0.18))
        r.update(d)
        r.render()  # first frame: shader compilation
        t = time.perf_counter()
        for _ in range(frames):
            r.update(d)
            r.render(("F_hat", "1.00 N"))
        render_ms = (time.perf_counter() - t) / frames * 1e3
        r.close()
        scn = kd.sim.Scenario.line_drawing(**BASE)
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            plain = kd.sim.simulate(scn, seed=0)
            plain_s = time.perf_counter() - t
            t = time.perf_counter()
            spec = VideoSpec(Path(tmp) / "v.mp4", width=w, height=h, fps=25)
            filmed = kd.sim.simulate(scn, seed=0, video=spec)
            with_video = time.perf_counter() - t
            import imageio.v2 as imageio

            n_frames = imageio.get_reader(spec.path).count_frames()
        assert np.array_equal(plain.tau, filmed.tau)
        per_frame = (with_video - plain_s) / n_frames * 1e3
        rows.append([f"{w} × {h}", f"{render_ms:.1f}", f"{per_frame:.1f}", str(n_frames)])
    return rows


DEMO_VARIANTS = (["--no-frames"], [], ["--video"])


def demo_times(reps: int = 2) -> list[list[str]]:
    """`kdtransfer demo --quick` wall time (fresh processes): without any rendering
    (``--no-frames``, the baseline), with a still of each trial's first frame (the default) and
    with ``--video``; ``reps`` interleaved repetitions, median and range, ratios to the
    baseline's median."""
    walls: dict[str, list[float]] = {" ".join(v): [] for v in DEMO_VARIANTS}
    for _ in range(reps):
        for extra in DEMO_VARIANTS:
            with tempfile.TemporaryDirectory() as tmp:
                cmd = [sys.executable, "-m", "kdtransfer.cli", "demo", "--quick", "--no-progress"]
                t = time.perf_counter()
                subprocess.run([*cmd, "--out", tmp, *extra], check=True, capture_output=True)
                walls[" ".join(extra)].append(time.perf_counter() - t)
    base = float(np.median(walls["--no-frames"]))
    return [
        [
            f"demo --quick {name}".strip(),
            f"{np.median(w):.1f} ({min(w):.1f} … {max(w):.1f})",
            f"{np.median(w) / base:.2f}",
            f"{os.getloadavg()[0]:.1f}",
        ]
        for name, w in walls.items()
    ]


DEMO_HEADERS = ["run", "wall s, median (range)", "× no rendering", "load (1 min)"]


def demo_only(argv: Sequence[str] | None) -> int:
    load = load_average()
    print(f"demo timings; {load}")
    dtable = markdown_table(DEMO_HEADERS, demo_times())
    print(dtable)
    meta = "\n".join(f"- {k}: {v}" for k, v in machine_description().items())
    out = RESULTS_DIR / "sweep_throughput-demo.md"
    command = " ".join(["python -m benchmarks.sweep_throughput", *(argv or sys.argv[1:])])
    out.write_text(
        f"# sweep_throughput (demo)\n\n`{command}`\n\n{meta}\n\nLoad at the start: {load}; "
        f"at the end: {load_average()}.\n\n{dtable}\n"
    )
    print(f"\nresults: {out}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="1 × 16 episodes, 10 frames, no demo")
    p.add_argument("--episodes", type=int, default=None, help="episodes per sweep")
    p.add_argument("--reps", type=int, default=None, help="interleaved repetitions")
    p.add_argument("--chunk-size", type=int, default=10, help="episodes per task")
    p.add_argument("--no-ray", action="store_true", help="skip the Ray rows")
    p.add_argument("--demo", action="store_true", help="also time the demo with/without video")
    p.add_argument(
        "--demo-only",
        action="store_true",
        help="only the demo timings (results in sweep_throughput-demo.md)",
    )
    p.add_argument("--out", default=None, help="results file (default benchmarks/results/...)")
    args = p.parse_args(argv)
    if args.demo_only:
        return demo_only(argv)
    n = args.episodes or (16 if args.quick else 100)
    reps = args.reps or (1 if args.quick else 7)
    chunk = args.chunk_size
    load_start = load_average()
    print(f"sweep throughput: {reps} × {n} episodes per configuration; {load_start}")
    inline = timed_sweep(n, "inline", 1, chunk)
    ray_start = first_ray = math.nan
    ray_mod = None
    if not args.no_ray:
        import ray as ray_mod

        t = time.perf_counter()
        ray_mod.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        ray_start = time.perf_counter() - t
        t = time.perf_counter()
        timed_sweep(2 * chunk, "ray", 2, chunk)  # starts Ray's workers, loads their kernels
        first_ray = time.perf_counter() - t
    try:
        runs = repeated_sweeps(n, reps, chunk, ray=not args.no_ray)
    finally:
        if ray_mod is not None:
            ray_mod.shutdown()
    load_end = load_average()
    ref = inline["table"].comparable()
    everything = {"inline": [inline], **runs}
    rows = []
    for name, rs in everything.items():
        same = "yes" if all(r["table"].comparable() == ref for r in rs) else "NO"
        rows.append(
            [
                name,
                str(len(rs)),
                spread([r["first"] for r in rs], fmt=".2f"),
                spread([r["rate"] for r in rs], fmt=".2f"),
                spread([r["warm_s"] for r in rs], 1e3),
                spread([r["warm_cpu_s"] for r in rs], 1e3),
                spread([r["episode_s"] for r in rs], 1e3),
                spread([r["dispatch_s"] for r in rs], 1e3, "+.1f"),
                spread([r["load"] for r in rs], fmt=".1f"),
                same,
            ]
        )
    headers = [
        "executor",
        "sweeps",
        "first chunk s",
        "episodes/s",
        "warm ms / episode",
        "warm CPU ms / episode",
        "ms / episode in worker",
        "dispatch ms / episode",
        "load (1 min)",
        "table = inline",
    ]
    table = markdown_table(headers, rows)
    print()
    print(table)
    lines = [
        f"Load at the start: {load_start}; at the end: {load_end}. Median [interquartile "
        "range] over the repetitions.",
        "",
        table,
        "",
    ]
    if not args.no_ray:
        for w in (1, 2):
            o = paired_overhead(runs, w)
            median = float(np.median(o["time"]))
            q25, q75 = np.percentile(o["time"], [25, 50, 75])[[0, 2]]
            verdict = "met" if median <= TARGET_OVERHEAD else "NOT met"
            line = (
                f"Ray vs local pool once warm at {w} worker(s), paired per repetition: time per "
                f"episode {spread(o['time'], 100, '+.1f')} % (range "
                f"{full_range(o['time'])} %, interquartile width {100 * (q75 - q25):.1f} points)"
                f"; CPU time per episode (all processes) {spread(o['cpu'], 100, '+.1f')} % "
                f"(range {full_range(o['cpu'])} %)"
                f"; dispatch cost beyond the episode's own time "
                f"{spread(o['dispatch'], 100, '+.1f')} % of a local episode"
                + (f" (target ≤ {100 * TARGET_OVERHEAD:.0f} %: {verdict})" if w == 2 else "")
            )
            print(line)
            lines.append(line + "  ")
        line = (
            f"Ray start-up (local, 2 CPUs): ray.init {ray_start:.2f} s; the first Ray sweep of "
            f"{2 * chunk} episodes (starts the workers and loads their kernels) {first_ray:.2f} s"
        )
        print(line)
        lines.append(line)
    frows = frame_costs(10 if args.quick else 40)
    ftable = markdown_table(
        ["frame size", "render ms / frame", "ms / frame in simulate(video=)", "frames (25/s)"],
        frows,
    )
    print()
    print(ftable)
    lines += ["", "Video frames (EGL, shadows/reflections/skybox off):", "", ftable]
    if args.demo and not args.quick:
        dtable = markdown_table(DEMO_HEADERS, demo_times())
        print()
        print(dtable)
        lines += ["", dtable]
    name = f"sweep_throughput{'-quick' if args.quick else ''}.md"
    out = Path(args.out) if args.out else RESULTS_DIR / name
    meta = "\n".join(f"- {k}: {v}" for k, v in machine_description().items())
    out.parent.mkdir(parents=True, exist_ok=True)
    command = " ".join(["python -m benchmarks.sweep_throughput", *(argv or sys.argv[1:])])
    out.write_text(
        f"# sweep_throughput\n\n`{command}`\n\n{meta}\n\n{reps} × {n} episodes per "
        "configuration.\n\n" + "\n".join(lines) + "\n"
    )
    print(f"\nresults: {out}")
    same_all = all(r["table"].comparable() == ref for rs in runs.values() for r in rs)
    return 0 if same_all else 1


if __name__ == "__main__":
    raise SystemExit(main())
