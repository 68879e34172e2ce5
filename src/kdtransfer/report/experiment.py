"""The paper's experiment: every trial's Reference drawn by the simulated Gen2, recorded as logs.

``run_experiment(transfer, config)`` takes a fitted :class:`~kdtransfer.KinodynamicTransfer`,
builds ``kd.sim.Scenario.from_reference`` for each selected trial and variant (``"paper"``: the
fitted α; ``"calibrated"``: the least-squares α, with ``calibrate_alpha``) and runs
``kd.sim.simulate`` on each, sequentially or in ``jobs`` worker processes (spawned, so MuJoCo
and the BLAS threads of the parent are never forked). Each trial takes about 3.5 s of CPU at
1 kHz (``kdtransfer demo`` prints the wall times).

Controller phase thresholds. The paper's α = 20 gives F̂ of 0.1-0.6 N (weak) and up to 1.5 N
(strong). The controller runs as shipped: its ``PhaseSettings`` scale the contact and loss
thresholds with the requested force, so these sub-newton commands are drawn without a loss
(``ExperimentConfig(phase_settings={...})`` overrides them).
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from kdtransfer.exceptions import ParameterError, RenderError
from kdtransfer.pipeline import KinodynamicTransfer
from kdtransfer.report.logs import DemonstrationLog, RunLog, TrialLog
from kdtransfer.tracking import Reference

VARIANTS = ("paper", "calibrated")


@dataclass(frozen=True)
class ExperimentConfig:
    """What to run.

    Attributes:
        trials: trial indices (0-based) to simulate; None = all.
        calibrate_alpha: also run every trial with the least-squares α (variant "calibrated").
        jobs: worker processes (1 = in this process).
        seed: simulation noise seed (the same for every trial).
        phase_settings: ``PhaseSettings`` fields for the controller, None = its defaults.
        progress: show tqdm progress bars.
        video_dir: folder for a video of every simulated trial (``trial_NN_<variant>.<ext>``
            with its first frame as ``.png``; ``kd.sim.simulate(video=...)``); None: no video.
        video_format: ``"mp4"`` or ``"gif"``.
        frames_dir: when ``video_dir`` is None, folder for a still of the first frame of every
            simulated trial (``trial_NN_<variant>.png``, ``kd.sim.simulate(video="x.png")``).
            Where no OpenGL backend exists the trials run without it and the run's
            ``meta["frames_unavailable"]`` says why (the report shows that message).
    """

    trials: tuple[int, ...] | None = None
    calibrate_alpha: bool = False
    jobs: int = 1
    seed: int = 0
    phase_settings: dict[str, float] | None = None
    progress: bool = True
    video_dir: str | None = None
    video_format: str = "mp4"
    frames_dir: str | None = None


def demonstration_log(transfer: KinodynamicTransfer, session: str = "") -> DemonstrationLog:
    """The fit's arrays for Figs. 3-5."""
    a = transfer.aligned_
    cal = transfer.alpha_calibration_
    nan = float("nan")
    return DemonstrationLog(
        M=a.M,
        components=transfer.components_,
        activations=transfer.activations_,
        vaf_curve=transfer.vaf_curve_,
        t=a.t,
        boundaries=a.boundaries,
        force=a.force,
        force_hat=transfer.force_hat_,
        n_synergies=int(transfer.n_synergies_),
        force_synergy=int(transfer.force_synergy_),
        alpha=float(transfer.alpha_),
        alpha_calibrated=nan if cal is None else float(cal.alpha),
        calibration={"r": nan, "r2": nan, "rmse": nan}
        if cal is None
        else {"r": cal.r, "r2": cal.r2, "rmse": cal.rmse},
        labels=list(a.labels),
        channel_names=[f"ch{i + 1}" for i in range(a.M.shape[0])],
        session=session,
    )


def _controller(phase_settings: dict[str, Any] | None):
    if phase_settings is None:
        return None
    from kdtransfer.control import HybridForcePositionController, PhaseSettings
    from kdtransfer.sim import default_robot

    return HybridForcePositionController(
        default_robot(), dt=1e-3, phases=PhaseSettings(**phase_settings)
    )


