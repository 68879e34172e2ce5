"""Issue 10.4: session files and demonstrations that are corrupt, truncated, mismatched or
degenerate give a clear KdTransferError (or a flagged result) — never a silently wrong session,
never another exception type, never a partial file left by a failed save.

Corruption is injected with seeded generators: single-bit flips and scrambled blocks anywhere in
a saved .npz, truncation at random lengths, byte flips in the CSVs of a folder session.
Behaviour that falls short is pinned by a strict xfail with the reason (reported to the lead);
findings fixed since are kept as regressions, their docstrings say so (none is open now).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import KdTransferError, NonFiniteError, SessionFormatError

FLIPS = 120
TRUNCATIONS = 40


@pytest.fixture(scope="module")
def pilot():
    return kd.datasets.pilot_session(seed=0)


@pytest.fixture(scope="module")
def small(pilot):
    """Two trials (one weak, one strong): small files, fast to load many times."""
    return dataclasses.replace(pilot, trials=[pilot.trials[0], pilot.trials[9]])


def outcome(load, original) -> str:
    """'error' (KdTransferError), 'equal' (nothing changed), 'different' or 'crash: <type>'."""
    try:
        got = load()
    except KdTransferError:
        return "error"
    except Exception as exc:
        return f"crash: {type(exc).__name__}: {exc}"
    return "equal" if kd.io.sessions_equal(got, original) else "different"


def _tally(outcomes: list[str]) -> dict[str, int]:
    out: dict[str, int] = {}
    for o in outcomes:
        out[o] = out.get(o, 0) + 1
    return out


# ---------------------------------------------------------------------- .npz files
def _npz_corruption_outcomes(small, tmp_path) -> dict[str, int]:
    path = kd.io.save_session(small, tmp_path / "s.npz")
    raw = path.read_bytes()
    rng = np.random.default_rng(0)
    bad = tmp_path / "bad.npz"
    results = []
    for i in range(FLIPS):
        b = bytearray(raw)
        pos = int(rng.integers(0, len(b)))
        if i % 4 == 3:  # a scrambled block of 64 bytes
            n = len(b[pos : pos + 64])
            b[pos : pos + 64] = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        else:
            b[pos] ^= 1 << int(rng.integers(0, 8))
        bad.write_bytes(bytes(b))
        results.append(outcome(lambda: kd.io.load_session(bad), small))
    return _tally(results)


@pytest.fixture(scope="module")
def npz_outcomes(small, tmp_path_factory):
    return _npz_corruption_outcomes(small, tmp_path_factory.mktemp("npz"))


def test_npz_corruption_never_loads_as_different_data(npz_outcomes, reliability_numbers):
    reliability_numbers["files.npz_corruptions"] = npz_outcomes
    assert "different" not in npz_outcomes, npz_outcomes  # the zip CRC catches data changes
    assert npz_outcomes.get("error", 0) >= 0.9 * FLIPS


def test_npz_corruption_is_always_a_session_format_error(npz_outcomes):
    assert set(npz_outcomes) <= {"error", "equal"}, npz_outcomes


def test_truncated_npz_is_an_error(small, tmp_path):
    raw = kd.io.save_session(small, tmp_path / "s.npz").read_bytes()
    bad = tmp_path / "cut.npz"
    for n in np.random.default_rng(1).integers(0, len(raw), TRUNCATIONS):
        bad.write_bytes(raw[: int(n)])
        with pytest.raises(SessionFormatError, match=r"cut\.npz"):
            kd.io.load_session(bad)


# ---------------------------------------------------------------------- folder sessions
def _flip_csv_bytes(root: Path, rng: np.random.Generator) -> None:
    csvs = sorted(root.glob("trial_*/*.csv"))
    f = csvs[int(rng.integers(0, len(csvs)))]
    b = bytearray(f.read_bytes())
    pos = int(rng.integers(0, len(b)))
    b[pos] = int(rng.choice(list(b"0123456789.,-eE\nx \x00\xff")))
    f.write_bytes(bytes(b))


def _folder_flip_outcomes(small, tmp_path, n: int) -> dict[str, int]:
    src = kd.io.save_session(small, tmp_path / "src")
    rng = np.random.default_rng(2)
    results = []
    for i in range(n):
        work = tmp_path / f"w{i}"
        shutil.copytree(src, work)
        _flip_csv_bytes(work, rng)
        results.append(outcome(lambda w=work: kd.io.load_session(w), small))
        shutil.rmtree(work)
    return _tally(results)


@pytest.fixture(scope="module")
def folder_outcomes(small, tmp_path_factory):
    return _folder_flip_outcomes(small, tmp_path_factory.mktemp("folder"), 40)


def test_folder_byte_flips_give_an_error_or_load_never_crash(folder_outcomes, reliability_numbers):
    tally = folder_outcomes
    reliability_numbers["files.folder_byte_flips"] = tally
    assert not [k for k in tally if k.startswith("crash")], tally
    assert tally.get("error", 0) > 0


def test_folder_corruption_never_loads_as_different_data(small, folder_outcomes, tmp_path):
    """Found by this suite (a strict xfail until the manifest recorded each file's SHA-256 and
    row count): a digit changed in place or a file cut at a line boundary loaded silently as
    different, shorter data."""
    tally = folder_outcomes
    src = kd.io.save_session(small, tmp_path / "src")
    emg = src / "trial_01" / "emg.csv"
    lines = emg.read_text().splitlines(keepends=True)
    emg.write_text("".join(lines[: len(lines) // 2]))  # cut at a line boundary
    tally_cut = outcome(lambda: kd.io.load_session(src), small)
    assert "different" not in tally and tally_cut == "error", (tally, tally_cut)
    kept = len(lines) // 2 - 1  # data rows left after the header
    with pytest.raises(
        SessionFormatError,
        match=rf"trial_01/emg.csv: has {kept} rows, the manifest says {len(lines) - 1}",
    ):
        kd.io.load_session(src)


def test_truncated_csv_mid_row_names_the_file_and_row(small, tmp_path):
    src = kd.io.save_session(small, tmp_path / "s")
    mat = src / "trial_02" / "mat.csv"
    text = mat.read_text()
    cut = text.rfind("\n", 0, len(text) // 2) + 40  # 40 characters into a row
    mat.write_text(text[:cut])
    with pytest.raises(SessionFormatError, match=r"trial_02/mat.csv.*row \d+"):
        kd.io.load_session(src)


def test_mismatched_files_from_another_session_are_errors(pilot, small, tmp_path):
    a = kd.io.save_session(small, tmp_path / "a")
    eight = copy.deepcopy(small)
    eight.channel_names = eight.channel_names[:8]
    for tr in eight.trials:
        tr.emg = tr.emg[:8]
    b = kd.io.save_session(eight, tmp_path / "b")
    shutil.copy(b / "trial_01" / "emg.csv", a / "trial_01" / "emg.csv")  # 8-channel file
    with pytest.raises(SessionFormatError, match=r"trial_01/emg.csv: missing column"):
        kd.io.load_session(a)
    # a manifest listing more trials than there are files
    c = kd.io.save_session(small, tmp_path / "c")
    man = json.loads((c / "manifest.json").read_text())
    man["trials"].append(dict(man["trials"][0], emg="trial_09/emg.csv"))
    (c / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(SessionFormatError, match=r"trial_09/emg.csv: file not found"):
        kd.io.load_session(c)
    # a newer format version
    man["trials"].pop()
    man["version"] = 2
    (c / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(SessionFormatError, match="'version' must be 1"):
        kd.io.load_session(c)


# ---------------------------------------------------------------------- failed saves
@pytest.mark.parametrize("name", ["s.npz", "s"])
def test_a_save_that_fails_half_way_leaves_no_partial_file(small, tmp_path, name, monkeypatch):
    target = tmp_path / name
    kd.io.save_session(small, target)
    listing = sorted(p.name for p in tmp_path.iterdir())
    bad = copy.deepcopy(small)
    bad.meta = {"calibration": object()}  # fails when the manifest is written, after the data
    with pytest.raises(TypeError):
        kd.io.save_session(bad, target, overwrite=True)
    with pytest.raises(TypeError):
        kd.io.save_session(bad, tmp_path / ("new" + target.suffix))
    # an interrupt (Ctrl-C) while the streams are being written
    import kdtransfer.io.folder as folder
    import kdtransfer.io.npz as npz

    def interrupt(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(npz.np, "savez_compressed", interrupt)
    monkeypatch.setattr(folder, "format_table", interrupt)
    with pytest.raises(KeyboardInterrupt):
        kd.io.save_session(small, target, overwrite=True)
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == listing  # no temporaries, no partials
    assert kd.io.sessions_equal(kd.io.load_session(target), small)  # the old copy is intact


def test_save_refuses_what_load_would_reject(small, tmp_path):
    bad = copy.deepcopy(small)
    bad.trials[1].emg = bad.trials[1].emg.astype(float)
    bad.trials[1].emg[4, 100] = np.nan
    with pytest.raises(KdTransferError):
        kd.io.save_session(bad, tmp_path / "nan.npz")


# ---------------------------------------------------------------------- degenerate demonstrations
def test_nan_emg_is_a_clear_error_naming_channel_and_sample(small):
    bad = copy.deepcopy(small)
    bad.trials[1].emg = bad.trials[1].emg.astype(float)
    bad.trials[1].emg[4, 100] = np.nan
    with pytest.raises(NonFiniteError, match=r"channel 4, sample 100"):
        kd.io.align_session(bad)
    with pytest.raises(NonFiniteError, match=r"channel 4, sample 100"):
        kd.KinodynamicTransfer(n_replicates=2).fit(bad)
    report = kd.emg.channel_quality(bad.trials[1].emg, bad.emg_rate)
    assert report.bad_channels == [4]


def test_zero_force_is_an_error_not_an_arbitrary_force_synergy(pilot):
    zero = copy.deepcopy(pilot)
    for tr in zero.trials:
        tr.mat[:] = 0.0
    with pytest.raises(KdTransferError, match="gain"):
        kd.KinodynamicTransfer(n_replicates=2, max_synergies=4, rank_rule="vaf").fit(zero)


def test_a_genuinely_smaller_channel_set_fits(small):
    fewer = copy.deepcopy(small)
    fewer.channel_names = fewer.channel_names[:12]
    for tr in fewer.trials:
        tr.emg = tr.emg[:12]
    model = kd.KinodynamicTransfer(n_replicates=2, max_synergies=4, rank_rule="vaf").fit(fewer)
    assert model.components_.shape[0] == 12


@pytest.fixture(scope="module")
def fitted(small):
    return kd.KinodynamicTransfer(n_replicates=2, max_synergies=4, rank_rule="vaf").fit(small)


def test_transform_with_a_missing_channel_names_it(fitted, small):
    """Found by this suite (a NumPy broadcasting ValueError before 112d82c)."""
    fewer = copy.deepcopy(small)
    fewer.channel_names = fewer.channel_names[:15]
    for tr in fewer.trials:
        tr.emg = tr.emg[:15]
    with pytest.raises(KdTransferError, match="channel"):
        fitted.transform(fewer)


def test_fit_rejects_emg_rows_that_do_not_match_the_channel_names(small):
    """Found by this suite (15 EMG rows under 16 names fitted silently before 112d82c)."""
    bad = copy.deepcopy(small)
    for tr in bad.trials:
        tr.emg = tr.emg[:15]
    with pytest.raises(KdTransferError):
        kd.KinodynamicTransfer(n_replicates=2, max_synergies=4, rank_rule="vaf").fit(bad)


def test_a_single_trial_fit_is_flagged_when_the_force_synergy_is_poorly_determined(pilot):
    """Found by this suite: one trial gives r = 0.28 between F̂ and F_h (0.95 for ten), which
    passed silently before 112d82c; now a warning (or an error) says so."""
    one = dataclasses.replace(pilot, trials=pilot.trials[:1])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            model = kd.KinodynamicTransfer(n_replicates=2).fit(one)
        except KdTransferError:
            return  # a clear error is fine too
    assert model.alpha_calibration_.r < 0.5  # the premise: this fit is poor
    assert caught, "a poorly determined force synergy was returned without any warning"
