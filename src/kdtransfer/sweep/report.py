"""A sweep folder's report: robustness maps (PNG) and ``report.md`` with each map's boundary.

A sweep folder (``kdtransfer sweep --out DIR``) holds ``episodes.csv`` (the table),
``sweep.json`` (the design and settings) and, after :func:`write_report`, ``maps/*.png`` and
``report.md``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kdtransfer.sweep.maps import (
    RobustnessMap,
    Threshold,
    plot_map,
    robustness_maps,
    swept_fields,
)
from kdtransfer.sweep.run import TABLE_NAME
from kdtransfer.sweep.table import SweepTable

META_NAME = "sweep.json"


def is_sweep_folder(folder: Path | str) -> bool:
    """Whether ``folder`` holds a sweep's episode table."""
    return (Path(folder) / TABLE_NAME).is_file()


@dataclass
class SweepReport:
    """What :func:`write_report` made: the maps, their files, the report and its text lines."""

    maps: list[RobustnessMap]
    figures: dict[str, Path]
    markdown: Path
    lines: list[str] = field(default_factory=list)


def _stats(table: SweepTable) -> list[str]:
    wall = table.column("wall_time")
    ok = np.isfinite(wall)
    total = float(wall[ok].sum()) if ok.any() else math.nan
    return [
        f"{len(table)} episodes, {len(table.errors)} raised an error; "
        f"{total:.1f} s of episode wall time (sum over workers)"
    ]


def write_report(
    folder: Path | str,
    x: str | None = None,
    y: str | None = None,
    thresholds: Mapping[str, Threshold] | None = None,
) -> SweepReport:
    """Make the maps of a sweep folder and its ``report.md``; returns them with the report's
    text (a summary, then every map's pass count and threshold boundary)."""
    folder = Path(folder)
    table = SweepTable.read(folder / TABLE_NAME)
    meta: dict[str, Any] = {}
    if (folder / META_NAME).is_file():
        meta = json.loads((folder / META_NAME).read_text())
    axes = meta.get("map_fields") or [None, None]
    x, y = x or axes[0], y or axes[1]
    lines = _stats(table)
    if (x is None or y is None) and len(swept_fields(table)) < 2:
        maps = []
        lines.append("fewer than two swept numeric fields: no robustness maps")
    else:
        maps = robustness_maps(table, x, y, thresholds=thresholds)
    figures = {m.metric: plot_map(m, folder / "maps" / f"{m.metric}.png") for m in maps}
    md = ["# Robustness sweep", ""]
    if meta.get("command"):
        md += ["```", meta["command"], "```", ""]
    md += [*lines, ""]
    for m in maps:
        lines += ["", m.summary(), *("  " + b for b in m.boundary())]
        md += [f"## {m.threshold.label or m.metric}", "", m.summary() + ".", ""]
        md += [f"- {b}" for b in m.boundary()]
        md += ["", f"![{m.metric}](maps/{m.metric}.png)", ""]
    if table.errors:
        md += ["## Episodes that raised", ""]
        md += [
            f"- episode {r['index']} ({r['episode_id']}): {r['error']}" for r in table.errors[:20]
        ]
        if len(table.errors) > 20:
            md.append(f"- … and {len(table.errors) - 20} more (see {TABLE_NAME})")
        md.append("")
    path = folder / "report.md"
    path.write_text("\n".join(md))
    return SweepReport(maps, figures, path, lines)
