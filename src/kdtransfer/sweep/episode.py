"""Running episodes on a worker: controller factory, one tidy row per episode, kernel shipping.

A row holds ``episode_id``, ``index``, ``seed``, the point's axis values, the scenario's scalar
fields, every key of ``TrialResult.metrics``, two derived columns, ``wall_time`` (s, the whole
episode: controller construction, simulation and scoring) and ``error`` (None when the
episode ran; else ``ExceptionType: message`` on one line, and the metrics are missing). One
failing episode never stops its chunk.

Derived columns (computed here from the metrics and the scenario):

* ``draw_completion`` = draw_time / (t₁ − t₀): the fraction of the stroke (reference time from
  its first positive force sample t₀ to its end t₁) spent in DRAW; 0 when the stroke never
  started; clipped to [0, 1]. Used only when the metrics do not already contain it.
* ``limit_violations`` = torque_violations + position_violations + velocity_violations (ticks).

Each worker process builds the robot model (``kd.sim.default_robot``, cached per process) and
compiles the controller's kernels once (``control/hybrid/kernel/graph.py`` caches them per
process); later
episodes on the worker only build a controller from the cached parts. Workers that share no
disk with the driver get the driver's compiled kernel libraries as bytes
(:func:`kernel_bundle` → :func:`install_kernels`), written into their own kernel cache before
the first controller is built; a worker whose CasADi or generated source differs simply
compiles (or interprets) its own.
"""

from __future__ import annotations

import math
import os
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from kdtransfer.exceptions import ParameterError
from kdtransfer.sweep.design import CTRL_PREFIX, Episode, scenario_values

Row = dict[str, Any]
ControllerFactory = Callable[[Mapping[str, Any], Any, Any], Any]
_INSTALLED: set[str] = set()  # kernel files this process has installed from a bundle


def hybrid_factory(params: Mapping[str, Any], robot: Any, scenario: Any) -> Any:
    """The default controller factory: ``HybridForcePositionController`` at the scenario's rate,
    told the nominal surface, with the sweep's controller parameters.

    ``params`` keys: ``gains.<field>`` (replaces a field of ``HybridGains.for_period(dt)``),
    ``phases.<field>`` (a ``PhaseSettings`` field) or any other keyword argument of the
    controller (``force_cap``, ``friction_coefficient``, ``closed_form`` ...). Unknown names
    raise :class:`ParameterError`.
    """
    import dataclasses

    from kdtransfer.control.hybrid.controller import HybridForcePositionController
    from kdtransfer.control.hybrid.gains import HybridGains
    from kdtransfer.control.shared.phases import PhaseSettings
    from kdtransfer.interface.surface import SurfaceFrame

    dt = 1.0 / scenario.controller_rate
    gains: dict[str, Any] = {}
    phases: dict[str, Any] = {}
    kwargs: dict[str, Any] = {}
    gain_names = {f.name for f in dataclasses.fields(HybridGains)}
    phase_names = {f.name for f in dataclasses.fields(PhaseSettings)}
    for key, value in params.items():
        group, _, name = key.partition(".")
        if group == "gains" and name in gain_names:
            gains[name] = value
        elif group == "phases" and name in phase_names:
            phases[name] = value
        elif not name and key not in ("robot", "dt", "surface", "gains", "phases"):
            kwargs[key] = value
        else:
            raise ParameterError(
                f"unknown controller parameter {CTRL_PREFIX}{key}: expected ctrl.gains.<"
                f"{'|'.join(sorted(gain_names))}>, ctrl.phases.<{'|'.join(sorted(phase_names))}> "
                "or a keyword argument of HybridForcePositionController"
            )
    if gains:
        kwargs["gains"] = dataclasses.replace(HybridGains.for_period(dt), **gains)
    if phases:
        kwargs["phases"] = PhaseSettings(**phases)
    try:
        return HybridForcePositionController(robot, dt=dt, surface=SurfaceFrame(), **kwargs)
    except TypeError as exc:  # an unknown keyword argument
        raise ParameterError(f"controller parameters {sorted(params)}: {exc}") from None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def base_row(ep: Episode) -> Row:
    """The identification columns of an episode's row (no metrics)."""
    row: Row = {"episode_id": ep.episode_id, "index": ep.index, "seed": ep.seed}
    for k, v in ep.values.items():
        row[k] = v
    for k, v in scenario_values(ep.scenario).items():
        row.setdefault(k, v)
    return row


