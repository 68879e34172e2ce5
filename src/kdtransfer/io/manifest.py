"""The manifest (session-level fields) and validated assembly of trials from stream arrays.

Shared by the folder (CSV) and NPZ back ends: each reads its storage into plain arrays and
hands them to :func:`build_trial`, which runs every check of :mod:`kdtransfer.io.validate`, so
both formats reject the same problems with the same messages.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from kdtransfer.datasets.session import Demonstration, Trial, TrialTruth
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.io.format import FORMAT_NAME, FORMAT_VERSION, decode_meta, encode_meta, mat_columns
from kdtransfer.io.validate import check_fingertip, check_finite, check_time, fail

STREAMS = ("emg", "mat", "fingertip")


def build_manifest(session: Demonstration, trial_entries: list[dict[str, Any]]) -> dict[str, Any]:
    """The manifest dictionary of ``session`` with the given per-trial entries."""
    return {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "emg_rate": float(session.emg_rate),
        "mat_rate": float(session.mat_rate),
        "camera_rate": float(session.camera_rate),
        "channel_names": list(session.channel_names),
        "mat_shape": list(session.trials[0].mat.shape[1:]) if session.trials else [16, 10],
        "mat_cell_pitch": float(session.mat_cell_pitch),
        "trials": trial_entries,
        "meta": encode_meta(session.meta),
        "synergies": None if session.synergies is None else np.asarray(session.synergies).tolist(),
        "force_synergy": session.force_synergy,
    }


def parse_manifest(obj: Any, where: str) -> dict[str, Any]:
    """Validate the manifest's structure; returns it with defaults filled in."""
    if not isinstance(obj, dict):
        fail(where, "the manifest must be a JSON object")
    if obj.get("format") != FORMAT_NAME:
        fail(where, f"'format' must be {FORMAT_NAME!r}, got {obj.get('format')!r}")
    if obj.get("version") != FORMAT_VERSION:
        fail(where, f"'version' must be {FORMAT_VERSION}, got {obj.get('version')!r}")
    out = dict(obj)
    for key in ("emg_rate", "mat_rate", "camera_rate"):
        value = obj.get(key)
        if not isinstance(value, int | float) or not np.isfinite(value) or value <= 0:
            fail(where, f"{key!r} must be a positive rate in Hz, got {value!r}")
    names = obj.get("channel_names", [f"emg{i + 1}" for i in range(16)])
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        fail(where, "'channel_names' must be a non-empty list of strings")
    if len(set(names)) != len(names) or "t" in names:
        fail(where, "'channel_names' must be unique and must not include 't'")
    out["channel_names"] = names
    shape = obj.get("mat_shape", [16, 10])
    if not (
        isinstance(shape, list)
        and len(shape) == 2
        and all(isinstance(s, int) and s > 0 for s in shape)
    ):
        fail(where, f"'mat_shape' must be [rows, columns] of positive integers, got {shape!r}")
    out["mat_shape"] = (int(shape[0]), int(shape[1]))
    trials = obj.get("trials")
    if not isinstance(trials, list) or not trials:
        fail(where, "'trials' must be a non-empty list")
    for j, entry in enumerate(trials):
        if not isinstance(entry, dict):
            fail(where, f"trials[{j}] must be an object")
        for key in ("label", *STREAMS):
            if not isinstance(entry.get(key), str):
                fail(where, f"trials[{j}] needs a string {key!r}")
    syn = obj.get("synergies")
    if syn is not None:
        w = np.asarray(syn, dtype=float)
        if w.ndim != 2 or w.shape[0] != len(names) or not np.all(np.isfinite(w)):
            fail(where, f"'synergies' must be a finite ({len(names)}, n) matrix")
        out["synergies"] = w
    fs = obj.get("force_synergy")
    if fs is not None and not (
        isinstance(fs, int) and syn is not None and 0 <= fs < out["synergies"].shape[1]
    ):
        fail(where, f"'force_synergy' must be a column index of 'synergies', got {fs!r}")
    out["meta"] = decode_meta(obj.get("meta", {}))
    return out