def simulate_reference(
    ref: Reference,
    name: str,
    seed: int,
    phase_settings: dict[str, float] | None,
    progress: bool = False,
    video: Any = None,
) -> dict[str, Any]:
    """Simulate one reference; returns the compact traces of a TrialLog (picklable).
    ``video``: a file or ``VideoSpec`` to record the trial into (``kd.sim.simulate``). A still
    (``.png``) that cannot be rendered (no OpenGL backend) is left out: the trial runs without
    it and the returned ``"frame_error"`` holds the :class:`RenderError`'s message."""
    from kdtransfer.sim import PHASES, STATUSES, Scenario, simulate
    from kdtransfer.sim.video import as_video_spec

    start = time.perf_counter()
    scenario = Scenario.from_reference(ref, name=name)
    frame_error = None
    try:
        res = simulate(
            scenario, _controller(phase_settings), seed=seed, progress=progress, video=video
        )
    except RenderError as exc:
        if video is None or not as_video_spec(video).still:
            raise
        frame_error = str(exc)
        res = simulate(scenario, _controller(phase_settings), seed=seed, progress=progress)
    return {
        "frame_error": frame_error,
        "t": res.t,
        "contact_force": res.contact_force,
        "setpoint_force": res.setpoint_force,
        "tip_xy": res.tip_surface[:, :2],
        "ref_clock": res.ref_clock,
        "status": res.status,
        "phase": res.phase,
        "ctrl_tick": res.ctrl_tick,
        "mat_t": res.mat_t,
        "mat_sum": res.mat_sum,
        "stroke_start": float(res.stroke_start),
        "stroke_end": float(res.stroke_end),
        "metrics": {k: float(v) for k, v in res.metrics.items()},
        "status_names": [s.value for s in STATUSES],
        "phase_names": [p.value for p in PHASES],
        "wall_time": time.perf_counter() - start,
    }


def _video_specs(cfg: ExperimentConfig, keys: list[tuple[str, int]]) -> dict[tuple[str, int], Any]:
    """The VideoSpec of every trial: a video with its poster when ``cfg.video_dir`` is set,
    else a still of the first frame when ``cfg.frames_dir`` is set, else none."""
    if cfg.video_dir is None and cfg.frames_dir is None:
        return {}
    from kdtransfer.sim.video import VideoSpec

    if cfg.video_format not in ("mp4", "gif"):
        raise ParameterError(f"video_format must be 'mp4' or 'gif', got {cfg.video_format!r}")
    folder = Path(cfg.video_dir or cfg.frames_dir or "")
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for v, j in keys:
        stem = folder / f"trial_{j + 1:02d}_{v}"
        poster = stem.with_suffix(".png")
        out[v, j] = (
            VideoSpec(stem.with_suffix(f".{cfg.video_format}"), poster=poster)
            if cfg.video_dir is not None
            else VideoSpec(poster)
        )
    return out


def _warm_up() -> None:
    from kdtransfer.sim import default_robot

    default_robot()


def _trial_log(
    transfer: KinodynamicTransfer,
    j: int,
    variant: str,
    alpha: float,
    ref: Reference,
    sim: dict[str, Any],
) -> TrialLog:
    a = transfer.aligned_
    sl = a.trial_slice(j)
    track = transfer.tracks_[j]
    path = transfer.calibration_.to_drawing(track.position[:, track.valid], check=False)
    return TrialLog(
        index=j,
        label=a.labels[j],
        variant=variant,
        alpha=float(alpha),
        human_t=a.t[sl],
        human_force=a.force[sl],
        human_force_hat=transfer.force_hat(alpha)[sl],
        human_path_t=track.t[track.valid],
        human_path=path,
        ref_t=ref.t,
        ref_p=ref.p,
        ref_force=ref.force,
        ref_human_t=transfer.retiming(j).human_t,
        **sim,
    )


