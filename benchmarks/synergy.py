"""Benchmark of the synergy stage: pilot generation, the NMF rank sweep, online NNLS.

Usage:
    python -m benchmarks.synergy            # full run (~1-2 min on 2 busy cores)
    python -m benchmarks.synergy --quick    # tiny smoke run

Tables, all measured in this process:
1. pilot session generation time (the issue's "under a second").
2. the rank sweep on the pilot's M (16 × ~939, n = 1..8, 10 replicates):
   ``kd.synergy.SynergyExtractor`` against a plain scikit-learn loop with default settings
   (``NMF(n_components=n, random_state=r).fit``), time, best VAF and the spread (max − min)
   of the replicates' VAF per rank. The default NMF starts from NNDSVDa, where random_state
   only enters a randomized SVD, so its "replicates" are near copies of one another; ours
   start from NNDSVDa once and from random points otherwise.
3. online NNLS per sample for the fitted W (16 × 3): the exact enumerated solver against
   ``scipy.optimize.nnls`` (target ≤ 10 µs per sample), with the exactness check.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable, Sequence

import numpy as np
from scipy.optimize import nnls
from sklearn.decomposition import NMF
from sklearn.exceptions import ConvergenceWarning

import kdtransfer as kd
from kdtransfer.synergy.nnls import FixedNNLS

TARGET_US = 10.0


def best_of(fn: Callable[[], object], repeat: int, number: int) -> float:
    """Best mean time per call over ``repeat`` rounds of ``number`` calls, seconds."""
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return float(best)


def table(title: str, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
    cells = [[str(h) for h in header]] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    print(f"\n{title}")
    for k, r in enumerate(cells):
        print("  " + "  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)))
        if k == 0:
            print("  " + "  ".join("-" * w for w in widths))


def bench_generation(quick: bool) -> None:
    n = 2 if quick else 10
    times = []
    for seed in range(n):
        t0 = time.perf_counter()
        kd.datasets.pilot_session(seed)
        times.append(time.perf_counter() - t0)
    t = np.array(times) * 1e3
    table(
        "1. pilot_session generation (10 trials)",
        ["sessions", "mean ms", "max ms", "budget ms"],
        [[n, f"{t.mean():.1f}", f"{t.max():.1f}", "1000"]],
    )


def paper_sized_matrix(seed: int = 0, k_target: int = 939) -> np.ndarray:
    """The pilot's M resampled so that the concatenation has ~k_target columns (paper: 939)."""
    s = kd.datasets.pilot_session(seed)
    k0 = kd.io.align_session(s).n_samples
    a = kd.io.align_session(s, rate=s.camera_rate * k_target / k0)
    return a.M[:, :k_target]


def bench_sweep(quick: bool) -> np.ndarray:
    m = paper_sized_matrix()
    ranks = range(1, 4 if quick else 9)
    reps = 1 if quick else 10
    x = m.T
    total = float(np.sum(x * x))
    rows, t_ours, t_base = [], 0.0, 0.0
    w_fit = None
    for n in ranks:
        t0 = time.perf_counter()
        ext = kd.synergy.SynergyExtractor(n_synergies=n, n_replicates=reps, random_state=0).fit(m)
        dt_ours = time.perf_counter() - t0
        w = ext.components_
        vaf_ours = ext.vaf_
        spread_ours = np.ptp(ext.replicate_vaf_[n - 1])
        t0 = time.perf_counter()
        vafs = []
        for r in range(reps):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                model = NMF(n_components=n, random_state=r)
                ct = model.fit_transform(x)
            vafs.append(1.0 - float(np.sum((x - ct @ model.components_) ** 2)) / total)
        dt_base = time.perf_counter() - t0
        spread_base = np.ptp(vafs)
        t_ours += dt_ours
        t_base += dt_base
        rows.append(
            [
                n,
                f"{vaf_ours:.5f}",
                f"{max(vafs):.5f}",
                f"{vaf_ours - max(vafs):+.1e}",
                f"{spread_ours:.1e}",
                f"{spread_base:.1e}",
                f"{dt_ours * 1e3:.0f}",
                f"{dt_base * 1e3:.0f}",
                f"{dt_ours / dt_base:.2f}",
            ]
        )
        if n == 3:
            w_fit = w
    rows.append(
        [
            "all",
            "",
            "",
            "",
            "",
            "",
            f"{t_ours * 1e3:.0f}",
            f"{t_base * 1e3:.0f}",
            f"{t_ours / t_base:.2f}",
        ]
    )
    table(
        f"2. rank sweep on M {m.shape[0]} x {m.shape[1]}, {reps} replicates per rank "
        "(ours: SynergyExtractor defaults; sklearn: NMF() defaults, random_state = replicate)",
        [
            "n",
            "VAF ours",
            "VAF sklearn",
            "diff",
            "spread ours",
            "spread sk",
            "ms ours",
            "ms sklearn",
            "ratio",
        ],
        rows,
    )
    # the VAF rule on the same matrix, through the public API
    t0 = time.perf_counter()
    ext = kd.synergy.SynergyExtractor(
        n_replicates=reps, max_synergies=max(ranks), random_state=0, rank_rule="vaf"
    ).fit(m)
    print(
        f"  public fit (VAF rule, n = 1..{max(ranks)}): chose n = {ext.n_synergies_}, "
        f"VAF curve {np.round(ext.vaf_curve_, 3).tolist()}, {time.perf_counter() - t0:.2f} s"
    )
    if w_fit is None:
        w_fit = ext.solutions_[min(3, max(ranks))][0]
    return w_fit


