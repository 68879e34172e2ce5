"""Robustness maps: a metric over two swept fields, with the pass threshold as a contour.

For fields x and y, the episodes are grouped by their (x, y) values (or, for more than
``MAX_LEVELS`` distinct values of a field, by ``BINS`` equal-width bins of it). A cell shows
the *worst* value of its episodes (the largest for a metric where lower is better, the
smallest otherwise), whatever the other swept fields and the seed; it *passes* when every one
of its episodes ran and met the threshold. An episode that failed (``error``) fails its cell.

Default pass thresholds (:data:`DEFAULT_THRESHOLDS`; our choices for a drawing task, set
others with ``thresholds=``): force relative RMSE ≤ 5 %, path RMSE ≤ 1 mm, draw completion
≥ 95 %, limit violations (torque, joint position and speed, in ticks) = 0.

The boundary of a map (:meth:`RobustnessMap.boundary`) lists, for each value of x, the runs of
y values whose cells pass.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kdtransfer.exceptions import ParameterError, UnknownNameError
from kdtransfer.sweep.design import CTRL_PREFIX, LINE_FIELDS, SCENARIO_FIELDS
from kdtransfer.sweep.table import SweepTable

MAX_LEVELS = 25  # distinct values of a field shown as they are; more are binned
BINS = 10


@dataclass(frozen=True)
class Threshold:
    """Pass rule of one metric: ``value <= limit`` (``better="lower"``) or ``>= limit``.

    ``discrete``: a count (the contour is drawn half-way to the next count); ``scale`` and
    ``unit``: how values are shown (e.g. 1e3 and "mm" for a metric in m).
    """

    limit: float
    better: str = "lower"
    label: str = ""
    discrete: bool = False
    scale: float = 1.0
    unit: str = ""

    def __post_init__(self) -> None:
        if self.better not in ("lower", "higher"):
            raise ParameterError(f"Threshold.better must be 'lower' or 'higher', got {self.better}")
        if not math.isfinite(self.limit):
            raise ParameterError(f"Threshold.limit must be finite, got {self.limit}")

    def passes(self, values: NDArray[np.float64]) -> NDArray[np.bool_]:
        ok = np.isfinite(values)
        with np.errstate(invalid="ignore"):
            meet = values <= self.limit if self.better == "lower" else values >= self.limit
        return ok & meet

    @property
    def contour_level(self) -> float:
        if not self.discrete:
            return self.limit
        return self.limit + (0.5 if self.better == "lower" else -0.5)

    def describe(self) -> str:
        op = "≤" if self.better == "lower" else "≥"
        return f"{self.label or 'value'} {op} {self.limit * self.scale:g}{self.unit}"


DEFAULT_THRESHOLDS: dict[str, Threshold] = {
    "force_rel_rmse": Threshold(0.05, "lower", "force relative RMSE", scale=100, unit=" %"),
    "path_rmse": Threshold(1e-3, "lower", "path RMSE", scale=1e3, unit=" mm"),
    "draw_completion": Threshold(0.95, "higher", "draw completion", scale=100, unit=" %"),
    "limit_violations": Threshold(0, "lower", "limit violations", discrete=True, unit=" ticks"),
}


@dataclass
class RobustnessMap:
    """One metric over fields x (columns) and y (rows).

    Attributes:
        metric, x, y: column names; ``threshold`` its pass rule.
        xs, ys: the cell values of x and y (bin centres when binned).
        values: (len(ys), len(xs)) worst metric value per cell (NaN: no episode ran there).
        passed: (len(ys), len(xs)) whether every episode of the cell passed.
        episodes, failed: episodes per cell and how many of them raised an error.
    """

    metric: str
    x: str
    y: str
    threshold: Threshold
    xs: NDArray[np.float64]
    ys: NDArray[np.float64]
    values: NDArray[np.float64]
    passed: NDArray[np.bool_]
    episodes: NDArray[np.int64]
    failed: NDArray[np.int64]

    @property
    def pass_fraction(self) -> float:
        """Passing cells / cells with episodes."""
        have = self.episodes > 0
        return float(self.passed[have].mean()) if have.any() else math.nan

    def boundary(self) -> list[str]:
        """For each x: the y ranges whose cells pass (see the module docstring)."""
        lines = []
        for j, xv in enumerate(self.xs):
            runs, start = [], None
            col = self.passed[:, j] & (self.episodes[:, j] > 0)
            for i in range(len(self.ys) + 1):
                if i < len(self.ys) and col[i]:
                    start = i if start is None else start
                elif start is not None:
                    lo, hi = self.ys[start], self.ys[i - 1]
                    runs.append(f"{lo:.3g}" if start == i - 1 else f"[{lo:.3g}, {hi:.3g}]")
                    start = None
            where = ", ".join(runs) if runs else "nowhere"
            lines.append(f"{self.x} = {xv:.3g}: passes for {self.y} in {where}")
        return lines

    def summary(self) -> str:
        have = int((self.episodes > 0).sum())
        return (
            f"{self.metric} ({self.threshold.describe()}): {int(self.passed.sum())} of {have} "
            f"cells pass over {self.x} × {self.y}"
        )


def swept_fields(table: SweepTable) -> list[str]:
    """Numeric design columns (scenario fields, line and ``ctrl.`` parameters) that vary."""
    out = []
    for c in table.columns:
        if not (c in SCENARIO_FIELDS or c in LINE_FIELDS or c.startswith(CTRL_PREFIX)):
            continue
        values = table.column(c)
        if values.dtype == float and len(np.unique(values[np.isfinite(values)])) > 1:
            out.append(c)
    return out


def _levels(values: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """(cell values, cell index of every entry): the distinct values, or bin centres."""
    finite = values[np.isfinite(values)]
    distinct = np.unique(finite)
    if len(distinct) <= MAX_LEVELS:
        idx = np.searchsorted(distinct, values)
        return distinct, np.where(np.isfinite(values), idx, -1)
    edges = np.linspace(finite.min(), finite.max(), BINS + 1)
    idx = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, BINS - 1)
    return 0.5 * (edges[:-1] + edges[1:]), np.where(np.isfinite(values), idx, -1)


def robustness_map(table: SweepTable, metric: str, x: str, y: str, threshold: Threshold):
    """The :class:`RobustnessMap` of ``metric`` over ``x`` × ``y``."""
    for name in (metric, x, y):
        if name not in table.columns:
            raise UnknownNameError(f"no column {name!r} in the sweep table")
    xv, yv = table.column(x), table.column(y)
    if xv.dtype != float or yv.dtype != float:
        raise ParameterError(f"map fields must be numeric columns, got {x!r} and {y!r}")
    xs, xi = _levels(xv)
    ys, yi = _levels(yv)
    vals = table.column(metric)
    errors = np.array([bool(r.get("error")) for r in table.rows])
    ok = threshold.passes(vals) & ~errors
    shape = (len(ys), len(xs))
    worst = np.full(shape, np.nan)
    passed = np.ones(shape, dtype=bool)
    count = np.zeros(shape, dtype=np.int64)
    failed = np.zeros(shape, dtype=np.int64)
    pick = np.fmax if threshold.better == "lower" else np.fmin
    for k in range(len(table)):
        i, j = yi[k], xi[k]
        if i < 0 or j < 0:
            continue
        count[i, j] += 1
        failed[i, j] += int(errors[k])
        passed[i, j] &= bool(ok[k])
        worst[i, j] = pick(worst[i, j], vals[k])
    passed &= count > 0
    return RobustnessMap(metric, x, y, threshold, xs, ys, worst, passed, count, failed)


def robustness_maps(
    table: SweepTable,
    x: str | None = None,
    y: str | None = None,
    metrics: Sequence[str] | None = None,
    thresholds: Mapping[str, Threshold] | None = None,
) -> list[RobustnessMap]:
    """Maps of every metric with a threshold that the table has (default: the first two swept
    fields; metrics missing from the table are skipped)."""
    rules = {**DEFAULT_THRESHOLDS, **(thresholds or {})}
    if x is None or y is None:
        fields = [f for f in swept_fields(table) if f not in (x, y)]
        x = x or (fields.pop(0) if fields else None)
        y = y or (fields.pop(0) if fields else None)
    if x is None or y is None:
        raise ParameterError("robustness maps need two swept numeric fields; the table has fewer")
    names = list(metrics) if metrics is not None else list(rules)
    out = []
    for name in names:
        if name not in rules:
            raise ParameterError(f"no threshold for metric {name!r}: pass thresholds={{...}}")
        if name in table.columns:
            out.append(robustness_map(table, name, x, y, rules[name]))
    return out


def _edges(c: NDArray[np.float64]) -> NDArray[np.float64]:
    if len(c) == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[:-1] + c[1:])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def plot_map(m: RobustnessMap, path: Path | str) -> Path:
    """Save the map as a PNG: colour = worst value per cell (green passes, red fails, centred
    on the threshold), black contour = the threshold, × = a cell with a failed episode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize, TwoSlopeNorm

    th = m.threshold
    shown = m.values * th.scale
    level = th.contour_level * th.scale
    finite = shown[np.isfinite(shown)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    norm: Any = Normalize(lo, hi if hi > lo else lo + 1)
    if lo < level < hi:
        norm = TwoSlopeNorm(vcenter=level, vmin=lo, vmax=hi)
    cmap = "RdYlGn_r" if th.better == "lower" else "RdYlGn"
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    mesh = ax.pcolormesh(_edges(m.xs), _edges(m.ys), shown, cmap=cmap, norm=norm, shading="flat")
    unit = f" ({th.unit.strip()})" if th.unit else ""
    fig.colorbar(mesh, ax=ax, label=f"{th.label or m.metric}{unit}")
    if len(m.xs) > 1 and len(m.ys) > 1:
        worst_fail = hi + abs(hi - lo) + 1 if th.better == "lower" else lo - abs(hi - lo) - 1
        z = np.where(np.isfinite(shown), shown, worst_fail)
        ax.contour(m.xs, m.ys, z, levels=[level], colors="k", linewidths=1.8)
    bad = np.argwhere(m.failed > 0)
    if bad.size:
        ax.plot(m.xs[bad[:, 1]], m.ys[bad[:, 0]], "kx", ms=8, label="episode raised")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel(m.x)
    ax.set_ylabel(m.y)
    ax.set_title(f"{m.metric}: worst per cell; contour = pass limit, {th.describe()}", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