def run_experiment(
    transfer: KinodynamicTransfer, config: ExperimentConfig | None = None, session: str = ""
) -> RunLog:
    """Simulate the selected trials of the fitted session for each variant; returns the logs."""
    from tqdm import tqdm

    cfg = config or ExperimentConfig()
    n = len(transfer.tracks_)
    trials = tuple(range(n)) if cfg.trials is None else tuple(cfg.trials)
    if not trials or any(not 0 <= j < n for j in trials):
        raise ParameterError(f"trials must be indices in [0, {n - 1}], got {list(trials)}")
    if not (isinstance(cfg.jobs, int) and 1 <= cfg.jobs <= 64):
        raise ParameterError(f"jobs must be an integer in [1, 64], got {cfg.jobs!r}")
    alphas = {"paper": transfer.alpha_}
    if cfg.calibrate_alpha:
        if transfer.alpha_calibration_ is None:
            raise ParameterError("calibrate_alpha needs a transfer fitted on a session")
        alphas["calibrated"] = transfer.alpha_calibration_.alpha
    t0 = time.perf_counter()
    refs = {
        (v, j): transfer.reference(j, alpha)
        for j in tqdm(trials, desc="retiming paths", unit="trial", disable=not cfg.progress)
        for v, alpha in alphas.items()
    }
    retime_s = time.perf_counter() - t0
    jobs = [
        (key, ref, f"trial {key[1] + 1} ({transfer.labels_[key[1]]}, {key[0]})")
        for key, ref in refs.items()
    ]
    videos = _video_specs(cfg, [key for key, _, _ in jobs])
    t0 = time.perf_counter()
    sims: dict[tuple[str, int], dict[str, Any]] = {}
    bar = tqdm(total=len(jobs), desc="simulating trials", unit="trial", disable=not cfg.progress)
    try:
        if cfg.jobs == 1:
            for key, ref, name in jobs:
                sims[key] = simulate_reference(
                    ref, name, cfg.seed, cfg.phase_settings, video=videos.get(key)
                )
                bar.update()
        else:
            ctx = multiprocessing.get_context("spawn")
            workers = min(cfg.jobs, len(jobs))
            with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_warm_up) as pool:
                futures = {
                    pool.submit(
                        simulate_reference,
                        ref,
                        name,
                        cfg.seed,
                        cfg.phase_settings,
                        video=videos.get(key),
                    ): key
                    for key, ref, name in jobs
                }
                for fut in as_completed(futures):
                    sims[futures[fut]] = fut.result()
                    bar.update()
    finally:
        bar.close()
    sim_s = time.perf_counter() - t0
    frame_errors = {sim.pop("frame_error") for sim in sims.values()} - {None}
    logs = {
        v: [_trial_log(transfer, j, v, alphas[v], refs[v, j], sims[v, j]) for j in trials]
        for v in alphas
    }
    meta = {
        "session": session,
        "alpha": alphas,
        "trials": list(trials),
        "jobs": cfg.jobs,
        "seed": cfg.seed,
        "phase_settings": cfg.phase_settings,
        "retime_wall_s": retime_s,
        "simulate_wall_s": sim_s,
        "cpu_count": os.cpu_count(),
        "simulated_trials": len(jobs),
        "trial_wall_s": {f"{v}/{j + 1}": sims[v, j]["wall_time"] for v, j in sims},
    }
    if videos and cfg.video_dir is not None:
        folder = Path(cfg.video_dir).name
        meta["videos"] = {
            f"{v}/{j + 1}": {
                "video": f"{folder}/{spec.path.name}",
                "poster": f"{folder}/{spec.poster.name}" if spec.poster else None,
            }
            for (v, j), spec in videos.items()
        }
    elif videos and frame_errors:
        meta["frames_unavailable"] = sorted(frame_errors)[0]
    elif videos:
        folder = Path(cfg.frames_dir or "").name
        meta["frames"] = {
            f"{v}/{j + 1}": f"{folder}/{spec.path.name}" for (v, j), spec in videos.items()
        }
    return RunLog(demonstration_log(transfer, session), logs, meta)
