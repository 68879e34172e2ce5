"""NMF rank sweep and rank rules: time against the identical plain loop, and which rule finds n.

Usage:
    python -m benchmarks.rank_sweep            # full run (~5 min on 2 busy cores)
    python -m benchmarks.rank_sweep --quick    # smoke run

Tables, all measured in this process:
1. the rank sweep n = 1..8 on the pilot's M (16 × 939), 10 replicates per rank. Baseline: a plain
   loop over ranks and replicates calling ``sklearn.decomposition.non_negative_factorization``
   with exactly the starts (NNDSVDa, then random with the same seeds), solver, tolerance and
   iteration cap that ``SynergyExtractor`` uses, keeping the best replicate per rank. Rows:
   ``SynergyExtractor`` over the same full sweep (``early_stop=False``), with the paper's VAF
   rule and early stop (it stops one rank after the choice), and with the default noise-floor
   rule over the full sweep and with its early stop (ranks top and top − 3 for the noise
   level, then 1..n + 1). Best of 3 interleaved repetitions; identical VAF checked.
2. the rank rules on the tests' known-rank generator (``kdtransfer.datasets.known_rank``; 3, 4 and 5
   synergies, 10 draws each) and on the pilot (true n = 3, seeds 0-19): how often each rule
   picks the true n (sweep to 8, 3 replicates, tol 1e-3).
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from sklearn.decomposition import non_negative_factorization
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils import check_random_state

import kdtransfer as kd
from benchmarks.common import Report
from kdtransfer.synergy.rank_rules import (
    RANK_RULES,
    RankRule,
    full_sweep_rank,
    rank_decision,
)

NAME = "rank_sweep"


def paper_matrix() -> np.ndarray:
    """The pilot's M resampled to 939 columns (the paper's 16 × 939)."""
    s = kd.datasets.pilot_session(0)
    k0 = kd.io.align_session(s).n_samples
    return kd.io.align_session(s, rate=s.camera_rate * 939 / k0).M[:, :939]


def plain_loop(m: np.ndarray, top: int, reps: int, tol: float, max_iter: int) -> list[float]:
    """Best VAF per rank of the plain scikit-learn loop with SynergyExtractor's exact starts."""
    x = m.T
    total = float(np.sum(x * x))
    seeds = check_random_state(0).randint(0, 2**31 - 1, reps)
    best = []
    for n in range(1, top + 1):
        errs = []
        for r, seed in enumerate(seeds):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ConvergenceWarning)
                ct, wt, _ = non_negative_factorization(
                    x,
                    n_components=n,
                    init="nndsvda" if r == 0 else "random",
                    solver="cd",
                    beta_loss="frobenius",
                    tol=tol,
                    max_iter=max_iter,
                    random_state=int(seed),
                )
            errs.append(float(np.sum((x - ct @ wt) ** 2)))
        best.append(1.0 - min(errs) / total)
    return best


