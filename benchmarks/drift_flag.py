"""The gain-drift flag on new sessions of the pilot's subject: false alarms and detection time.

Usage:
    python -m benchmarks.drift_flag            # 24 clean + 48 drifted at 200 Hz, 24 + 24 at 1 kHz
    python -m benchmarks.drift_flag --quick    # 2 + 2 at 200 Hz (smoke run)

The model is fitted on the pilot (seed 0; at 200 Hz n = 3 by the 90 % rule swept to 4 with 3
replicates, as the tests; the pilot generated at 1 kHz, where that rule gives n = 2, with the
default noise-floor rule).
Each new session is the ten extra trials of ``pilot_session(0, extra_seed=s)`` streamed through
``CausalEnvelope`` and ``SessionMonitor`` (watching the force synergy) in 0.1 s chunks, weak and
strong trials alternating; "drifted" multiplies the raw EMG of the force synergy's five largest
channels by ``1 - loss``. Tables (accuracy, not timing): per loss, how many sessions raised
``gain_drift`` (clean: within 30 s; drifted: within 10 s), the flag times, the range of γ̂
(the force synergy's main-channel gain) and of Λ (its likelihood-ratio statistic), and how
many raised ``low_vaf``.
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

import kdtransfer as kd
from benchmarks.common import Report
from kdtransfer.synergy import SessionMonitor

NAME = "drift_flag"
ORDER = [0, 5, 1, 6, 2, 7, 3, 8, 4, 9]  # weak and strong alternate, as in use


def stream(model: kd.KinodynamicTransfer, session: kd.datasets.Demonstration, seconds: float):
    """The monitor after ``seconds`` of the session streamed in 0.1 s chunks."""
    fs = session.emg_rate
    env = kd.emg.CausalEnvelope(16, fs, model.window_s, scale=model.emg_scale_)
    mon = SessionMonitor(model.components_, fs=fs, watch=model.force_synergy_)
    chunk = max(1, round(0.1 * fs))
    for j in ORDER:
        raw = session.trials[j].emg
        for k in range(0, raw.shape[1], chunk):
            mon.update(env.process(raw[:, k : k + chunk]))
            if mon.history_ and mon.history_[-1].t >= seconds:
                return mon
    return mon


def new_session(seed: int, gains: np.ndarray, rate: float) -> kd.datasets.Demonstration:
    more = kd.datasets.pilot_session(0, extra_seed=seed, emg_rate=rate)
    trials = [dataclasses.replace(tr, emg=tr.emg * gains[:, None]) for tr in more.trials[10:]]
    return dataclasses.replace(more, trials=trials)


def bench(report: Report, quick: bool, rate: float) -> None:
    """One table: clean and drifted sessions with EMG at ``rate`` Hz."""
    seeds = range(7, 9) if quick else range(7, 31)
    params: dict = {"n_replicates": 3}
    if rate == 200.0:  # the tests' model: the 90 % rule with a short sweep gives n = 3 here
        params.update(max_synergies=4, rank_rule="vaf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = kd.KinodynamicTransfer(**params).fit(kd.datasets.pilot_session(0, emg_rate=rate))
    f = model.force_synergy_
    top = np.argsort(-model.components_[:, f])[:5]
    rows = []
    losses = [(0.0, 30.0), (0.3, 10.0)]
    if rate == 200.0 and not quick:
        losses.append((0.25, 10.0))
    for loss, seconds in losses:
        g = np.ones(16)
        g[top] = 1.0 - loss
        times, gam, lam, low = [], [], [], 0
        for s in seeds:
            mon = stream(model, new_session(s, g, rate), seconds)
            times.append(mon.flag_times_.get("gain_drift", np.nan))
            low += "low_vaf" in mon.flags_
            h = [x for x in mon.history_ if np.isfinite(x.group_gains[f])]
            gam += [x.group_gains[f] for x in h]
            lam += [x.drift_statistics[f] for x in h]
        t = np.asarray(times)
        hit = np.isfinite(t)
        rows.append(
            [
                "clean" if loss == 0 else f"{loss:.0%} loss",
                f"{seconds:g} s",
                f"{int(hit.sum())}/{t.size}",
                f"{np.nanmin(t):.1f}-{np.nanmax(t):.1f}" if hit.any() else "-",
                f"{min(gam):.2f}-{max(gam):.2f}",
                f"{min(lam):.1f}-{max(lam):.1f}",
                f"{low}/{t.size}",
            ]
        )
    rule = "90 % VAF, sweep to 4" if rate == 200.0 else "default noise floor"
    report.table(
        f"EMG at {rate:g} Hz (model: {rule}, n = {model.n_synergies_}); sessions extra_seed "
        f"{seeds.start}-{seeds.stop - 1} (gain_tolerance 0.2, drift_p 0.05)",
        ["session", "streamed", "gain_drift", "flag time, s", "γ̂ (all estimates)", "Λ", "low_vaf"],
        rows,
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="two sessions each (smoke test)")
    parser.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    args = parser.parse_args(argv)
    report = Report(NAME, "Gain-drift flag: clean and drifted sessions", argv)
    for rate in (200.0,) if args.quick else (200.0, 1000.0):
        bench(report, args.quick, rate)
    report.write(None if args.out is None else Path(args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
