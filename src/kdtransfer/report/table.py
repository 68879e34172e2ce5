"""The per-trial summary: F_h, F̂ and F_r means and ranges, errors, controller status counts.

Per trial (all from its :class:`~kdtransfer.report.logs.TrialLog`):

* F_h, F̂: over the trial's aligned samples (the demonstration clock), N.
* F_r: the simulated mat's summed cells over its frames during the stroke, N.
* ``drawn``: the fraction of the planned stroke drawn (``draw_completion``).
* ``rmse_fr`` = √mean((F_r − F̂)²) over the mat frames while drawing (``mat_force_rmse``);
  ``rmse_f`` with MuJoCo's true contact force over the whole planned stroke, an undrawn tick
  counting F̂ as its error (``force_rmse``, see :mod:`kdtransfer.sim.metrics`).
* ``path_ref``: RMS distance pen tip ↔ setpoint over the whole planned stroke, mm
  (``path_rmse``);
  ``path_human``: RMS distance of the pen tip, while touching during the stroke, to the human
  fingertip path (calibrated, densified to 0.1 mm, nearest vertex by a k-d tree, then the
  exact distance to its two segments), mm.
* ``statuses``: controller ticks per :class:`~kdtransfer.control.ControllerStatus`.
"""

from __future__ import annotations

import csv
import math
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from kdtransfer.report.logs import TrialLog

CONTACT_N = 0.01  # N, the pen counts as touching above this (sim.metrics.CONTACT_EPS_N)
DENSIFY_M = 1e-4  # m, spacing of the densified human path


def _stats(x: np.ndarray) -> tuple[float, float, float]:
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    return float(x.mean()), float(x.min()), float(x.max())


def human_path_rmse(tr: TrialLog) -> float:
    """RMS distance (m) of the touching pen tip during the stroke to the human path."""
    touch = tr.stroke_mask & (tr.contact_force > CONTACT_N)
    if not touch.any() or tr.human_path.shape[0] < 2:
        return math.nan
    p = tr.human_path
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    dense_s = np.linspace(0.0, s[-1], max(2, int(s[-1] / DENSIFY_M) + 1))
    dense = np.column_stack([np.interp(dense_s, s, p[:, i]) for i in range(2)])
    q = tr.tip_xy[touch]
    _, i = cKDTree(dense).query(q)
    # exact distance to the two dense segments around the nearest vertex
    best = np.full(q.shape[0], np.inf)
    for lo in (i - 1, i):
        a = dense[np.clip(lo, 0, len(dense) - 2)]
        b = dense[np.clip(lo + 1, 1, len(dense) - 1)]
        ab = b - a
        u = np.clip(
            np.sum((q - a) * ab, axis=1) / np.maximum(np.sum(ab * ab, axis=1), 1e-30), 0.0, 1.0
        )
        best = np.minimum(best, np.linalg.norm(q - (a + u[:, None] * ab), axis=1))
    return float(np.sqrt(np.mean(best**2)))


def status_counts(tr: TrialLog) -> dict[str, int]:
    """Controller ticks per status name (only ticks where the controller ran)."""
    codes = tr.status[tr.ctrl_tick]
    return {tr.status_names[c]: int(n) for c, n in sorted(Counter(codes.tolist()).items())}


def trial_row(tr: TrialLog) -> dict[str, Any]:
    """The summary row of one trial (keys documented in the module docstring)."""
    fh = _stats(tr.human_force)
    fhat = _stats(tr.human_force_hat)
    fr = _stats(tr.mat_sum[tr.mat_stroke_mask])
    m = tr.metrics
    return {
        "trial": tr.index + 1,
        "label": tr.label,
        "variant": tr.variant,
        "alpha": tr.alpha,
        "fh_mean": fh[0],
        "fh_min": fh[1],
        "fh_max": fh[2],
        "fhat_mean": fhat[0],
        "fhat_min": fhat[1],
        "fhat_max": fhat[2],
        "fr_mean": fr[0],
        "fr_min": fr[1],
        "fr_max": fr[2],
        "drawn": m.get("draw_completion", math.nan),
        "rmse_fr": m.get("mat_force_rmse", math.nan),
        "rmse_f": m.get("force_rmse", math.nan),
        "path_ref_mm": 1e3 * m.get("path_rmse", math.nan),
        "path_human_mm": 1e3 * human_path_rmse(tr),
        "contact_losses": int(m.get("contact_losses", 0)),
        "draw_s": m.get("draw_time", math.nan),
        "statuses": status_counts(tr),
        "sim_wall_s": tr.wall_time,
    }


def rows(trials: list[TrialLog]) -> list[dict[str, Any]]:
    return [trial_row(tr) for tr in trials]


def _rng(r: dict[str, Any], key: str) -> str:
    return f"{r[key + '_mean']:.2f} [{r[key + '_min']:.2f}, {r[key + '_max']:.2f}]"


def _statuses(counts: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in counts.items())


HEADER = (
    "trial",
    "label",
    "F_h mean [min, max] N",
    "F̂ mean [min, max] N",
    "F_r mean [min, max] N",
    "drawn",
    "RMSE F_r−F̂ N",
    "RMSE F−F̂ N",
    "path vs ref mm",
    "path vs human mm",
    "losses",
    "statuses",
)


def table_cells(rs: list[dict[str, Any]]) -> list[list[str]]:
    """The rows as strings, in the order of :data:`HEADER`."""
    return [
        [
            str(r["trial"]),
            r["label"],
            _rng(r, "fh"),
            _rng(r, "fhat"),
            _rng(r, "fr"),
            f"{100 * r['drawn']:.1f} %",
            f"{r['rmse_fr']:.3f}",
            f"{r['rmse_f']:.3f}",
            f"{r['path_ref_mm']:.2f}",
            f"{r['path_human_mm']:.2f}",
            str(r["contact_losses"]),
            _statuses(r["statuses"]),
        ]
        for r in rs
    ]


def format_table(rs: list[dict[str, Any]]) -> str:
    """A fixed-width text table for the terminal."""
    cells = [list(HEADER), *table_cells(rs)]
    widths = [max(len(row[i]) for row in cells) for i in range(len(HEADER))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def group_means(rs: list[dict[str, Any]]) -> dict[str, dict[str, float]]:
    """Per label: mean over trials of F_h, F̂ and F_r means."""
    out: dict[str, dict[str, float]] = {}
    for label in dict.fromkeys(r["label"] for r in rs):
        sel = [r for r in rs if r["label"] == label]
        out[label] = {
            k: float(np.nanmean([r[k] for r in sel])) for k in ("fh_mean", "fhat_mean", "fr_mean")
        }
    return out


def write_csv(rs: list[dict[str, Any]], path: Path) -> None:
    """One row per trial; ``statuses`` as ``name=count;...``."""
    if not rs:
        return
    keys = list(rs[0].keys())
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rs:
            w.writerow({**r, "statuses": ";".join(f"{k}={v}" for k, v in r["statuses"].items())})