def build_trial(
    label: str,
    where: dict[str, str],
    channel_names: list[str],
    mat_shape: tuple[int, int],
    emg_t: FloatArray,
    emg: FloatArray,
    mat_t: FloatArray,
    mat: FloatArray,
    ft_t: FloatArray,
    ft: FloatArray,
    confidence: FloatArray,
    truth: TrialTruth | None,
) -> Trial:
    """Validate one trial's arrays (time × columns orientation is converted here) → Trial.

    ``emg`` is (k_e, d), ``mat`` (k_m, rows·cols), ``ft`` (k_f, 3) as read from a table;
    ``where`` maps stream name → file name for messages.
    """
    check_time(where["emg"], emg_t)
    check_finite(where["emg"], emg, channel_names)
    check_time(where["mat"], mat_t)
    check_finite(where["mat"], mat, mat_columns(mat_shape))
    check_time(where["fingertip"], ft_t)
    check_fingertip(where["fingertip"], ft, confidence)
    return Trial(
        label=label,
        emg_t=np.asarray(emg_t, dtype=float),
        emg=np.ascontiguousarray(emg.T, dtype=float),
        mat_t=np.asarray(mat_t, dtype=float),
        mat=np.asarray(mat, dtype=float).reshape(-1, *mat_shape),
        fingertip_t=np.asarray(ft_t, dtype=float),
        fingertip=np.ascontiguousarray(ft.T, dtype=float),
        fingertip_confidence=np.asarray(confidence).astype(np.int64),
        truth=truth,
    )


def build_truth(
    where: str,
    t: FloatArray,
    force: FloatArray,
    acts: FloatArray,
    ft: FloatArray,
    ft_s: FloatArray | None,
    entry: dict[str, Any],
) -> TrialTruth:
    """Validated TrialTruth from arrays (acts (k, n), ft (k, 3), ft_s (k, 3) or None)."""
    check_time(where, t)
    check_finite(where, force[:, None], ["force"])
    check_finite(where, acts, [f"c{i + 1}" for i in range(acts.shape[1])])
    check_finite(where, ft, ["x", "y", "z"])
    idx = {}
    for key in ("fingertip_outliers", "fingertip_dropouts"):
        values = entry.get(key, [])
        if not isinstance(values, list) or not all(isinstance(v, int) and v >= 0 for v in values):
            fail(where, f"{key!r} must be a list of non-negative frame indices")
        idx[key] = np.asarray(values, dtype=np.int64)
    return TrialTruth(
        t=np.asarray(t, dtype=float),
        activations=np.ascontiguousarray(acts.T, dtype=float),
        force=np.asarray(force, dtype=float),
        fingertip=np.ascontiguousarray(ft.T, dtype=float),
        fingertip_outliers=idx["fingertip_outliers"],
        fingertip_dropouts=idx["fingertip_dropouts"],
        fingertip_surface=None if ft_s is None else np.ascontiguousarray(ft_s.T, dtype=float),
    )


def build_session(manifest: dict[str, Any], trials: list[Trial]) -> Demonstration:
    """The Demonstration from a parsed manifest and its loaded trials."""
    return Demonstration(
        trials=trials,
        emg_rate=float(manifest["emg_rate"]),
        mat_rate=float(manifest["mat_rate"]),
        camera_rate=float(manifest["camera_rate"]),
        channel_names=list(manifest["channel_names"]),
        meta=manifest["meta"],
        synergies=manifest.get("synergies"),
        force_synergy=manifest.get("force_synergy"),
        mat_cell_pitch=float(manifest.get("mat_cell_pitch", 0.010)),
    )


def truth_entry(truth: TrialTruth) -> dict[str, Any]:
    """Manifest fields of a trial's truth besides its table."""
    return {
        "fingertip_outliers": [int(i) for i in truth.fingertip_outliers],
        "fingertip_dropouts": [int(i) for i in truth.fingertip_dropouts],
    }
