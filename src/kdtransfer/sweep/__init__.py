"""Robustness sweeps: many closed-loop episodes over a design, a resumable table, maps.

- :func:`sweep` (``run``, also ``kd.sim.sweep``) — expand a design (``design``: grid, seeded
  random design, explicit scenarios, controller-parameter axes) into episodes, run them
  (``executors``: this process, a local process pool or Ray) and stream one row per episode
  (``episode``) into an append-only CSV (``store``) that a re-run resumes; the result is a
  :class:`SweepTable` (``table``).
- :func:`robustness_maps` (``maps``) — heatmaps of metrics over two swept fields with the pass
  threshold as a contour; :func:`write_report` (``report``) — a sweep folder's maps and report.
"""

import kdtransfer.sim  # noqa: F401  (first: kd.sim re-exports this package's sweep)
from kdtransfer.sweep.design import (
    Design,
    Episode,
    Grid,
    RandomDesign,
    ScenarioList,
    episode_id,
    expand,
)
from kdtransfer.sweep.episode import hybrid_factory, install_kernels, kernel_bundle, run_episode
from kdtransfer.sweep.executors import EXECUTORS, SweepError
from kdtransfer.sweep.run import sweep, table_path
from kdtransfer.sweep.store import EpisodeStore, SweepStoreError
from kdtransfer.sweep.table import SweepTable

__all__ = [
    "EXECUTORS",
    "Design",
    "Episode",
    "EpisodeStore",
    "Grid",
    "RandomDesign",
    "ScenarioList",
    "SweepError",
    "SweepStoreError",
    "SweepTable",
    "episode_id",
    "expand",
    "hybrid_factory",
    "install_kernels",
    "kernel_bundle",
    "run_episode",
    "sweep",
    "table_path",
]