def error_row(ep: Episode, exc: BaseException | str, wall_time: float = math.nan) -> Row:
    """The row of an episode that failed with ``exc``."""
    row = base_row(ep)
    row["wall_time"] = wall_time
    row["error"] = exc if isinstance(exc, str) else _one_line(exc)
    return row


def derived(metrics: Mapping[str, float], scenario: Any) -> dict[str, float]:
    """``draw_completion`` and ``limit_violations`` (see the module docstring)."""
    out: dict[str, float] = {}
    if "draw_completion" not in metrics and "draw_time" in metrics:
        ref = scenario.resolved_reference()
        positive = [i for i, f in enumerate(ref.force) if f > 0.0]
        t0 = float(ref.t[positive[0]]) if positive else float(ref.t[0])
        span = float(ref.t1) - t0
        started = metrics.get("stroke_started", 1.0) == 1.0
        frac = metrics["draw_time"] / span if span > 0 and started else 0.0
        out["draw_completion"] = min(1.0, max(0.0, float(frac)))
    keys = ("torque_violations", "position_violations", "velocity_violations")
    if "limit_violations" not in metrics and all(k in metrics for k in keys):
        out["limit_violations"] = sum(int(metrics[k]) for k in keys)
    return out


def run_episode(ep: Episode, factory: ControllerFactory | None = None) -> Row:
    """Simulate one episode and return its row (errors become the row's ``error``)."""
    from kdtransfer.sim.runner import default_robot, simulate

    start = time.perf_counter()
    try:
        robot = default_robot()
        ctrl = (factory or hybrid_factory)(ep.params, robot, ep.scenario)
        res = simulate(ep.scenario, ctrl, seed=ep.seed, robot=robot)
    except Exception as exc:  # one failed episode is one row, never the end of the sweep
        return error_row(ep, exc, time.perf_counter() - start)
    row = base_row(ep)
    row.update({k: v for k, v in res.metrics.items()})
    row.update(derived(res.metrics, ep.scenario))
    row["wall_time"] = time.perf_counter() - start
    row["error"] = None
    return row


def run_chunk(
    episodes: Sequence[Episode],
    factory: ControllerFactory | None = None,
    bundle: Mapping[str, bytes] | None = None,
) -> list[Row]:
    """Rows of a chunk of episodes, in order (a worker's unit of work)."""
    if bundle:
        install_kernels(bundle)
    return [run_episode(ep, factory) for ep in episodes]


def warm_up(factory: ControllerFactory | None, episode: Episode | None) -> None:
    """Build the robot model and, with ``episode``, one controller: compiles its kernels."""
    from kdtransfer.sim.runner import default_robot

    robot = default_robot()
    if episode is not None:
        try:
            (factory or hybrid_factory)(episode.params, robot, episode.scenario)
        except Exception:
            pass


def kernel_bundle() -> dict[str, bytes]:
    """The compiled kernel libraries this process has loaded, file name → bytes."""
    from kdtransfer.control.shared.codegen import loaded_libraries

    out = {}
    for path in loaded_libraries().values():
        try:
            out[path.name] = path.read_bytes()
        except OSError:
            continue
    return out


def install_kernels(bundle: Mapping[str, bytes]) -> list[Path]:
    """Write a :func:`kernel_bundle` into this process's kernel cache (files missing there
    only, atomically); returns the files written. Done once per process and file."""
    from kdtransfer.control.shared.codegen import cache_dir

    written = []
    folder = cache_dir()
    for name, data in bundle.items():
        key = f"{folder}/{name}"
        if key in _INSTALLED:
            continue
        if "/" in name or not name.endswith(".so"):
            raise ParameterError(
                f"kernel bundle entries must be plain .so file names, got {name!r}"
            )
        target = folder / name
        if not target.exists():
            folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(dir=folder, suffix=".so.tmp")
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.replace(tmp, target)
            written.append(target)
        _INSTALLED.add(key)
    return written
