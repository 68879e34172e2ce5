"""Session files: lossless round trips, atomic saves, and precise errors for corrupt files."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import SessionFormatError
from kdtransfer.io import folder as folder_backend
from kdtransfer.io import npz as npz_backend


@pytest.mark.parametrize("name", ["folder_session", "compact.npz"])
def test_round_trip_is_lossless(session, tmp_path, name) -> None:
    path = kd.io.save_session(session, tmp_path / name)
    loaded = kd.io.load_session(path)
    assert kd.io.sessions_equal(session, loaded)
    tr, lt = session.trials[0], loaded.trials[0]
    assert np.isnan(lt.fingertip).any() == np.isnan(tr.fingertip).any()
    assert np.array_equal(loaded.camera_to_surface, session.camera_to_surface)
    assert loaded.trials[1].truth.fingertip_outliers.dtype == np.int64
    # the comparison itself can fail
    loaded.trials[0].emg[3, 10] += 1
    assert not kd.io.sessions_equal(session, loaded)


def test_real_recording_without_truth_round_trips(session, tmp_path) -> None:
    tr = session.trials[0]
    real = kd.datasets.Demonstration(
        trials=[kd.datasets.Trial(**{**tr.__dict__, "truth": None})],
        emg_rate=session.emg_rate,
        mat_rate=session.mat_rate,
        meta={"subject": "S01", "note": "no truth"},
    )
    for name in ("real", "real.npz"):
        loaded = kd.io.load_session(kd.io.save_session(real, tmp_path / name))
        assert kd.io.sessions_equal(real, loaded) and loaded.synergies is None
        assert loaded.trials[0].truth is None


def test_hand_written_folder_with_own_rates_loads_and_aligns(tmp_path) -> None:
    """What a person with real recordings writes by hand: minimal manifest, 3 CSVs per trial."""
    root = tmp_path / "mine"
    (root / "t1").mkdir(parents=True)
    names = [f"ch{i}" for i in range(16)]
    rng = np.random.default_rng(0)
    te = np.arange(0, 2.0, 1 / 1000.0)  # a 1 kHz EMG system
    emg = rng.normal(0, 20, (te.size, 16))
    lines = ["t," + ",".join(names)] + [
        ",".join(map(str, [t, *row])) for t, row in zip(te, emg, strict=True)
    ]
    (root / "t1/emg.csv").write_text("\n".join(lines))
    tm = np.arange(0, 2.0, 1 / 25.0)
    cells = kd.io.mat_columns()
    mat_rows = [",".join([str(t)] + ["0.01"] * 160) for t in tm]
    (root / "t1/mat.csv").write_text("\n".join(["t," + ",".join(cells), *mat_rows]))
    tf = np.arange(0, 2.0, 1 / 30.0)
    ft = [f"{t},0.01,0.02,0.7,2" for t in tf]
    ft[5] = f"{tf[5]},,,,0"  # a lost frame written as empty fields
    (root / "t1/fingertip.csv").write_text("\n".join(["t,x,y,z,confidence", *ft]))
    manifest = {
        "format": "kdtransfer-session",
        "version": 1,
        "emg_rate": 1000.0,
        "mat_rate": 25.0,
        "camera_rate": 30.0,
        "channel_names": names,
        "trials": [
            {
                "label": "strong",
                "emg": "t1/emg.csv",
                "mat": "t1/mat.csv",
                "fingertip": "t1/fingertip.csv",
            }
        ],
    }
    (root / "manifest.json").write_text(json.dumps(manifest))
    s = kd.io.load_session(root)
    assert s.trials[0].emg.shape == (16, te.size)
    assert np.isnan(s.trials[0].fingertip[:, 5]).all() and s.trials[0].fingertip_confidence[5] == 0
    assert s.trials[0].force == pytest.approx(np.full(tm.size, 1.6))
    aligned = kd.io.align_session(s)
    assert aligned.M.shape[0] == 16 and np.all(np.isfinite(aligned.fingertip))


def test_save_refuses_to_overwrite_unless_asked(session, tmp_path) -> None:
    p = kd.io.save_session(session, tmp_path / "s.npz")
    with pytest.raises(FileExistsError):
        kd.io.save_session(session, p)
    kd.io.save_session(session, p, overwrite=True)
    f = kd.io.save_session(session, tmp_path / "dir")
    with pytest.raises(FileExistsError):
        kd.io.save_session(session, f)
    kd.io.save_session(session, f, overwrite=True)
    assert kd.io.sessions_equal(session, kd.io.load_session(f))


@pytest.mark.parametrize("kind", ["folder", "npz"])
def test_failed_save_leaves_nothing_and_keeps_the_old_copy(session, tmp_path, monkeypatch, kind):
    target = tmp_path / ("s.npz" if kind == "npz" else "s")
    kd.io.save_session(session, target)
    before = sorted(p.name for p in tmp_path.iterdir())
    module = npz_backend if kind == "npz" else folder_backend
    real_write = getattr(module, "format_table", None)

    def boom(*args, **kwargs):
        raise OSError("disk full")

    if kind == "npz":
        monkeypatch.setattr(np, "savez_compressed", boom)
    else:
        calls = {"n": 0}

        def fail_late(columns, data):
            calls["n"] += 1
            if calls["n"] > 4:  # some files already written
                raise OSError("disk full")
            return real_write(columns, data)

        monkeypatch.setattr(folder_backend, "format_table", fail_late)
    with pytest.raises(OSError, match="disk full"):
        kd.io.save_session(session, target, overwrite=True)
    with pytest.raises(OSError, match="disk full"):
        kd.io.save_session(session, tmp_path / ("new.npz" if kind == "npz" else "new"))
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no temp, no partial
    monkeypatch.undo()
    assert kd.io.sessions_equal(session, kd.io.load_session(target))


def _edit_csv(path: Path, row: int, column: str, value: str) -> None:
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    fields = lines[row].split(",")
    fields[header.index(column)] = value
    lines[row] = ",".join(fields)
    path.write_text("\n".join(lines) + "\n")


def _drop_column(path: Path, column: str) -> None:
    lines = [ln.split(",") for ln in path.read_text().splitlines()]
    j = lines[0].index(column)
    path.write_text("\n".join(",".join(f[:j] + f[j + 1 :]) for f in lines) + "\n")


def test_missing_channel_is_named(copy) -> None:
    _drop_column(copy / "trial_02/emg.csv", "emg7")
    with pytest.raises(SessionFormatError, match=r"trial_02/emg.csv: missing column\(s\) 'emg7'"):
        kd.io.load_session(copy)


def test_non_monotonic_time_names_file_column_and_row(copy) -> None:
    path = copy / "trial_01/mat.csv"
    t3 = path.read_text().splitlines()[3].split(",")[0]
    _edit_csv(path, 4, "t", t3)  # data row 4 repeats row 3's time
    with pytest.raises(SessionFormatError) as err:
        kd.io.load_session(copy)
    assert "trial_01/mat.csv, column 't', row 4 (line 5)" in str(err.value)
    assert "strictly increasing" in str(err.value)


def test_nan_in_emg_names_file_column_and_row(copy) -> None:
    _edit_csv(copy / "trial_03/emg.csv", 12, "emg4", "nan")
    with pytest.raises(SessionFormatError, match=r"trial_03/emg.csv, column 'emg4', row 12 .*nan"):
        kd.io.load_session(copy)


def test_wrong_cell_count_is_reported(copy) -> None:
    _drop_column(copy / "trial_01/mat.csv", "r15c09")
    _drop_column(copy / "trial_01/mat.csv", "r15c08")
    with pytest.raises(SessionFormatError, match=r"mat.csv: wrong cell count: 158 .* expected 160"):
        kd.io.load_session(copy)


def test_text_and_field_count_errors(copy) -> None:
    _edit_csv(copy / "trial_01/fingertip.csv", 7, "y", "abc")
    with pytest.raises(
        SessionFormatError, match=r"fingertip.csv, column 'y', row 7.*'abc' is not a number"
    ):
        kd.io.load_session(copy)
    path = copy / "trial_01/fingertip.csv"
    lines = path.read_text().splitlines()
    lines[7] = lines[8] + ",1"
    path.write_text("\n".join(lines))
    with pytest.raises(
        SessionFormatError, match=r"fingertip.csv, row 7 \(line 8\): 6 fields, the header has 5"
    ):
        kd.io.load_session(copy)


def test_fingertip_partial_nan_and_bad_confidence(copy) -> None:
    path = copy / "trial_02/fingertip.csv"
    _edit_csv(path, 3, "z", "nan")
    with pytest.raises(SessionFormatError, match=r"column 'z', row 3.*only part of x, y, z"):
        kd.io.load_session(copy)
    _edit_csv(path, 3, "z", "0.7")
    _edit_csv(path, 9, "confidence", "3")
    with pytest.raises(SessionFormatError, match=r"column 'confidence', row 9.*not one of"):
        kd.io.load_session(copy)


def test_manifest_problems(copy, tmp_path) -> None:
    (copy / "trial_02/mat.csv").unlink()
    with pytest.raises(SessionFormatError, match=r"trial_02/mat.csv: file not found"):
        kd.io.load_session(copy)
    man = copy / "manifest.json"
    obj = json.loads(man.read_text())
    obj["emg_rate"] = -5
    man.write_text(json.dumps(obj))
    with pytest.raises(SessionFormatError, match="'emg_rate' must be a positive rate"):
        kd.io.load_session(copy)
    man.write_text("{ not json")
    with pytest.raises(SessionFormatError, match=r"manifest.json: not valid JSON"):
        kd.io.load_session(copy)
    man.unlink()
    with pytest.raises(SessionFormatError, match=r"no manifest.json"):
        kd.io.load_session(copy)
    with pytest.raises(SessionFormatError, match="no such session"):
        kd.io.load_session(tmp_path / "nothing_here")


def test_npz_corruption_is_named(session, tmp_path) -> None:
    path = kd.io.save_session(session, tmp_path / "s.npz")
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}

    def write(**changes):
        bad = {**data, **changes}
        bad = {k: v for k, v in bad.items() if v is not None}
        out = tmp_path / "bad.npz"
        np.savez(out, **bad)
        return out

    emg = data["trial_02_emg"].astype(float)
    emg[4, 33] = np.nan
    with pytest.raises(SessionFormatError, match=r"bad.npz:trial_02_emg, column 'emg5', row 34"):
        kd.io.load_session(write(trial_02_emg=emg))
    with pytest.raises(SessionFormatError, match="wrong cell count"):
        kd.io.load_session(write(trial_01_mat=data["trial_01_mat"][:, :, :9]))
    with pytest.raises(SessionFormatError, match=r"trial_03_fingertip_t.*entry missing"):
        kd.io.load_session(write(trial_03_fingertip_t=None))
    t = data["trial_01_emg_t"].copy()
    t[20] = t[10]
    with pytest.raises(SessionFormatError, match=r"trial_01_emg, column 't', row 21"):
        kd.io.load_session(write(trial_01_emg_t=t))
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(SessionFormatError, match=r"junk.npz: not a readable"):
        kd.io.load_session(tmp_path / "junk.npz")
