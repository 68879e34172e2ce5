"""kd.io.load_xdf: a session written to .xdf by the tests' own writer (XDF 1.0) reads back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from xdf_writer import XdfStream, write_xdf

import kdtransfer as kd
from kdtransfer.io.xdf import XdfFormatError

pytest.importorskip("pyxdf")

EMG_CLOCK_OFFSET = 0.125  # s: the EMG stream's clock runs behind the recorder's
GAP_S = 20.0  # > pyxdf's dejitter break threshold, max(1 s, 500 samples), at 30 Hz


def trial_starts(session) -> list[float]:
    t, out = 100.0, []
    for tr in session.trials:
        out.append(t)
        t += float(max(tr.emg_t[-1], tr.mat_t[-1], tr.fingertip_t[-1])) + GAP_S
    return out


def session_streams(session, *, emg_format="int8", mat_channels=160) -> list[XdfStream]:
    starts = trial_starts(session)
    cat = lambda xs: np.concatenate(xs)  # noqa: E731
    emg_t = cat([t0 + tr.emg_t for t0, tr in zip(starts, session.trials, strict=True)])
    emg = cat([tr.emg.T for tr in session.trials])
    cam_t = cat([t0 + tr.fingertip_t for t0, tr in zip(starts, session.trials, strict=True)])
    cam = cat([np.column_stack([tr.fingertip.T, tr.fingertip_confidence]) for tr in session.trials])
    mat_t = cat([t0 + tr.mat_t for t0, tr in zip(starts, session.trials, strict=True)])
    mat = cat([tr.mat.reshape(tr.mat.shape[0], -1) for tr in session.trials])[:, :mat_channels]
    marks, mark_t = [], []
    for t0, tr in zip(starts, session.trials, strict=True):
        end = t0 + float(max(tr.emg_t[-1], tr.mat_t[-1], tr.fingertip_t[-1])) + 1e-3
        marks += [[f"trial_start:{tr.label}"], ["trial_end"]]
        mark_t += [t0, end]
    return [
        XdfStream(
            "Myo pair",
            "EMG",
            emg_format,
            session.emg_rate,
            emg_t - EMG_CLOCK_OFFSET,
            emg,
            labels=list(session.channel_names),
            units=["counts"] * emg.shape[1],
            clock_offset=EMG_CLOCK_OFFSET,
        ),
        XdfStream(
            "Azure Kinect",
            "Fingertip",
            "double64",
            session.camera_rate,
            cam_t,
            cam,
            labels=["x", "y", "z", "confidence"],
            units=["m", "m", "m", ""],
        ),
        XdfStream("MS9717", "Mat", "double64", session.mat_rate, mat_t, mat),
        XdfStream("trials", "Markers", "string", 0.0, np.asarray(mark_t), marks),
    ]


@pytest.fixture(scope="module")
def session() -> kd.datasets.Demonstration:
    return kd.datasets.pilot_session(0)


@pytest.fixture(scope="module")
def xdf_file(session, tmp_path_factory) -> Path:
    return write_xdf(tmp_path_factory.mktemp("xdf") / "recording.xdf", session_streams(session))


def _same_data(a, b, stamp_tol: dict[str, float]) -> None:
    assert b.n_trials == a.n_trials and b.labels == a.labels
    assert (b.emg_rate, b.mat_rate, b.camera_rate) == (a.emg_rate, a.mat_rate, a.camera_rate)
    assert b.channel_names == a.channel_names
    for ta, tb in zip(a.trials, b.trials, strict=True):
        np.testing.assert_array_equal(tb.emg, ta.emg)
        np.testing.assert_array_equal(tb.mat, ta.mat)
        np.testing.assert_array_equal(tb.fingertip, ta.fingertip)  # NaN frames kept
        np.testing.assert_array_equal(tb.fingertip_confidence, ta.fingertip_confidence)
        np.testing.assert_allclose(tb.emg_t, ta.emg_t, atol=stamp_tol["emg"], rtol=0)
        np.testing.assert_allclose(tb.mat_t, ta.mat_t, atol=stamp_tol["mat"], rtol=0)
        np.testing.assert_allclose(
            tb.fingertip_t, ta.fingertip_t, atol=stamp_tol["fingertip"], rtol=0
        )


def test_round_trip_is_exact_without_dejittering(session, xdf_file) -> None:
    back = kd.io.load_xdf(xdf_file, dejitter=False)
    _same_data(session, back, {"emg": 1e-9, "mat": 1e-9, "fingertip": 1e-9})
    assert back.meta["emg_units"] == "counts" and back.meta["format"] == "xdf"
    assert back.meta["streams"]["emg"] == "Myo pair"


def test_round_trip_with_dejittering_moves_stamps_by_their_jitter_only(session, xdf_file) -> None:
    """pyxdf's dejitter fits a line to each stream's stamps: the EMG clock is regular
    (unchanged), the mat's and the camera's jitter (the generator's: at most 0.2 of a frame)
    is smoothed out, so their stamps move by at most that and become regular."""
    back = kd.io.load_xdf(xdf_file)
    tol = {"emg": 1e-6, "mat": 0.2 / session.mat_rate + 1e-3}
    tol["fingertip"] = 0.2 / session.camera_rate + 1e-3
    _same_data(session, back, tol)
    steps = np.diff(back.trials[3].mat_t)
    assert np.ptp(steps) < 1e-6 < np.ptp(np.diff(session.trials[3].mat_t))
    # and the pipeline gives the same synergies from the file as from memory
    a = kd.KinodynamicTransfer(n_synergies=3, n_replicates=2).fit(session)
    b = kd.KinodynamicTransfer(n_synergies=3, n_replicates=2).fit(back)
    cos = np.diag(a.components_.T @ b.components_)
    assert cos.min() > 0.999


def test_missing_and_mismatched_streams_give_clear_errors(session, tmp_path) -> None:
    streams = session_streams(session)
    no_mat = write_xdf(tmp_path / "no_mat.xdf", [s for s in streams if s.type != "Mat"])
    with pytest.raises(XdfFormatError, match=r"no stream of type or name 'Mat' for 'mat'.*Myo"):
        kd.io.load_xdf(no_mat)
    small = write_xdf(tmp_path / "small.xdf", session_streams(session, mat_channels=100))
    with pytest.raises(XdfFormatError, match=r"'mat' stream 'MS9717' has 100 channels.*160"):
        kd.io.load_xdf(small)
    two = write_xdf(tmp_path / "two.xdf", [*streams, streams[0]])
    with pytest.raises(XdfFormatError, match=r"2 streams match 'EMG' for 'emg'"):
        kd.io.load_xdf(two)
    # selecting by name works
    xdf = write_xdf(tmp_path / "ok.xdf", streams)
    assert kd.io.load_xdf(xdf, streams={"emg": "Myo pair"}).n_trials == 10
    with pytest.raises(XdfFormatError, match="unknown roles"):
        kd.io.load_xdf(xdf, streams={"force": "Mat"})
    open_trial = [
        *streams[:3],
        XdfStream("trials", "Markers", "string", 0.0, np.array([100.0]), [["trial_start:weak"]]),
    ]
    with pytest.raises(XdfFormatError, match="left open"):
        kd.io.load_xdf(write_xdf(tmp_path / "open.xdf", open_trial))
    with pytest.raises(XdfFormatError, match="no such XDF file"):
        kd.io.load_xdf(tmp_path / "missing.xdf")
    (tmp_path / "junk.xdf").write_bytes(b"not an xdf file at all")
    with pytest.raises(XdfFormatError, match="not a readable XDF file"):
        kd.io.load_xdf(tmp_path / "junk.xdf")


def test_without_markers_the_recording_is_one_trial(session, tmp_path) -> None:
    one = kd.datasets.pilot_session(0, n_weak=1, n_strong=0)
    path = write_xdf(tmp_path / "one.xdf", session_streams(one)[:3])
    back = kd.io.load_xdf(path, dejitter=False)
    assert back.labels == ["recording"]
    tr = one.trials[0]  # the span every stream covers, counted from its start
    t0 = max(tr.emg_t[0], tr.mat_t[0], tr.fingertip_t[0])
    t1 = min(tr.emg_t[-1], tr.mat_t[-1], tr.fingertip_t[-1])
    keep = (tr.emg_t >= t0 - 1e-9) & (tr.emg_t <= t1 + 1e-9)
    np.testing.assert_array_equal(back.trials[0].emg, tr.emg[:, keep])
    np.testing.assert_allclose(back.trials[0].emg_t, tr.emg_t[keep] - t0, atol=1e-9)


def test_cli_reads_xdf_sessions(xdf_file) -> None:
    from kdtransfer.cli import load_any_session

    s, desc = load_any_session(str(xdf_file))
    assert s.n_trials == 10 and desc.endswith("recording.xdf")
