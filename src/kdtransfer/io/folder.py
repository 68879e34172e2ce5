"""The folder back end: manifest.json plus one CSV per stream per trial (see ``io.format``).

Each trial's manifest entry also records the SHA-256 and row count of its files
(:mod:`kdtransfer.io.integrity`); loading checks them after the content checks, so a malformed
file still reports its bad row and a well-formed but changed or shortened one is caught too.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from kdtransfer.datasets.session import Demonstration, Trial, TrialTruth
from kdtransfer.io.csv_table import format_table, read_table
from kdtransfer.io.format import FINGERTIP_COLUMNS, MANIFEST, dumps, mat_columns
from kdtransfer.io.integrity import INTEGRITY, FileDigest, parse_integrity, verify
from kdtransfer.io.manifest import (
    STREAMS,
    build_manifest,
    build_session,
    build_trial,
    build_truth,
    parse_manifest,
    truth_entry,
)
from kdtransfer.io.validate import fail

_CELL = re.compile(r"^r\d+c\d+$")


def write_folder(session: Demonstration, root: Path) -> None:
    """Write ``session`` into the (empty, temporary) folder ``root``."""
    entries = []
    cells = mat_columns(tuple(session.trials[0].mat.shape[1:]))
    for j, tr in enumerate(session.trials, start=1):
        sub = f"trial_{j:02d}"
        (root / sub).mkdir()
        entry: dict = {
            "label": tr.label,
            "emg": f"{sub}/emg.csv",
            "mat": f"{sub}/mat.csv",
            "fingertip": f"{sub}/fingertip.csv",
            "truth": None,
        }
        digests = {
            "emg": _write(
                root / entry["emg"],
                ["t", *session.channel_names],
                np.column_stack([tr.emg_t, tr.emg.T]),
            )
        }
        mat = tr.mat.reshape(tr.mat.shape[0], -1)
        digests["mat"] = _write(
            root / entry["mat"], ["t", *cells], np.column_stack([tr.mat_t, mat])
        )
        ft = np.column_stack([tr.fingertip_t, tr.fingertip.T, tr.fingertip_confidence])
        digests["fingertip"] = _write(root / entry["fingertip"], list(FINGERTIP_COLUMNS), ft)
        if tr.truth is not None:
            entry["truth"] = {"file": f"{sub}/truth.csv", **truth_entry(tr.truth)}
            cols, data = _truth_table(tr.truth)
            digests["truth"] = _write(root / entry["truth"]["file"], cols, data)
        entry[INTEGRITY] = {stream: d.entry() for stream, d in digests.items()}
        entries.append(entry)
    (root / MANIFEST).write_text(dumps(build_manifest(session, entries)), encoding="utf-8")


def _write(path: Path, columns: list[str], data: np.ndarray) -> FileDigest:
    """Write the table as UTF-8 bytes (no newline translation) and return their digest."""
    raw = format_table(columns, data).encode("utf-8")
    path.write_bytes(raw)
    return FileDigest.of(raw, data.shape[0])


def _truth_table(truth: TrialTruth) -> tuple[list[str], np.ndarray]:
    n = truth.activations.shape[0]
    cols = ["t", "force", *[f"c{i + 1}" for i in range(n)], "x", "y", "z"]
    parts = [truth.t, truth.force, truth.activations.T, truth.fingertip.T]
    if truth.fingertip_surface is not None:
        cols += ["xs", "ys", "zs"]
        parts.append(truth.fingertip_surface.T)
    return cols, np.column_stack(parts)


def read_folder(root: Path) -> Demonstration:
    """Load and validate a session folder."""
    mpath = root / MANIFEST
    if not mpath.is_file():
        fail(str(root), f"no {MANIFEST} in the folder")
    try:
        obj = json.loads(mpath.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        fail(MANIFEST, f"not valid JSON ({exc})")
    man = parse_manifest(obj, MANIFEST)
    names, shape = man["channel_names"], man["mat_shape"]
    checks = [
        parse_integrity(
            entry.get(INTEGRITY),
            j,
            (*STREAMS, "truth") if entry.get("truth") else STREAMS,
            MANIFEST,
        )
        for j, entry in enumerate(man["trials"])
    ]
    trials = [
        _read_trial(root, entry, names, shape, check)
        for entry, check in zip(man["trials"], checks, strict=True)
    ]
    return build_session(man, trials)


def _read_trial(
    root: Path, entry: dict, names: list[str], shape: tuple[int, int], check: dict[str, dict]
) -> Trial:
    where = {s: entry[s] for s in STREAMS}
    emg, emg_d = read_table(root / where["emg"], where["emg"], ["t", *names])
    cells = mat_columns(shape)
    mat, mat_d = read_table(root / where["mat"], where["mat"], ["t"])
    found = [c for c in mat if _CELL.match(c)]
    if len(found) != len(cells):
        fail(
            where["mat"],
            f"wrong cell count: {len(found)} cell columns (rIIcJJ), expected {len(cells)} "
            f"({shape[0]} × {shape[1]} from mat_shape)",
        )
    missing = [c for c in cells if c not in mat]
    if missing:
        fail(where["mat"], f"missing cell column(s) {missing[:5]}")
    ft, ft_d = read_table(root / where["fingertip"], where["fingertip"], list(FINGERTIP_COLUMNS))
    read = {
        "emg": (where["emg"], emg_d),
        "mat": (where["mat"], mat_d),
        "fingertip": (where["fingertip"], ft_d),
    }
    truth = None
    if entry.get("truth"):
        tinfo = entry["truth"]
        if not isinstance(tinfo, dict) or not isinstance(tinfo.get("file"), str):
            fail(MANIFEST, "a trial's 'truth' must be null or an object with a 'file'")
        tw = tinfo["file"]
        tab, truth_d = read_table(root / tw, tw, ["t", "force", "c1", "x", "y", "z"])
        read["truth"] = (tw, truth_d)
        n = sum(1 for c in tab if re.fullmatch(r"c\d+", c))
        acts = np.column_stack([tab[f"c{i + 1}"] for i in range(n)])
        xyz = np.column_stack([tab["x"], tab["y"], tab["z"]])
        surf = np.column_stack([tab["xs"], tab["ys"], tab["zs"]]) if "xs" in tab else None
        truth = build_truth(tw, tab["t"], tab["force"], acts, xyz, surf, tinfo)
    trial = build_trial(
        entry["label"],
        where,
        names,
        shape,
        emg["t"],
        np.column_stack([emg[c] for c in names]),
        mat["t"],
        np.column_stack([mat[c] for c in cells]),
        ft["t"],
        np.column_stack([ft["x"], ft["y"], ft["z"]]),
        ft["confidence"],
        truth,
    )
    for stream, (file, digest) in read.items():  # after the content checks (see module doc)
        verify(file, check.get(stream), digest)
    return trial
