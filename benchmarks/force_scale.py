"""F̂'s scale on the pilot: ten more trials and other clocks, per-channel EMG reference rms vs max.

Usage:
    python -m benchmarks.force_scale            # full run (~3 min on 2 busy cores)
    python -m benchmarks.force_scale --quick    # smoke run

Tables (accuracy, not timing):
1. ten more trials: the largest relative change of the first ten trials' F̂ peak and mean
   (each trial) between a fit on the pilot (seed 0) and one on the pilot plus ten trials of
   extra seed s, with the same press levels (``extra_forces="same"``) or their own
   (``"fresh"``); n = 3, 3 NMF replicates (the tests' settings) and the default 10.
2. clocks: the same on one recording at 60 and 200 Hz against 30 Hz (F̂ read at the 30 Hz
   instants).
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import kdtransfer as kd
from benchmarks.common import Report

NAME = "force_scale"


def per_trial(model: kd.KinodynamicTransfer, grid: kd.io.AlignedSession, n: int) -> np.ndarray:
    """(n, 2) peak and mean of F̂ per trial, read at the instants of ``grid``."""
    a, out = model.aligned_, []
    for j in range(n):
        sl, gl = a.trial_slice(j), grid.trial_slice(j)
        f = np.interp(grid.t[gl], a.t[sl], model.force_hat_[sl])
        out.append((f.max(), f.mean()))
    return np.asarray(out)


def change(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Largest relative change (%) of the peaks and of the means."""
    r = np.abs(b / a - 1.0).max(axis=0) * 100
    return float(r[0]), float(r[1])


def bench_more(report: Report, quick: bool) -> None:
    seeds = range(1000, 1002) if quick else range(1000, 1008)
    base = kd.datasets.pilot_session(0)
    rows = []
    for reps in (3,) if quick else (3, 10):
        for forces in ("same", "fresh"):
            for ref in ("rms", "max"):
                params = {"n_synergies": 3, "n_replicates": reps, "emg_reference": ref}
                m10 = kd.KinodynamicTransfer(**params).fit(base)
                a = per_trial(m10, m10.aligned_, 10)
                peaks, means = [], []
                for s in seeds:
                    more = kd.datasets.pilot_session(0, extra_seed=s, extra_forces=forces)
                    m20 = kd.KinodynamicTransfer(**params).fit(more)
                    p, m = change(a, per_trial(m20, m20.aligned_, 10))
                    peaks.append(p)
                    means.append(m)
                rows.append(
                    [
                        forces,
                        ref,
                        reps,
                        " ".join(f"{v:.1f}" for v in peaks),
                        " ".join(f"{v:.1f}" for v in means),
                        f"{sum(max(p, m) < 2.0 for p, m in zip(peaks, means, strict=True))}"
                        f"/{len(peaks)}",
                    ]
                )
    report.table(
        f"1. Ten more trials (extra seeds {seeds.start}-{seeds.stop - 1}): largest change of "
        "the first ten trials' F̂, %",
        ["press levels", "emg_reference", "replicates", "peaks", "means", "both < 2 %"],
        rows,
    )


def bench_clock(report: Report, quick: bool) -> None:
    s = kd.datasets.pilot_session(0)
    rows = []
    for ref in ("rms", "max"):
        params = {"n_synergies": 3, "n_replicates": 3, "emg_reference": ref}
        m30 = kd.KinodynamicTransfer(rate=30.0, **params).fit(s)
        ref30 = per_trial(m30, m30.aligned_, s.n_trials)
        for rate in (60.0,) if quick else (60.0, 200.0):
            m = kd.KinodynamicTransfer(rate=rate, **params).fit(s)
            p, mean = change(ref30, per_trial(m, m30.aligned_, s.n_trials))
            rows.append([ref, f"{rate:g} Hz vs 30 Hz", f"{p:.2f}", f"{mean:.2f}"])
    report.table(
        "2. Clocks (one recording): largest change of each trial's F̂, %",
        ["emg_reference", "clock", "peaks", "means"],
        rows,
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two seeds, one clock (smoke test)")
    parser.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    args = parser.parse_args(argv)
    report = Report(NAME, "F̂ scale: more trials and other clocks", argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bench_more(report, args.quick)
        bench_clock(report, args.quick)
    report.write(None if args.out is None else Path(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