def bench_sweep(report: Report, quick: bool) -> None:
    m = paper_matrix()
    top, reps, rounds = (5, 2, 1) if quick else (8, 10, 3)
    kw = {"n_replicates": reps, "max_synergies": top, "random_state": 0}
    variants = {
        "plain loop (baseline)": lambda: plain_loop(m, top, reps, 1e-4, 400),
        "SynergyExtractor, full sweep": lambda: kd.synergy.SynergyExtractor(
            rank_rule="vaf", early_stop=False, **kw
        ).fit(m),
        "SynergyExtractor, 90 % VAF + early stop": lambda: kd.synergy.SynergyExtractor(
            rank_rule="vaf", **kw
        ).fit(m),
        "SynergyExtractor, noise-floor rule, full sweep": lambda: kd.synergy.SynergyExtractor(
            early_stop=False, **kw
        ).fit(m),
        "SynergyExtractor, default rule (noise floor, early stop)": (
            lambda: kd.synergy.SynergyExtractor(**kw).fit(m)
        ),
    }
    best = dict.fromkeys(variants, np.inf)
    out: dict[str, object] = {}
    for _ in range(rounds):  # interleaved repetitions
        for name, fn in variants.items():
            t0 = time.perf_counter()
            out[name] = fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    base_vaf = np.asarray(out["plain loop (baseline)"])
    t_base = best["plain loop (baseline)"]
    rows = []
    for name in variants:
        res = out[name]
        if isinstance(res, kd.synergy.SynergyExtractor):
            fitted = np.isfinite(res.vaf_curve_)
            diff = float(np.max(np.abs(res.vaf_curve_[fitted] - base_vaf[fitted])))
            ranks, n = _ranks(res.ranks_fitted_), str(res.n_synergies_)
        else:
            diff, ranks, n = 0.0, f"1..{top}", ""
        rows.append(
            [name, ranks, n, f"{best[name]:.2f}", f"{best[name] / t_base:.2f}", f"{diff:.1e}"]
        )
    report.table(
        f"1. Rank sweep on M {m.shape[0]} x {m.shape[1]}, {reps} replicates per rank, "
        f"best of {rounds}",
        ["variant", "ranks fitted", "n", "s", "vs plain loop", "max |VAF − plain|"],
        rows,
    )


def _ranks(ranks: list[int]) -> str:
    """ "1..4" for a run of ranks, "1..5, 8" with a gap."""
    parts, start = [], ranks[0]
    for a, b in zip(ranks, [*ranks[1:], None], strict=True):
        if b != a + 1:
            parts.append(str(a) if a == start else f"{start}..{a}")
            start = b
    return ", ".join(parts)


def _choices(curves: dict[str, np.ndarray], top: int) -> dict[str, int]:
    out = {}
    for name in RANK_RULES:
        rule = RankRule(name=name)
        if rule.needs_full_sweep:
            n = full_sweep_rank(rule, curves["vaf"], top)
        else:
            n = rank_decision(rule, curves["vaf"], curves["muscle"], curves["centred"], top)
        out[name] = -1 if n is None else int(n)
    return out


def _curves(m: np.ndarray, seed: int) -> dict[str, np.ndarray]:
    ext = kd.synergy.SynergyExtractor(
        max_synergies=8, n_replicates=3, tol=1e-3, random_state=seed, early_stop=False
    ).fit(m)
    return {
        "vaf": ext.vaf_curve_,
        "muscle": ext.muscle_vaf_curve_,
        "centred": ext.centred_vaf_curve_,
    }


def bench_rules(report: Report, quick: bool) -> None:
    from kdtransfer.datasets.known_rank import known_rank_session

    draws, pilots = (1, 1) if quick else (10, 20)
    n_values = (4,) if quick else (3, 4, 5)
    hits: dict[str, list[int]] = {name: [] for name in RANK_RULES}
    columns = []
    for n_true in n_values:
        count = dict.fromkeys(RANK_RULES, 0)
        for seed in range(draws):
            picks = _choices(_curves(known_rank_session(n_true, 100 * n_true + seed)[0], 0), 8)
            for name, n in picks.items():
                count[name] += n == n_true
        columns.append((f"{n_true} synergies ({draws} draws)", count))
    count = dict.fromkeys(RANK_RULES, 0)
    for seed in range(pilots):
        m = kd.io.align_session(kd.datasets.pilot_session(seed)).M
        for name, n in _choices(_curves(m, seed), 8).items():
            count[name] += n == 3
    columns.append((f"pilot, n = 3 ({pilots} seeds)", count))
    for name in RANK_RULES:
        hits[name] = [c[name] for _, c in columns]
    report.table(
        "2. Rank rules: draws in which the rule picks the true n (sweep n = 1..8)",
        ["rule", *[title for title, _ in columns]],
        [[name, *hits[name]] for name in RANK_RULES],
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes (smoke test)")
    parser.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    args = parser.parse_args(argv)
    report = Report(NAME, "NMF rank sweep and rank rules", argv)
    bench_sweep(report, args.quick)
    bench_rules(report, args.quick)
    report.write(None if args.out is None else Path(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
