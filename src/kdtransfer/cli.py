"""The ``kdtransfer`` command: demo, fit, simulate, sweep, report, bench, live.

Every subcommand has ``--help``. Errors the library raises on purpose (``KdTransferError``) and
file-system errors (``OSError``) are printed as one line, ``kdtransfer: error: ...``, on stderr
with exit code 1 (2 for bad command-line usage, from argparse); no traceback.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any

from kdtransfer.exceptions import KdTransferError, ParameterError

DEFAULT_OUT = "kdtransfer-demo"


# ---------------------------------------------------------------------- shared helpers
def load_any_session(spec: str | None):
    """``None``/``"pilot"``/``"pilot:SEED"`` → the embedded pilot, ``*.xdf`` → a LabRecorder
    recording (``kd.io.load_xdf``), else a session file/folder."""
    from kdtransfer.datasets import pilot_session
    from kdtransfer.io import load_session

    if spec is None or spec == "pilot" or spec.startswith("pilot:"):
        seed_text = "0" if spec is None or spec == "pilot" else spec.split(":", 1)[1]
        try:
            seed = int(seed_text)
        except ValueError:
            raise ParameterError(f"pilot seed must be an integer, got {seed_text!r}") from None
        return pilot_session(seed), f"embedded pilot session (seed {seed})"
    path = Path(spec)
    if not path.exists():
        raise FileNotFoundError(
            f"session {spec!r} not found (give a session file/folder or 'pilot')"
        )
    if path.suffix.lower() in (".xdf", ".xdfz"):
        from kdtransfer.io import load_xdf

        return load_xdf(path), str(path)
    return load_session(path), str(path)


def _transfer(args: argparse.Namespace):
    from kdtransfer.pipeline import KinodynamicTransfer

    return KinodynamicTransfer(
        alpha=args.alpha,
        calibrate_alpha=getattr(args, "calibrate_alpha_fit", False),
        n_synergies=args.n_synergies,
        n_replicates=args.replicates,
        emg_reference=args.emg_reference,
    )


def _add_fit_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--alpha", type=float, default=20.0, help="gain α of F̂ = α c_F (default 20)")
    p.add_argument(
        "--n-synergies", type=int, default=None, help="fix n (default: the noise-floor rank rule)"
    )
    p.add_argument("--replicates", type=int, default=10, help="NMF restarts per rank (default 10)")
    p.add_argument(
        "--emg-reference",
        choices=("rms", "max"),
        default="rms",
        help="per-channel EMG reference: rms over the session (default) or the paper's maximum",
    )


def _example_trials(labels: list[str]) -> tuple[int, ...]:
    """One trial per label, the middle of its group (what --quick simulates)."""
    picks = []
    for label in dict.fromkeys(labels):
        group = [j for j, lab in enumerate(labels) if lab == label]
        picks.append(group[(len(group) - 1) // 2])
    return tuple(picks)


# ---------------------------------------------------------------------- commands
def cmd_demo(args: argparse.Namespace) -> int:
    from kdtransfer.report import ExperimentConfig, format_table, render, rows, run_experiment

    start = time.perf_counter()
    out = Path(args.out)
    session, desc = load_any_session(args.session)
    if args.quick:
        args.replicates = min(args.replicates, 3)
    print(f"kdtransfer demo: {desc}, {session.n_trials} trials → {out}/", file=sys.stderr)
    print("fitting synergies, force command and fingertip paths ...", file=sys.stderr)
    transfer = _transfer(args).fit(session)
    fit_s = time.perf_counter() - start
    trials = _example_trials(session.labels) if args.quick else None
    jobs = args.jobs if args.jobs else min(2, os.cpu_count() or 1)
    config = ExperimentConfig(
        trials=trials,
        calibrate_alpha=args.calibrate_alpha,
        jobs=jobs,
        seed=args.seed,
        progress=not args.no_progress,
        video_dir=str(out / "videos") if args.video else None,
        video_format=args.video or "mp4",
        frames_dir=None if args.video or args.no_frames else str(out / "frames"),
    )
    run = run_experiment(transfer, config, session=desc)
    out.mkdir(parents=True, exist_ok=True)
    transfer.save(out / "model.npz")
    run.meta.update(fit_wall_s=fit_s, quick=bool(args.quick))
    run.meta["total_wall_s"] = time.perf_counter() - start
    run.save(out)
    paths = render(run, out, html=not args.no_html)
    run.meta["total_wall_s"] = time.perf_counter() - start
    run.save(out)  # with the final wall time (the report shows the time up to rendering)
    for variant, trials_log in run.trials.items():
        print(f"\n{variant}: α = {run.meta['alpha'][variant]:.4g}")
        print(format_table(rows(trials_log)))
    figs = sorted(p.name for k, p in paths.items() if str(p).endswith(".png"))
    print(f"\nfigures: {', '.join(figs)}")
    print(f"report: {paths['markdown']}" + (f", {paths['html']}" if "html" in paths else ""))
    if run.meta.get("videos"):
        print(f"videos: {len(run.meta['videos'])} in {out / 'videos'}")
    elif run.meta.get("frames"):
        print(f"first frames: {len(run.meta['frames'])} in {out / 'frames'}")
    elif run.meta.get("frames_unavailable"):
        print(f"no first frames: {run.meta['frames_unavailable']}", file=sys.stderr)
    print(
        f"wall time: {run.meta['total_wall_s']:.1f} s (fit {fit_s:.1f} s, retime "
        f"{run.meta['retime_wall_s']:.1f} s, simulate {run.meta['simulate_wall_s']:.1f} s "
        f"with {jobs} process(es))"
    )
    return 0


def cmd_fit(args: argparse.Namespace) -> int:
    session, desc = load_any_session(args.session)
    args.calibrate_alpha_fit = args.calibrate_alpha
    model = _transfer(args).fit(session)
    path = model.save(args.output, overwrite=args.force)
    cal = model.alpha_calibration_
    ls = "none positive" if cal is None else f"{cal.alpha:.4g}, r = {cal.r:.3f}"
    print(
        f"fitted {desc}: n = {model.n_synergies_} synergies "
        f"(VAF {100 * model.vaf_curve_[model.n_synergies_ - 1]:.1f} %), force synergy "
        f"w_{model.force_synergy_ + 1}, α = {model.alpha_:.4g} (least squares: {ls}) → {path}"
    )
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from kdtransfer.report import simulate_reference
    from kdtransfer.report.logs import write_npz

    phases = None  # the controller's own PhaseSettings
    if args.model is not None:
        from kdtransfer.pipeline import KinodynamicTransfer

        model = KinodynamicTransfer.load(args.model)
        session, desc = load_any_session(args.session)
        if not 1 <= args.trial <= session.n_trials:
            raise ParameterError(f"--trial must be in [1, {session.n_trials}], got {args.trial}")
        ref = model.transform(session, trials=[args.trial - 1])[0]
        if args.alpha is not None:
            ref = ref.with_force(ref.force * (args.alpha / model.alpha_))
        name = f"{desc}, trial {args.trial}"
    else:
        from kdtransfer.sim import line_reference

        ref = line_reference(args.force, args.length, args.duration)
        name = f"line {args.length * 100:g} cm at {args.force:g} N"
    sim = simulate_reference(ref, name, args.seed, phases, progress=not args.no_progress)
    print(f"{name}: simulated {sim['t'].size} ticks in {sim['wall_time']:.1f} s")
    for key, value in sim["metrics"].items():
        print(f"  {key:>26s}: {value:.6g}")
    if args.out is not None:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        arrays = {k: v for k, v in sim.items() if hasattr(v, "shape")}
        meta = {k: v for k, v in sim.items() if not hasattr(v, "shape")}
        write_npz(out / "simulation.npz", arrays, {"kind": "simulation", "name": name, **meta})
        (out / "metrics.json").write_text(json.dumps(sim["metrics"], indent=2))
        print(f"logs: {out / 'simulation.npz'}, {out / 'metrics.json'}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from kdtransfer.sweep.cli_support import run_sweep_command

    return run_sweep_command(args)


def cmd_report(args: argparse.Namespace) -> int:
    from kdtransfer.report import rebuild
    from kdtransfer.sweep.report import is_sweep_folder

    if is_sweep_folder(args.run_dir):
        from kdtransfer.sweep.cli_support import print_sweep_report

        return print_sweep_report(Path(args.run_dir), args.threshold)

    paths = rebuild(Path(args.run_dir), html=not args.no_html)
    n_fig = sum(str(p).endswith(".png") for p in paths.values())
    print(f"report: {paths['markdown']} ({n_fig} figures re-made from {args.run_dir}/logs)")
    return 0


def find_benchmarks() -> Path | None:
    """``benchmarks/run_all.py`` of the source checkout ($KDTRANSFER_BENCHMARKS, the repository
    of this package, or the current folder), or None."""
    env = os.environ.get("KDTRANSFER_BENCHMARKS")
    here = Path(__file__).resolve()
    folders = [Path(env)] if env else []
    folders += [here.parents[2] / "benchmarks", Path.cwd() / "benchmarks"]
    for folder in folders:
        if (folder / "run_all.py").is_file():
            return folder / "run_all.py"
    return None


def cmd_bench(args: argparse.Namespace) -> int:
    script = find_benchmarks()
    if script is None:
        raise KdTransferError(
            "benchmarks/run_all.py not found: benchmarks are not installed with the package; run "
            "from a source checkout or set KDTRANSFER_BENCHMARKS to its benchmarks folder"
        )
    # the checkout's root: run_all.py imports the (uninstalled) ``benchmarks`` package
    sys.path.insert(0, str(script.parent.parent))
    spec = importlib.util.spec_from_file_location("kdtransfer_bench_run_all", script)
    module = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    if not hasattr(module, "main"):
        raise KdTransferError(f"{script} has no main(argv)")
    result = module.main(list(args.bench_args))
    return int(result or 0)


def cmd_live(args: argparse.Namespace) -> int:
    from kdtransfer.live import LiveConfig, LiveTransfer
    from kdtransfer.pipeline import KinodynamicTransfer

    model = KinodynamicTransfer.load(args.model)
    config = LiveConfig(
        emg_type=args.emg_type,
        emg_name=args.emg_name,
        fingertip_type=None if args.no_fingertip else args.fingertip_type,
        output_name=args.output_name,
        stale_after=args.stale_after,
        stop_after=args.stop_after,
        resolve_timeout=args.resolve_timeout,
        donning_s=args.donning_s if args.donning_s > 0 else None,
    )
    live = LiveTransfer(model, config)
    print(
        f"live: waiting for an LSL stream of type {args.emg_type!r} "
        f"(up to {args.resolve_timeout:g} s); Ctrl-C to stop",
        file=sys.stderr,
    )
    result: dict[str, Any] = {}

    def work() -> None:
        try:
            result["report"] = live.run(duration=args.duration, max_samples=args.max_samples)
        except BaseException as exc:  # handed to the main thread
            result["error"] = exc

    worker = threading.Thread(target=work, name="kdtransfer-live", daemon=True)
    worker.start()
    interrupted = False
    while worker.is_alive():
        try:
            worker.join(0.2)
        except KeyboardInterrupt:  # Ctrl-C: stop the loop, still print what it did
            interrupted = True
            live.stop()
    if "error" in result:
        raise result["error"]
    print(result["report"].summary())
    return 130 if interrupted else 0


# ---------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    from kdtransfer import __version__

    parser = argparse.ArgumentParser(
        prog="kdtransfer",
        description="Muscle-synergy kinodynamic transfer: demonstration → Kinova Gen2 references, "
        "simulated drawing, report, live LSL mode.",
    )
    parser.add_argument("--version", action="version", version=f"kdtransfer {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "demo",
        help="reproduce the paper's experiment and Figs. 3-8",
        description="Fit on a session (default: the embedded pilot), draw every "
        "trial in the MuJoCo simulation, write figures, report and logs.",
    )
    p.add_argument("--session", default=None, help="session file/folder, .xdf or pilot[:SEED]")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output folder (default ./{DEFAULT_OUT})")
    p.add_argument(
        "--calibrate-alpha",
        action="store_true",
        help="also run every trial with α fitted to F_h (least squares)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="one weak and one strong trial, 3 NMF restarts (for tests)",
    )
    p.add_argument("--jobs", type=int, default=0, help="worker processes (default min(2, CPUs))")
    p.add_argument("--seed", type=int, default=0, help="simulation noise seed")
    p.add_argument("--no-html", action="store_true", help="Markdown report only")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument(
        "--video",
        nargs="?",
        const="mp4",
        choices=("mp4", "gif"),
        default=None,
        help="also render every trial to OUT/videos/ (mp4 default, or gif; needs the video extra)",
    )
    p.add_argument(
        "--no-frames",
        action="store_true",
        help="without --video: no first frame of each trial in OUT/frames/ and the report",
    )
    _add_fit_options(p)
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser(
        "fit",
        help="fit a transfer model on a session and save it",
        description="Fit synergies, force synergy, α and the surface calibration.",
    )
    p.add_argument("session", help="session file/folder or pilot[:SEED]")
    p.add_argument("-o", "--output", required=True, help="model file to write (.npz)")
    p.add_argument("--calibrate-alpha", action="store_true", help="fit α to F_h")
    p.add_argument("--force", action="store_true", help="overwrite an existing model file")
    _add_fit_options(p)
    p.set_defaults(func=cmd_fit)

    p = sub.add_parser(
        "simulate",
        help="simulate one drawing trial",
        description="Simulate a straight line (default) or one trial of a session "
        "through a fitted model (--model with --session and --trial).",
    )
    p.add_argument("--model", default=None, help="fitted model file (kdtransfer fit)")
    p.add_argument("--session", default=None, help="session for --model (default: pilot)")
    p.add_argument("--trial", type=int, default=1, help="trial number, 1-based (default 1)")
    p.add_argument("--alpha", type=float, default=None, help="override the model's α")
    p.add_argument("--force", type=float, default=1.0, help="line force, N (default 1)")
    p.add_argument("--length", type=float, default=0.12, help="line length, m (default 0.12)")
    p.add_argument("--duration", type=float, default=3.0, help="line duration, s (default 3)")
    p.add_argument("--seed", type=int, default=0, help="simulation noise seed")
    p.add_argument("--out", default=None, help="folder for simulation.npz and metrics.json")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_simulate)

    from kdtransfer.sweep.cli_support import add_sweep_parser, add_threshold_option

    add_sweep_parser(sub, cmd_sweep)

    p = sub.add_parser(
        "report", help="re-make figures and report of a demo run (or maps of a sweep folder)"
    )
    p.add_argument(
        "run_dir", metavar="RUN_DIR", help="a folder written by kdtransfer demo or sweep"
    )
    p.add_argument("--no-html", action="store_true", help="Markdown report only")
    add_threshold_option(p)
    p.set_defaults(func=cmd_report)

    p = sub.add_parser(
        "bench",
        help="run benchmarks/run_all.py (source checkout only)",
        description="Calls main(argv) of benchmarks/run_all.py with the remaining arguments.",
    )
    p.add_argument(
        "bench_args",
        nargs="*",
        metavar="ARG",
        help="arguments for run_all.py (use `bench -- --help` for its help)",
    )
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser(
        "live",
        help="live F̂ from an LSL EMG stream (needs pylsl)",
        description="Read a 16-channel EMG stream from LSL, publish F̂ and the "
        "activations as an LSL stream of type 'Force'.",
    )
    p.add_argument("--model", required=True, help="fitted model file (kdtransfer fit)")
    p.add_argument("--emg-type", default="EMG", help="LSL type of the EMG stream (default EMG)")
    p.add_argument("--emg-name", default=None, help="select the EMG stream by name instead")
    p.add_argument("--fingertip-type", default="Fingertip", help="LSL type of the fingertip stream")
    p.add_argument("--no-fingertip", action="store_true", help="do not look for a fingertip stream")
    p.add_argument("--output-name", default="kdtransfer", help="name of the output stream")
    p.add_argument("--stale-after", type=float, default=0.25, help="s of silence → stale")
    p.add_argument("--stop-after", type=float, default=1.0, help="s of silence → stop force")
    p.add_argument("--resolve-timeout", type=float, default=10.0, help="s to wait for the stream")
    p.add_argument(
        "--donning-s",
        type=float,
        default=5.0,
        help="s of EMG checked for a re-donned armband at start (0: no check; default 5)",
    )
    p.add_argument("--duration", type=float, default=None, help="stop after this many s")
    p.add_argument("--max-samples", type=int, default=None, help="stop after this many samples")
    p.set_defaults(func=cmd_live)
    return parser


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``kdtransfer`` console script; returns the exit code."""
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    bench_args = None
    if argv and argv[0] == "bench" and argv[1:2] not in (["-h"], ["--help"]):
        # everything after `bench` goes to run_all.py verbatim (argparse's REMAINDER would
        # reject leading options); `bench -- --help` passes --help on
        bench_args = argv[2:] if argv[1:2] == ["--"] else argv[1:]
        argv = ["bench"]
    args = parser.parse_args(argv)
    if bench_args is not None:
        args.bench_args = bench_args
    try:
        return int(args.func(args))
    except (KdTransferError, OSError) as exc:
        print(f"kdtransfer: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("kdtransfer: interrupted", file=sys.stderr)
        return 130


def _run() -> Any:  # pragma: no cover - `python -m kdtransfer.cli`
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    _run()
