"""The demo's report shows each trial's first frame where there is no video, and says why where
no OpenGL backend exists instead of failing."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import report_synth as synth
from matplotlib.image import imread

import kdtransfer as kd
from kdtransfer.report.document import build_blocks, to_html, to_markdown
from kdtransfer.report.experiment import ExperimentConfig, _video_specs, simulate_reference

REF = kd.sim.Scenario.line_drawing(
    force=2.0, length=0.04, duration=0.5, start_height=0.003, settle_time=0.1
).resolved_reference()


def test_without_video_each_trial_gets_a_still_of_its_first_frame(tmp_path) -> None:
    cfg = ExperimentConfig(frames_dir=str(tmp_path / "frames"))
    specs = _video_specs(cfg, [("paper", 2), ("calibrated", 2)])
    assert {s.path.name for s in specs.values()} == {
        "trial_03_paper.png",
        "trial_03_calibrated.png",
    }
    assert all(s.still for s in specs.values())
    sim = simulate_reference(REF, "still", 0, None, video=specs["paper", 2])
    assert sim["frame_error"] is None
    frame = imread(specs["paper", 2].path)
    assert frame.shape[:2] == (240, 320) and frame[..., :3].std() > 0.02  # a picture
    # with --video the frames are the videos' posters, not stills
    vids = _video_specs(ExperimentConfig(video_dir=str(tmp_path / "v")), [("paper", 2)])
    assert vids["paper", 2].path.suffix == ".mp4" and vids["paper", 2].poster.suffix == ".png"


def test_without_a_gl_backend_the_trial_runs_and_the_error_is_returned(tmp_path) -> None:
    still = tmp_path / "s.png"
    code = (
        "import kdtransfer as kd\n"
        "from kdtransfer.report.experiment import simulate_reference\n"
        "ref = kd.sim.Scenario.line_drawing(force=2.0, length=0.04, duration=0.5,"
        " start_height=0.003, settle_time=0.1).resolved_reference()\n"
        f"sim = simulate_reference(ref, 'no gl', 0, None, video={str(still)!r})\n"
        "print(sim['metrics']['draw_time'] > 0.25)\n"
        "print(sim['frame_error'])\n"
    )
    env = {**os.environ, "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "osmesa"}  # EGL impossible
    env["PYTHONPATH"] = str(Path(kd.__file__).resolve().parents[1])
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    drawn, message = res.stdout.strip().splitlines()[-2:]
    assert drawn == "True"
    assert "MUJOCO_GL='egl'" in message and "apt-get install" in message
    assert not still.exists()


def test_the_report_embeds_the_frames_or_says_why_there_are_none() -> None:
    run = synth.run()
    run.meta["frames"] = {"paper/1": "frames/trial_01_paper.png"}
    blocks = build_blocks(run, {})
    md, page = to_markdown(blocks), to_html(blocks)
    assert "](frames/trial_01_paper.png)" in md
    assert '<img src="frames/trial_01_paper.png"' in page
    del run.meta["frames"]
    assert "first frame" not in to_markdown(build_blocks(run, {}))
    run.meta["frames_unavailable"] = "no OpenGL context (...); install an OpenGL backend"
    md = to_markdown(build_blocks(run, {}))
    assert "No frames were rendered: no OpenGL context (...); install an OpenGL backend" in md
    assert np.isfinite(run.meta["alpha"]["paper"])
