"""Sweep throughput (issue 20): episodes per second on the local pool and on Ray, Ray's overhead
once warm and its start-up; the cost of a video frame; the demo with and without video.

Usage:
    python benchmarks/sweep_throughput.py                 # 200 episodes per configuration
    python benchmarks/sweep_throughput.py --quick         # 16 episodes, no demo
    python benchmarks/sweep_throughput.py --demo          # also time `kdtransfer demo --quick`
                                                          # with and without --video

Episodes: a random design over friction [0.1, 1.0] and surface tilt [−10°, 10°] on a 4 cm,
2 N, 0.5 s line starting 3 mm above the mat (≈ 1 s of simulated time each), seed 0. Every
configuration runs the *same* episodes; the tables are compared (timing columns excluded).

Per configuration (all in this process, one after the other; the machine is shared, see the
load line):

* ``inline``: ``executor="inline"`` in this process, the baseline;
* ``local × w``: the spawned process pool with w workers (w = 1, 2);
* ``ray × w``: one Ray task per chunk on a local Ray with w CPUs, started by this script once
  (``ray.init`` time reported separately as Ray's start-up); Ray keeps its worker processes
  between the sweeps of one ``ray.init``, so the first Ray sweep also starts them.

*Warm* throughput leaves out the start-up: with t_k the time of the k-th chunk delivered, it
is (episodes after the first w chunks) / (t_last − t_w). Ray's per-episode overhead once warm
is 1/warm rate of Ray minus that of the local pool at the same w, relative to the local pool's.
On a shared machine with Linux's autogroup scheduling that also measures how much CPU each
gets: Ray's workers run in their own sessions, the pool's in this one. So the *dispatch*
overhead is also reported: w / warm rate − the episode's own wall time inside the worker
(which contains the scheduling), i.e. what dispatch, pickling, result transfer and the table
add per episode.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import kdtransfer as kd
from common import RESULTS_DIR, load_average, machine_description, markdown_table

BASE = {"force": 2.0, "length": 0.04, "duration": 0.5, "start_height": 0.003, "settle_time": 0.2}
DESIGN = {"friction": ("uniform", 0.1, 1.0), "surface_tilt_deg": ("uniform", -10.0, 10.0)}
TARGET_OVERHEAD = 0.10


def timed_sweep(n: int, executor: str, workers: int, chunk: int | None) -> dict:
    """Run the design; the table and the delivery times (s after the call)."""
    times: list[tuple[float, int]] = []
    start = time.perf_counter()

    def mark(rows: list) -> None:
        times.append((time.perf_counter() - start, len(rows)))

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
    warm = after / (times[-1][0] - t_k) if after and times[-1][0] > t_k else math.nan
    return {
        "table": table,
        "total": total,
        "first": times[0][0],
        "rate": n / total,
        "warm": warm,
        "episode_s": float(sum(r["wall_time"] for r in table.rows) / len(table)),
    }


def workers_of(name: str) -> int:
    return int(name.split("×")[1]) if "×" in name else 1


def overhead_ms(r: dict, name: str) -> float:
    """Warm time per episode per worker minus the episode's own time inside the worker, ms:
    what dispatching, pickling, result transfer and writing the table add to each episode."""
    return (workers_of(name) / r["warm"] - r["episode_s"]) * 1e3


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


def demo_times() -> list[list[str]]:
    """`kdtransfer demo --quick` wall time without and with --video (fresh processes)."""
    rows, base = [], math.nan
    for extra in ([], ["--video"]):
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-m", "kdtransfer.cli", "demo", "--quick", "--no-progress"]
            t = time.perf_counter()
            subprocess.run([*cmd, "--out", tmp, *extra], check=True, capture_output=True)
            wall = time.perf_counter() - t
        base = wall if not extra else base
        rows.append(["demo --quick " + " ".join(extra), f"{wall:.1f}", f"{wall / base:.2f}"])
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="16 episodes, 10 frames, no demo")
    p.add_argument("--episodes", type=int, default=None, help="episodes per configuration")
    p.add_argument("--chunk-size", type=int, default=None, help="episodes per task")
    p.add_argument("--no-ray", action="store_true", help="skip the Ray rows")
    p.add_argument("--demo", action="store_true", help="also time the demo with/without video")
    p.add_argument("--out", default=None, help="results file (default benchmarks/results/...)")
    args = p.parse_args(argv)
    n = args.episodes or (16 if args.quick else 200)
    print(f"sweep throughput: {n} episodes per configuration; {load_average()}")
    runs: dict[str, dict] = {"inline": timed_sweep(n, "inline", 1, args.chunk_size)}
    for w in (1, 2):
        runs[f"local × {w}"] = timed_sweep(n, "local", w, args.chunk_size)
    ray_start = math.nan
    if not args.no_ray:
        import ray

        t = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        ray_start = time.perf_counter() - t
        try:
            for w in (1, 2):
                runs[f"ray × {w}"] = timed_sweep(n, "ray", w, args.chunk_size)
        finally:
            ray.shutdown()
    ref = runs["inline"]["table"].comparable()
    rows = []
    for name, r in runs.items():
        same = "yes" if r["table"].comparable() == ref else "NO"
        rows.append(
            [
                name,
                f"{r['total']:.1f}",
                f"{r['first']:.2f}",
                f"{r['rate']:.2f}",
                f"{r['warm']:.2f}",
                f"{r['warm'] / runs['inline']['warm']:.2f}",
                f"{r['episode_s'] * 1e3:.0f}",
                f"{overhead_ms(r, name):+.1f}",
                same,
            ]
        )
    headers = [
        "executor",
        "wall s",
        "first chunk s",
        "episodes/s",
        "warm episodes/s",
        "warm × inline",
        "ms / episode (in worker)",
        "dispatch ms / episode",
        "table = inline",
    ]
    table = markdown_table(headers, rows)
    print()
    print(table)
    lines = [table, ""]
    if not args.no_ray:
        for w in (1, 2):
            loc, ray_r = runs[f"local × {w}"], runs[f"ray × {w}"]
            over = (1 / ray_r["warm"] - 1 / loc["warm"]) / (1 / loc["warm"])
            extra = (overhead_ms(ray_r, f"ray × {w}") - overhead_ms(loc, f"local × {w}")) / (
                loc["episode_s"] * 1e3
            )
            verdict = "met" if max(over, extra) <= TARGET_OVERHEAD else "NOT met"
            line = (
                f"Ray vs local pool once warm at {w} worker(s): time per episode "
                f"{100 * over:+.1f} %; dispatch overhead beyond the episode's own time "
                f"{100 * extra:+.1f} % of a local episode"
                + (f" (target ≤ {100 * TARGET_OVERHEAD:.0f} %: {verdict})" if w == 2 else "")
            )
            print(line)
            lines.append(line + "  ")
        line = f"Ray start-up (ray.init, local, 2 CPUs): {ray_start:.2f} s"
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
        dtable = markdown_table(["run", "wall s", "× without video"], demo_times())
        print()
        print(dtable)
        lines += ["", dtable]
    name = f"sweep_throughput{'-quick' if args.quick else ''}.md"
    out = Path(args.out) if args.out else RESULTS_DIR / name
    meta = "\n".join(f"- {k}: {v}" for k, v in machine_description().items())
    out.parent.mkdir(parents=True, exist_ok=True)
    command = " ".join(["python benchmarks/sweep_throughput.py", *(argv or sys.argv[1:])])
    out.write_text(
        f"# sweep_throughput\n\n`{command}`\n\n{meta}\n\n{n} episodes per configuration.\n\n"
        + "\n".join(lines)
        + "\n"
    )
    print(f"\nresults: {out}")
    same_all = all(r["table"].comparable() == ref for r in runs.values())
    return 0 if same_all else 1


if __name__ == "__main__":
    raise SystemExit(main())
