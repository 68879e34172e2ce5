"""Folder sessions: the per-file SHA-256 and row count in manifest.json, and their checks."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import SessionFormatError


def _manifest(root: Path) -> dict:
    return json.loads((root / "manifest.json").read_text())


def _write_manifest(root: Path, man: dict) -> None:
    (root / "manifest.json").write_text(json.dumps(man))


def _change_one_digit(path: Path, row: int) -> None:
    """Change the last digit of the second field of data row ``row``: still a valid number."""
    lines = path.read_text().splitlines(keepends=True)
    fields = lines[row].rstrip("\n").split(",")
    last = fields[1][-1]
    fields[1] = fields[1][:-1] + ("1" if last != "1" else "2")
    lines[row] = ",".join(fields) + "\n"
    path.write_text("".join(lines))


def test_save_records_sha256_and_rows_of_every_stream_file(saved, session) -> None:
    man = _manifest(saved)
    assert len(man["trials"]) == session.n_trials
    for entry in man["trials"]:
        files = {s: entry[s] for s in ("emg", "mat", "fingertip")}
        files["truth"] = entry["truth"]["file"]
        assert set(entry["integrity"]) == set(files)
        for stream, name in files.items():
            raw = (saved / name).read_bytes()
            assert entry["integrity"][stream] == {
                "sha256": hashlib.sha256(raw).hexdigest(),
                "rows": raw.count(b"\n") - 1,  # every line ends in \n; minus the header
            }
    assert man["trials"][0]["integrity"]["emg"]["rows"] == session.trials[0].emg_t.size


def test_a_digit_changed_in_place_names_the_file(copy, session) -> None:
    _change_one_digit(copy / "trial_02/mat.csv", row=40)
    with pytest.raises(SessionFormatError) as err:
        kd.io.load_session(copy)
    msg = str(err.value)
    assert msg.startswith("trial_02/mat.csv: SHA-256 does not match the manifest")
    assert "the file changed after it was saved" in msg and "'integrity'" in msg
    # the premise: without its entry the edited file is valid and loads as different data
    man = _manifest(copy)
    del man["trials"][1]["integrity"]["mat"]["sha256"]
    _write_manifest(copy, man)
    loaded = kd.io.load_session(copy)
    assert not kd.io.sessions_equal(loaded, session)
    assert np.array_equal(loaded.trials[0].mat, session.trials[0].mat)


def test_a_file_cut_at_a_line_boundary_is_a_row_count_error(copy) -> None:
    path = copy / "trial_01/fingertip.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:31]))  # header + 30 rows, a valid shorter table
    with pytest.raises(
        SessionFormatError,
        match=rf"^trial_01/fingertip.csv: has 30 rows, the manifest says {len(lines) - 1} ",
    ):
        kd.io.load_session(copy)
    # an appended row (a later time stamp) is caught too
    path.write_text("".join(lines) + lines[-1].replace(lines[-1].split(",")[0], "1e3", 1))
    with pytest.raises(SessionFormatError, match=rf"has {len(lines)} rows, the manifest says"):
        kd.io.load_session(copy)


def test_files_swapped_between_trials_are_caught(copy) -> None:
    a, b = copy / "trial_01/emg.csv", copy / "trial_02/emg.csv"
    a_bytes = a.read_bytes()
    a.write_bytes(b.read_bytes())
    b.write_bytes(a_bytes)
    with pytest.raises(SessionFormatError, match=r"^trial_01/emg.csv: (has \d+ rows|SHA-256)"):
        kd.io.load_session(copy)


def test_a_content_error_still_names_its_row_before_the_checksum(copy) -> None:
    path = copy / "trial_01/emg.csv"
    lines = path.read_text().splitlines(keepends=True)
    fields = lines[5].split(",")
    fields[3] = "nan"
    lines[5] = ",".join(fields)
    path.write_text("".join(lines))
    with pytest.raises(SessionFormatError, match=r"trial_01/emg.csv, column 'emg3', row 5 "):
        kd.io.load_session(copy)


def test_a_folder_without_the_fields_loads(copy, session) -> None:
    man = _manifest(copy)
    for entry in man["trials"]:
        del entry["integrity"]
    man["trials"][1]["integrity"] = None  # null is the same as absent
    _write_manifest(copy, man)
    assert kd.io.sessions_equal(kd.io.load_session(copy), session)


def test_a_hand_edited_file_loads_once_its_entry_is_removed(copy, session) -> None:
    _change_one_digit(copy / "trial_01/emg.csv", row=7)
    man = _manifest(copy)
    rows_only = {"rows": man["trials"][0]["integrity"]["emg"]["rows"]}
    man["trials"][0]["integrity"]["emg"] = rows_only  # keep the row count, drop the SHA-256
    _write_manifest(copy, man)
    loaded = kd.io.load_session(copy)
    diff = np.argwhere(loaded.trials[0].emg != session.trials[0].emg)
    assert diff.tolist() == [[0, 6]]  # only the edited value (channel emg1, data row 7)
    del man["trials"][0]["integrity"]["emg"]  # or no entry at all
    _write_manifest(copy, man)
    assert kd.io.sessions_equal(kd.io.load_session(copy), loaded)


def test_save_load_save_is_byte_identical(saved, session, tmp_path) -> None:
    loaded = kd.io.load_session(saved)
    assert kd.io.sessions_equal(loaded, session)
    for a, b in zip(loaded.trials, session.trials, strict=True):
        assert a.emg.tobytes() == b.emg.astype(float).tobytes()
        assert a.mat.tobytes() == b.mat.tobytes() and a.mat_t.tobytes() == b.mat_t.tobytes()
    again = kd.io.save_session(loaded, tmp_path / "again")
    names = sorted(p.relative_to(saved) for p in saved.rglob("*") if p.is_file())
    assert names == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    for name in names:
        assert (saved / name).read_bytes() == (again / name).read_bytes(), name


def test_each_file_is_opened_once(saved, session, monkeypatch) -> None:
    """The SHA-256 is of the bytes parsed: one open per file (pathlib reads go via Path.open)."""
    opened: list[str] = []
    real = Path.open

    def counting(self: Path, *args, **kwargs):
        opened.append(self.relative_to(saved).as_posix())
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Path, "open", counting)
    kd.io.load_session(saved)
    streams = ("emg", "mat", "fingertip", "truth")
    trials = range(1, len(session.trials) + 1)
    expected = [f"trial_0{j}/{s}.csv" for j in trials for s in streams] + ["manifest.json"]
    assert sorted(opened) == sorted(expected)


@pytest.mark.parametrize(
    ("integrity", "message"),
    [
        ([1, 2], r" must be an object \{stream: "),
        ({"emgg": {"rows": 3}}, r" has 'emgg'; this trial's streams are \['emg', 'mat'"),
        ({"emg": {"sha256": "abc"}}, r"\['emg'\]\['sha256'\] must be 64 hex digits, got 'abc'"),
        ({"emg": {"rows": True}}, r"\['emg'\]\['rows'\] must be a positive integer, got True"),
        ({"emg": {"rows": 0}}, r"\['emg'\]\['rows'\] must be a positive integer, got 0"),
        ({"emg": {"size": 3}}, r"\['emg'\] must be an object with 'sha256' and/or 'rows'"),
    ],
)
def test_malformed_integrity_entries_are_named(copy, integrity, message) -> None:
    man = _manifest(copy)
    man["trials"][0]["integrity"] = integrity
    _write_manifest(copy, man)
    with pytest.raises(
        SessionFormatError, match=r"^manifest.json: trials\[0\].integrity" + message
    ):
        kd.io.load_session(copy)


def test_a_truth_entry_needs_a_truth_file(copy) -> None:
    man = _manifest(copy)
    man["trials"][0]["truth"] = None
    _write_manifest(copy, man)
    with pytest.raises(SessionFormatError, match=r"has 'truth'; this trial's streams are"):
        kd.io.load_session(copy)
    del man["trials"][0]["integrity"]["truth"]
    _write_manifest(copy, man)
    assert kd.io.load_session(copy).trials[0].truth is None
