"""kd.sim.simulate(video=...): frames read back (count, size), the run unchanged, clear errors."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import ParameterError
from kdtransfer.report.document import to_html, to_markdown
from kdtransfer.sim.video import CELL_THICKNESS_M, VideoRecorder, VideoSpec

imageio = pytest.importorskip("imageio.v2")
SCN = kd.sim.Scenario.line_drawing(
    force=2.0, length=0.04, duration=0.4, start_height=0.003, settle_time=0.1
)


@pytest.mark.parametrize(
    ("suffix", "size", "fps"), [(".mp4", (96, 64), 20.0), (".gif", (48, 32), 10.0)]
)
def test_a_video_has_one_frame_per_period_of_the_run_and_the_run_is_unchanged(
    tmp_path, suffix, size, fps
):
    spec = VideoSpec(
        tmp_path / f"trial{suffix}",
        width=size[0],
        height=size[1],
        fps=fps,
        poster=tmp_path / "first.png",
    )
    plain = kd.sim.simulate(SCN, seed=1)
    filmed = kd.sim.simulate(SCN, seed=1, video=spec)
    assert np.array_equal(plain.tau, filmed.tau) and np.array_equal(plain.tip_pos, filmed.tip_pos)
    expected = math.ceil(filmed.n_ticks / round(1000.0 / fps))
    reader = imageio.get_reader(spec.path)
    frames = [np.asarray(f) for f in reader]
    assert len(frames) == expected
    assert all(f.shape[:2] == (size[1], size[0]) for f in frames)
    assert frames[-1].std() > 5  # a picture, not a blank buffer
    poster = imageio.imread(spec.poster)
    assert poster.shape[:2] == (size[1], size[0])


def test_the_ink_trail_follows_the_stroke_and_the_mat_cells_are_loaded(tmp_path, monkeypatch):
    seen = []
    close = VideoRecorder.close

    def keep(self):
        seen.append(self)
        close(self)

    monkeypatch.setattr(VideoRecorder, "close", keep)
    spec = VideoSpec(tmp_path / "t.mp4", width=64, height=48, fps=10, overlay=False)
    res = kd.sim.simulate(SCN, seed=0, video=spec)
    (rec,) = seen
    ink = np.array(rec._ink)
    xy = (ink - res.true_surface.origin) @ res.true_surface.rotation
    assert 60 <= len(ink) <= 100  # 40 mm of stroke, a point every 0.5 mm
    assert xy[:, 0].min() == pytest.approx(-0.02, abs=2e-3)
    assert xy[:, 0].max() == pytest.approx(0.02, abs=2e-3)
    np.testing.assert_allclose(xy[:, 2], 2 * CELL_THICKNESS_M, atol=1e-9)  # just above the mat
    assert rec._peak > 0.5  # 2 N shared by ≤ 4 cells: the colour scale followed the load
    assert rec.frames == math.ceil(res.n_ticks / 100)


def test_video_arguments_are_checked():
    with pytest.raises(ParameterError, match=r"\.mp4"):
        kd.sim.simulate(SCN, video="trial.avi")
    with pytest.raises(ParameterError, match="width"):
        VideoSpec(Path("a.mp4"), width=321)


def test_without_a_gl_backend_the_error_says_how_to_get_one(tmp_path):
    code = (
        "import kdtransfer as kd\n"
        "scn = kd.sim.Scenario.line_drawing(duration=0.2, start_height=0.003)\n"
        f"kd.sim.simulate(scn, video={str(tmp_path / 'x.mp4')!r})\n"
    )
    env = {**os.environ, "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "osmesa"}  # EGL impossible
    env["PYTHONPATH"] = str(Path(kd.__file__).resolve().parents[1])
    res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert res.returncode != 0
    assert "RenderError" in res.stderr and "MUJOCO_GL='egl'" in res.stderr
    assert "apt-get install" in res.stderr


def test_report_embeds_videos_with_their_first_frame():
    blocks = [("video", ("videos/t.mp4", "videos/t.png", "trial 1 (paper)"))]
    md = to_markdown(blocks)
    assert "[![trial 1 (paper)](videos/t.png)](videos/t.mp4)" in md
    page = to_html(blocks)
    assert '<video controls muted loop src="videos/t.mp4" poster="videos/t.png">' in page


@pytest.mark.soak
def test_demo_video_writes_a_playable_video_per_trial(tmp_path):
    """Opt-in (``pytest -m soak``): `kdtransfer demo --quick --video`, every video read back."""
    from kdtransfer.cli import main
    from kdtransfer.report import RunLog

    out = tmp_path / "demo"
    assert main(["demo", "--quick", "--video", "--no-progress", "--out", str(out)]) == 0
    run = RunLog.load(out)
    for trial in run.trials["paper"]:
        path = out / "videos" / f"trial_{trial.index + 1:02d}_paper.mp4"
        reader = imageio.get_reader(path)
        assert reader.get_meta_data()["size"] == (320, 240)
        assert reader.count_frames() == math.ceil(trial.t.size / 40)
    report = (out / "report.md").read_text()
    assert report.count("_paper.mp4)") == len(run.trials["paper"])  # linked, with its poster
    assert report.count("_paper.png)") == len(run.trials["paper"])


def test_a_png_is_a_still_of_the_video_s_first_frame_and_the_run_is_unchanged(tmp_path):
    from matplotlib.image import imread

    size = {"width": 96, "height": 64}
    video = VideoSpec(tmp_path / "v.mp4", poster=tmp_path / "poster.png", **size)
    filmed = kd.sim.simulate(SCN, seed=2, video=video)
    seen = []
    close = VideoRecorder.close

    def keep(self):
        seen.append(self)
        close(self)

    still = VideoSpec(tmp_path / "still.png", **size)
    assert still.still and not video.still
    try:
        VideoRecorder.close = keep
        shot = kd.sim.simulate(SCN, seed=2, video=still)
    finally:
        VideoRecorder.close = close
    assert np.array_equal(shot.tau, filmed.tau)
    assert seen[0].frames == 1  # the first frame only
    np.testing.assert_array_equal(imread(still.path), imread(video.poster))
