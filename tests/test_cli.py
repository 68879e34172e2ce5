"""The kdtransfer command: every subcommand run in-process through cli.main, one via the
console script; bad paths and corrupt files give one-line errors and exit code 1."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kdtransfer import cli
from kdtransfer.pipeline import KinodynamicTransfer
from kdtransfer.report import RunLog

COMMANDS = ["demo", "fit", "simulate", "report", "bench", "live"]
PAPER_FIGURES = [
    "fig3_synergies",
    "fig4_human_force",
    "fig5_force_command",
    "fig6_fh_vs_fr",
    "fig7_fr_weak_strong",
    "fig8_paths",
]


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code: int, err: str, *fragments: str) -> None:
    assert code == 1
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kdtransfer: error: "), err
    assert "Traceback" not in err
    for frag in fragments:
        assert frag in lines[0], lines[0]


@pytest.fixture(scope="module")
def model_path(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("fit") / "model.npz"
    assert cli.main(["fit", "pilot", "-o", str(path), "--replicates", "2"]) == 0
    return path


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory) -> tuple[Path, str]:
    """One quick demo with the calibrated-α variant, shared by the demo/report tests."""
    out = tmp_path_factory.mktemp("demo")
    capture = tmp_path_factory.mktemp("stdout") / "stdout.txt"
    with open(capture, "w") as fh:
        old = sys.stdout
        sys.stdout = fh
        try:
            code = cli.main(
                ["demo", "--quick", "--calibrate-alpha", "--no-progress", "--out", str(out)]
            )
        finally:
            sys.stdout = old
    assert code == 0
    return out, capture.read_text()


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_everywhere(capsys, command) -> None:
    argv = ["--help"] if command is None else [command, "--help"]
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: kdtransfer")
    if command is None:
        assert all(c in out for c in COMMANDS)


def test_usage_errors_exit_2(capsys) -> None:
    with pytest.raises(SystemExit) as exc:
        cli.main(["fit", "pilot"])  # -o missing
    assert exc.value.code == 2
    assert "required" in capsys.readouterr().err


@pytest.mark.slow
def test_demo_writes_figures_report_and_logs(demo_dir) -> None:
    out, stdout = demo_dir
    for name in [*PAPER_FIGURES, "vaf_curve", "alpha_comparison", "fig6_fh_vs_fr_calibrated"]:
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000, name
    md = (out / "report.md").read_text(encoding="utf-8")
    assert all(f"figures/{name}.png" in md for name in PAPER_FIGURES)
    assert (out / "report.html").is_file() and (out / "model.npz").is_file()
    run = RunLog.load(out)
    assert set(run.trials) == {"paper", "calibrated"}
    assert [t.index for t in run.trials["paper"]] == [2, 7]  # --quick: one weak, one strong
    assert run.meta["alpha"]["paper"] == 20.0 and run.meta["alpha"]["calibrated"] > 20.0
    assert (out / "logs" / "summary_paper.csv").is_file()
    # no --video: a still of each trial's first frame, shown in the report
    for variant in ("paper", "calibrated"):
        for t in run.trials[variant]:
            name = f"frames/trial_{t.index + 1:02d}_{variant}.png"
            assert (out / name).stat().st_size > 1_000 and f"]({name})" in md, name
    assert "first frames: 4 in" in stdout
    # the printed table: both variants, both trials, and F_r of the strong trial above the weak
    assert "paper: α = 20" in stdout and "calibrated: α = " in stdout
    assert "F_r mean [min, max] N" in stdout and "wall time:" in stdout
    weak, strong = run.trials["paper"]
    assert (
        strong.mat_sum[strong.mat_stroke_mask].mean()
        > 2 * weak.mat_sum[weak.mat_stroke_mask].mean()
    )


@pytest.mark.slow
def test_report_rebuilds_from_logs(capsys, demo_dir) -> None:
    out, _ = demo_dir
    for p in (out / "figures").glob("*.png"):
        p.unlink()
    (out / "report.md").unlink()
    code, stdout, _ = run_cli(capsys, "report", str(out))
    assert code == 0 and "re-made" in stdout
    assert all((out / "figures" / f"{n}.png").is_file() for n in PAPER_FIGURES)
    assert (out / "report.md").is_file()


def test_report_errors(capsys, tmp_path) -> None:
    code, _, err = run_cli(capsys, "report", str(tmp_path / "nope"))
    assert_one_line_error(code, err, "no such run folder")
    code, _, err = run_cli(capsys, "report", str(tmp_path))
    assert_one_line_error(code, err, "not a run folder")
    (tmp_path / "logs").mkdir()
    (tmp_path / "logs" / "run.json").write_text(
        json.dumps({"format": "kdtransfer.runlog", "version": 1, "variants": {}})
    )
    code, _, err = run_cli(capsys, "report", str(tmp_path))
    assert_one_line_error(code, err, "demonstration.npz", "no such log file")


def test_fit_writes_a_loadable_model(capsys, model_path) -> None:
    model = KinodynamicTransfer.load(model_path)
    assert model.n_synergies_ == 3 and model.alpha_ == 20.0
    code, _, err = run_cli(capsys, "fit", "pilot", "-o", str(model_path), "--replicates", "1")
    assert_one_line_error(code, err, "exists")  # no overwrite without --force


def test_fit_bad_inputs(capsys, tmp_path) -> None:
    code, _, err = run_cli(capsys, "fit", str(tmp_path / "missing.npz"), "-o", "m.npz")
    assert_one_line_error(code, err, "not found")
    corrupt = tmp_path / "session.npz"
    corrupt.write_bytes(b"PK\x03\x04 definitely not a session")
    code, _, err = run_cli(capsys, "fit", str(corrupt), "-o", str(tmp_path / "m.npz"))
    assert_one_line_error(code, err)
    code, _, err = run_cli(capsys, "fit", "pilot:x", "-o", str(tmp_path / "m.npz"))
    assert_one_line_error(code, err, "pilot seed must be an integer")


def test_simulate_line_writes_logs(capsys, tmp_path) -> None:
    code, out, _ = run_cli(
        capsys,
        "simulate",
        "--force",
        "1.0",
        "--length",
        "0.05",
        "--duration",
        "1.0",
        "--no-progress",
        "--out",
        str(tmp_path),
    )
    assert code == 0 and "force_rmse" in out
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["stroke_started"] == 1.0 and metrics["mujoco_warnings"] == 0
    with np.load(tmp_path / "simulation.npz") as npz:
        assert npz["contact_force"].shape == npz["t"].shape
        assert npz["contact_force"].max() > 0.5  # it pressed


@pytest.mark.slow
def test_simulate_model_trial(capsys, model_path) -> None:
    code, out, _ = run_cli(
        capsys, "simulate", "--model", str(model_path), "--trial", "8", "--no-progress"
    )
    assert code == 0 and "trial 8" in out and "mat_force_rmse" in out


def test_simulate_errors(capsys, tmp_path, model_path) -> None:
    bad = tmp_path / "model.npz"
    bad.write_text("not a model")
    code, _, err = run_cli(capsys, "simulate", "--model", str(bad))
    assert_one_line_error(code, err, "not a kdtransfer model file")
    code, _, err = run_cli(capsys, "simulate", "--model", str(model_path), "--trial", "11")
    assert_one_line_error(code, err, "--trial must be in [1, 10]")
    code, _, err = run_cli(capsys, "simulate", "--length", "0.5")
    assert_one_line_error(code, err, "line length")


def test_bench_calls_run_all_main(capsys, tmp_path, monkeypatch) -> None:
    (tmp_path / "run_all.py").write_text(
        "import json, pathlib\n"
        "def main(argv):\n"
        f"    pathlib.Path({str(tmp_path / 'argv.json')!r}).write_text(json.dumps(argv))\n"
        "    return 3\n"
    )
    monkeypatch.setenv("KDTRANSFER_BENCHMARKS", str(tmp_path))
    code, _, _ = run_cli(capsys, "bench", "--quick", "qp")
    assert code == 3
    assert json.loads((tmp_path / "argv.json").read_text()) == ["--quick", "qp"]


def test_bench_not_found(capsys, monkeypatch) -> None:
    monkeypatch.setattr(cli, "find_benchmarks", lambda: None)
    code, _, err = run_cli(capsys, "bench")
    assert_one_line_error(code, err, "benchmarks/run_all.py not found")


def test_live_bad_model(capsys, tmp_path) -> None:
    code, _, err = run_cli(capsys, "live", "--model", str(tmp_path / "none.npz"))
    assert_one_line_error(code, err, "no such model file")


def test_console_script_subprocess(tmp_path) -> None:
    exe = shutil.which("kdtransfer", path=str(Path(sys.executable).parent))
    assert exe is not None, "console script kdtransfer is not installed next to python"
    bad = subprocess.run(
        [exe, "report", str(tmp_path / "missing")], capture_output=True, text=True, timeout=120
    )
    assert bad.returncode == 1
    assert bad.stderr.strip().startswith("kdtransfer: error:") and "Traceback" not in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1


def test_fit_from_a_session_file(capsys, tmp_path) -> None:
    import kdtransfer as kd

    session_path = tmp_path / "session.npz"
    kd.io.save_session(kd.datasets.pilot_session(1), session_path)
    code, out, _ = run_cli(
        capsys,
        "fit",
        str(session_path),
        "-o",
        str(tmp_path / "m.npz"),
        "--replicates",
        "2",
        "--calibrate-alpha",
    )
    assert code == 0 and str(session_path) in out
    model = KinodynamicTransfer.load(tmp_path / "m.npz")
    assert model.alpha_ == pytest.approx(model.alpha_calibration_.alpha) and model.alpha_ > 20
