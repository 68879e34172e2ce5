"""Planning time of ``kd.tracking.retime`` on drawn shapes: letters, polylines, a spiral and the
pilot session's fingertip tracks.

For each shape: its input duration, the retimed duration, stops, the peak speed and the planning
time, best of ``--reps`` runs, and that time as a fraction of the drawing time (planning time /
retimed duration: < 1 means planned faster than it is drawn).

    python -m benchmarks.retime_shapes
    python -m benchmarks.retime_shapes --quick       # two shapes, one repetition
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import kdtransfer as kd
from kdtransfer.tracking import retime
from kdtransfer.tracking.shapes import letter_m, letter_s, polyline, spiral


def shapes(quick: bool) -> list[tuple[str, np.ndarray, np.ndarray, str]]:
    out = [
        ("letter M (5 points)", *letter_m(), "fastest"),
        ("polyline (5 points)", *polyline(), "human"),
    ]
    if quick:
        return out
    out += [
        ("letter S (399 points, 3 s)", *letter_s(), "human"),
        ("spiral (400 points, 10 s)", *spiral(), "human"),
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
