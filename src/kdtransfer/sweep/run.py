"""``kd.sim.sweep``: many closed-loop episodes over a design, streamed to a resumable table."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from kdtransfer.exceptions import ParameterError
from kdtransfer.sim.scenario import Scenario
from kdtransfer.sweep.design import Design, Episode, as_design, expand
from kdtransfer.sweep.episode import ControllerFactory, Row
from kdtransfer.sweep.executors import EXECUTORS, run_inline, run_local, run_ray
from kdtransfer.sweep.store import EpisodeStore, normalise
from kdtransfer.sweep.table import SweepTable

TABLE_NAME = "episodes.csv"
MAX_CHUNK = 16


def table_path(out: Path | str) -> Path:
    """The CSV file of ``out``: itself when it ends in ``.csv``, else ``out/episodes.csv``."""
    p = Path(out)
    return p if p.suffix.lower() == ".csv" else p / TABLE_NAME


def default_chunk_size(n_todo: int, workers: int) -> int:
    """About four chunks per worker, 1 … 16 episodes each."""
    return max(1, min(MAX_CHUNK, n_todo // (4 * max(1, workers))))


def sweep(
    design: Design | Mapping[str, Any] | Sequence[Scenario],
    *,
    n: int | None = None,
    base: Scenario | Mapping[str, Any] | None = None,
    seed: int = 0,
    repeats: int = 1,
    controller_factory: ControllerFactory | None = None,
    out: Path | str | None = None,
    executor: str = "local",
    workers: int | None = None,
    address: str | None = None,
    chunk_size: int | None = None,
    progress: bool = True,
    on_rows: Callable[[list[Row]], None] | None = None,
    ray_init: Mapping[str, Any] | None = None,
) -> SweepTable:
    """Run every episode of a design and return one tidy row per episode.

    Args:
        design: a mapping ``{axis: [values ...]}`` (a grid), with ``n`` a mapping
            ``{axis: distribution}`` (a seeded random design, see
            :class:`~kdtransfer.sweep.design.RandomDesign`), a list of Scenarios, or a
            :class:`~kdtransfer.sweep.design.Design`. Axes are Scenario fields, line parameters
            (``force``, ``length``, ``duration``, ``speed``) and controller parameters
            (``ctrl.force_cap``, ``ctrl.gains.omega_xy``, ``ctrl.phases.force_rate`` ...).
        n: number of random points (only with a mapping of distributions).
        base: a Scenario whose fields the points replace, or a mapping of fixed axis values
            (default: the 12 cm, 8 N, 3 s line with the points' values).
        seed: the random design's seed, and the noise seed of replicate 0 (replicate r uses
            ``seed + r``). The same arguments give the same table on every executor.
        repeats: episodes per point (noise seeds ``seed … seed + repeats − 1``).
        controller_factory: ``f(params, robot, scenario) -> controller``, called on the worker
            for every episode (default :func:`~kdtransfer.sweep.episode.hybrid_factory`). For
            ``executor="local"`` it must be picklable (a module-level function).
        out: a CSV file, or a folder for ``episodes.csv``. Rows are appended as episodes
            finish; running the same sweep again on the same file skips the episodes already
            in it (resume after Ctrl-C or a crash). None: keep the table in memory only.
        executor: ``"local"`` (process pool, default), ``"ray"`` or ``"inline"`` (this
            process); see :mod:`kdtransfer.sweep.executors`.
        workers: processes for ``"local"`` (default ``os.cpu_count()``); for ``"ray"`` the
            most tasks in flight and the CPUs of a Ray started here (default: no cap, and
            ``os.cpu_count()`` CPUs for a local Ray).
        address: Ray cluster address (``"auto"``, ``"ray://host:10001"``); None starts a local
            Ray (``executor="ray"`` only).
        chunk_size: episodes per task (default :func:`default_chunk_size`).
        progress: show a tqdm bar (episodes/s, ETA, errors so far).
        on_rows: called in this process with each chunk's new rows after they are written.
        ray_init: extra keyword arguments for ``ray.init`` (e.g. ``runtime_env``).

    Returns:
        the :class:`SweepTable` of every episode of the design (done before or now), in
        design order.
    """
    if executor not in EXECUTORS:
        raise ParameterError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if address is not None and executor != "ray":
        raise ParameterError(f"address is only used with executor='ray', got {executor!r}")
    if workers is not None and not (isinstance(workers, int) and 1 <= workers <= 4096):
        raise ParameterError(f"workers must be an integer in [1, 4096], got {workers!r}")
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    if chunk_size is not None and not (isinstance(chunk_size, int) and chunk_size >= 1):
        raise ParameterError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    episodes = expand(as_design(design, n, seed), base, seed, repeats)
    seen: dict[str, int] = {}
    for ep in episodes:
        if ep.episode_id in seen:
            raise ParameterError(
                f"episodes {seen[ep.episode_id]} and {ep.index} of the design are identical "
                "(same scenario, controller parameters and seed): remove the duplicate value"
            )
        seen[ep.episode_id] = ep.index
    store = EpisodeStore(table_path(out)) if out is not None else None
    memory: dict[str, Row] = {}
    todo = [ep for ep in episodes if store is None or ep.episode_id not in store]
    size = chunk_size or default_chunk_size(len(todo), n_workers)
    chunks = [todo[i : i + size] for i in range(0, len(todo), size)]
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(total=len(todo), unit="episode", desc=f"sweep ({executor})", smoothing=0.1)
    n_errors = 0

    def deliver(rows: list[Row]) -> None:
        nonlocal n_errors
        written = store.append(rows) if store is not None else [normalise(r) for r in rows]
        if store is None:
            memory.update((str(r["episode_id"]), r) for r in written)
        n_errors += sum(1 for r in written if r.get("error"))
        if bar is not None:
            bar.update(len(rows))
            bar.set_postfix(errors=n_errors, refresh=False)
        if on_rows is not None:
            on_rows(written)

    try:
        if chunks:
            if executor == "inline":
                run_inline(chunks, controller_factory, deliver)
            elif executor == "local":
                run_local(chunks, controller_factory, deliver, n_workers)
            else:
                run_ray(chunks, controller_factory, deliver, workers, address, ray_init)
    finally:
        if bar is not None:
            bar.close()
    return _table(episodes, store, memory)


def _table(episodes: list[Episode], store: EpisodeStore | None, memory: dict[str, Row]):
    source = store.rows if store is not None else memory
    rows = [source[ep.episode_id] for ep in episodes if ep.episode_id in source]
    columns = store.columns if store is not None else (list(rows[0]) if rows else [])
    return SweepTable(rows, columns, store.path if store is not None else None)


def is_missing(value: Any) -> bool:
    """None or NaN."""
    return value is None or (isinstance(value, float) and math.isnan(value))