def bench_online(w: np.ndarray, quick: bool) -> None:
    s = kd.datasets.pilot_session(1)
    a = kd.io.align_session(s, rate=200.0)
    samples = a.M[:, : (100 if quick else 2000)]
    solver = FixedNNLS(w)
    online = kd.synergy.OnlineActivation(w, emg_scale=a.emg_scale, fs=s.emg_rate)
    k = samples.shape[1]
    cols = [np.ascontiguousarray(samples[:, j]) for j in range(k)]
    raw = s.trials[0].emg
    raw_cols = [np.ascontiguousarray(raw[:, j % raw.shape[1]]) for j in range(k)]
    repeat = 1 if quick else 5

    def loop(fn, data):
        def run():
            for v in data:
                fn(v)

        return best_of(run, repeat, 1) / len(data) * 1e6

    t_scipy = loop(lambda v: nnls(w, v), cols)
    t_enum = loop(solver.solve, cols)
    t_update = loop(online.update, cols)
    # windows of 20 samples (0.1 s at 200 Hz), as a live system would hand them over; one
    # product over thousands of columns goes to multi-threaded BLAS, whose threads stall for
    # milliseconds on a loaded 2-core machine, which would measure the machine, not the solver
    windows = [np.ascontiguousarray(samples[:, j : j + 20]) for j in range(0, k, 20)]
    t_batch = loop(solver.solve_many, windows) / 20
    assert online.envelope is not None
    t_env = loop(online.envelope.update, raw_cols)
    online.reset()
    t_raw = loop(online.update_raw, raw_cols)
    ref = np.column_stack([nnls(w, v)[0] for v in cols])
    err_one = max(float(np.abs(solver.solve(v) - ref[:, j]).max()) for j, v in enumerate(cols))
    err_many = float(np.abs(solver.solve_many(samples) - ref).max())
    verdict = "meets" if t_enum <= TARGET_US else "MISSES"
    table(
        f"3. online NNLS per sample, W {w.shape[0]} x {w.shape[1]}, {k} envelope samples "
        f"(target <= {TARGET_US:.0f} us: enumerated solver {verdict} it)",
        ["method", "us/sample", "vs scipy", "max |c - scipy|"],
        [
            ["scipy.optimize.nnls (baseline)", f"{t_scipy:.2f}", "1.00", "0"],
            [
                "FixedNNLS.solve (exact, enumerated)",
                f"{t_enum:.2f}",
                f"{t_enum / t_scipy:.2f}",
                f"{err_one:.1e}",
            ],
            [
                "OnlineActivation.update (+ checks)",
                f"{t_update:.2f}",
                f"{t_update / t_scipy:.2f}",
                "",
            ],
            [
                "FixedNNLS.solve_many (20-sample windows)",
                f"{t_batch:.3f}",
                f"{t_batch / t_scipy:.3f}",
                f"{err_many:.1e}",
            ],
            ["CausalEnvelope.update (raw sample)", f"{t_env:.2f}", f"{t_env / t_scipy:.2f}", ""],
            ["OnlineActivation.update_raw", f"{t_raw:.2f}", f"{t_raw / t_scipy:.2f}", ""],
        ],
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    args = parser.parse_args(argv)
    print(f"kdtransfer {kd.__version__} synergy benchmark{' (quick)' if args.quick else ''}")
    bench_generation(args.quick)
    w = bench_sweep(args.quick)
    bench_online(w, args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
