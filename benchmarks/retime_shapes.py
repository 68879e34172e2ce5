"""Planning time of ``kd.tracking.retime`` on drawn shapes: letters, polylines, a spiral and the
pilot session's fingertip tracks.

For each shape: its input duration, the retimed duration, stops, the peak speed and the planning
time, best of ``--reps`` runs, and that time as a fraction of the drawing time (planning time /
retimed duration: < 1 means planned faster than it is drawn).

    python benchmarks/retime_shapes.py
    python benchmarks/retime_shapes.py --quick      # two shapes, one repetition
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import kdtransfer as kd
from kdtransfer.tracking import retime


def letter_s(n: int = 200) -> np.ndarray:
    a = np.linspace(0.0, 1.5 * np.pi, n)
    top = np.stack([0.015 * np.cos(a), 0.015 + 0.015 * np.sin(a)], 1)
    b = np.linspace(0.5 * np.pi, -np.pi, n)[1:]
    bottom = np.stack([0.015 * np.cos(b), -0.015 + 0.015 * np.sin(b)], 1)
    return np.vstack([top, bottom])


def spiral(n: int = 400) -> np.ndarray:
    th = np.linspace(0, 6 * np.pi, n)
    r = 0.005 + 0.05 * th / (6 * np.pi)
    return np.stack([r * np.cos(th), r * np.sin(th)], 1)


def shapes(quick: bool) -> list[tuple[str, np.ndarray, np.ndarray, str]]:
    M = np.array([[-0.04, -0.03], [-0.04, 0.03], [0.0, 0.0], [0.04, 0.03], [0.04, -0.03]])
    poly = np.array([[0.0, 0.0], [0.05, 0.01], [0.07, -0.03], [0.02, -0.05], [-0.03, -0.02]])
    out = [
        ("letter M (5 points)", np.arange(5.0), M, "fastest"),
        ("polyline (5 points)", np.arange(5.0), poly, "human"),
    ]
    if quick:
        return out
    out += [
        ("letter S (399 points, 3 s)", np.linspace(0.0, 3.0, 399), letter_s(), "human"),
        ("spiral (400 points, 10 s)", np.linspace(0.0, 10.0, 400), spiral(), "human"),
    ]
    session = kd.datasets.pilot_session(0)
    cal = kd.tracking.SurfaceCalibration.from_transform(session.meta["camera_to_surface"])
    for j in (0, 7):
        track = kd.tracking.FingertipFilter().filter_trial(session.trials[j])
        xy = cal.to_drawing(track.position[:, track.valid])
        out.append((f"pilot trial {j} (track)", track.t[track.valid], xy, "human"))
    return out


def main(argv: list[str] | None = None) -> str:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--reps", type=int, default=3)
    args = parser.parse_args(argv)
    reps = 1 if args.quick else args.reps
    header = (
        "| shape | timing | input (s) | retimed (s) | stops | peak speed (m/s) "
        "| max path distance (mm) | planning (ms) | planning / drawing |\n"
        "|---|---|---|---|---|---|---|---|---|"
    )
    lines = [header]
    print(header, flush=True)
    for name, t, p, timing in shapes(args.quick):
        best = np.inf
        for _ in range(reps):
            t0 = time.perf_counter()
            _, rep = retime(t, p, timing=timing)
            best = min(best, time.perf_counter() - t0)
        lines.append(
            f"| {name} | {timing} | {rep.human_duration:.2f} | {rep.robot_duration:.2f} "
            f"| {rep.stops} | {rep.peak_speed:.3f} | {1e3 * rep.max_path_distance:.2f} "
            f"| {1e3 * best:.0f} | {best / rep.robot_duration:.3f} |"
        )
        print(lines[-1], flush=True)
    return "\n".join(lines)


if __name__ == "__main__":
    main()
