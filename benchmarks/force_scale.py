"""F̂'s scale on the pilot: ten more trials and other clocks, per-channel EMG reference rms vs max.

Usage:
    python -m benchmarks.force_scale            # full run (~6 min on 2 busy cores)
    python -m benchmarks.force_scale --quick    # smoke run

Tables (accuracy, not timing):
1. ten more trials: the largest relative change of the first ten trials' F̂ peak and mean
   (each trial) between a fit on the pilot (seed 0) and one on the pilot plus ten trials of
   extra seed s, with the same press levels (``extra_forces="same"``) or their own
   (``"fresh"``); n = 3, 3 NMF replicates (the tests' settings) and the default 10.
2. clocks: the same on one recording at 60 and 200 Hz against 30 Hz (F̂ read at the 30 Hz
   instants).
3. the cause: F̂ = α c_F / s of the first ten trials recomputed with one term — the channel
   reference r, the activation scale s, the synergies W — from the 20-trial fit and the rest
   from the 10-trial fit, and with W from other NMF starts on the same ten trials; and the
   change from 20 to 30 trials (does W converge with more trials?).
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment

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


def _matched(w_ref: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Column order of w that best matches w_ref (largest total cosine)."""
    _, col = linear_sum_assignment(-(w_ref.T @ w))
    return np.asarray(col)


def _f_hat(w: np.ndarray, ref: np.ndarray, raw_fit: np.ndarray, raw: np.ndarray, f: int):
    """F̂ (α = 20) of raw envelopes ``raw`` on synergies w, channel reference ref, with the
    activation scale taken over the fitting envelopes ``raw_fit``."""
    c_fit = kd.synergy.FixedNNLS(w).solve_many(raw_fit / ref[:, None])
    s = kd.synergy.activation_scale(c_fit)[f]
    return 20.0 * kd.synergy.FixedNNLS(w).solve_many(raw / ref[:, None])[f] / s


def bench_cause(report: Report, quick: bool) -> None:
    """Which term of F̂ = α c_F / s moves when ten trials join: swap one at a time."""
    seeds = range(1000, 1002) if quick else range(1000, 1008)
    params = {"n_synergies": 3, "n_replicates": 3}
    base = kd.datasets.pilot_session(0)
    m10 = kd.KinodynamicTransfer(**params).fit(base)
    a10 = m10.aligned_
    raw10 = a10.M * m10.emg_scale_[:, None]
    w10, r10, f = m10.components_, m10.emg_scale_, m10.force_synergy_

    def stats(fh: np.ndarray) -> np.ndarray:
        return np.asarray([(fh[sl].max(), fh[sl].mean()) for sl in map(a10.trial_slice, range(10))])

    s10 = stats(_f_hat(w10, r10, raw10, raw10, f))
    rows: dict[str, list[tuple[float, float]]] = {}
    for seed in seeds:
        more = kd.datasets.pilot_session(0, extra_seed=seed, extra_forces="same")
        m20 = kd.KinodynamicTransfer(**params).fit(more)
        raw20 = m20.aligned_.M * m20.emg_scale_[:, None]
        w20 = m20.components_[:, _matched(w10, m20.components_)]
        r20 = m20.emg_scale_
        cases = {
            "channel reference r (rms over 20 trials)": _f_hat(w10, r20, raw10, raw10, f),
            "activation scale s (rms over 20 trials)": _f_hat(w10, r10, raw20, raw10, f),
            "synergies W (fitted on 20 trials)": _f_hat(w20, r10, raw10, raw10, f),
            "all three (the 20-trial fit)": _f_hat(w20, r20, raw20, raw10, f),
        }
        for name, fh in cases.items():
            rows.setdefault(name, []).append(change(s10, stats(fh)))
    for rs in range(1, 3 if quick else 9):
        m = kd.KinodynamicTransfer(random_state=rs, **params).fit(base)
        w = m.components_[:, _matched(w10, m.components_)]
        name = "synergies W of the same 10 trials, other NMF starts (random_state 1-8)"
        rows.setdefault(name, []).append(change(s10, stats(_f_hat(w, r10, raw10, raw10, f))))
    base20 = kd.datasets.pilot_session(0, extra_seed=seeds.start, extra_forces="same")
    m20 = kd.KinodynamicTransfer(**params).fit(base20)
    ref20 = per_trial(m20, m20.aligned_, 10)
    name = f"not a term: 20 -> 30 trials (base extra seed {seeds.start}, + each other seed)"
    for seed in seeds[1:]:
        more = kd.datasets.pilot_session(0, extra_seed=seed, extra_forces="same")
        m30 = kd.KinodynamicTransfer(**params).fit(
            dataclasses.replace(base20, trials=base20.trials + more.trials[10:])
        )
        rows.setdefault(name, []).append(change(ref20, per_trial(m30, m30.aligned_, 10)))
    report.table(
        f"3. The cause: largest change of the first ten trials' F̂ (peaks / means, %) when one "
        f"term is taken from the fit on 20 trials (extra seeds {seeds.start}-{seeds.stop - 1}, "
        "same press levels, 3 replicates), the others from the 10-trial fit",
        ["term changed", "peaks", "means", "max peak / mean"],
        [
            [
                name,
                " ".join(f"{p:.1f}" for p, _ in v),
                " ".join(f"{m:.1f}" for _, m in v),
                f"{max(p for p, _ in v):.1f} / {max(m for _, m in v):.1f}",
            ]
            for name, v in rows.items()
        ],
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
        bench_cause(report, args.quick)
    report.write(None if args.out is None else Path(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
