"""The transfer model file: one ``.npz`` with a JSON header, versioned, written atomically.

Entries (never unpickled, ``allow_pickle=False``):

* ``header`` — UTF-8 JSON as a uint8 array: ``{"format": "kdtransfer.transfer",
  "version": 3, "params": <KinodynamicTransfer.get_params()>, "fitted": {"n_synergies",
  "force_synergy", "alpha", "emg_rate", "labels", "alpha_calibration", "n_fit_samples",
  "force_r"}}``;
* ``components`` W (d, n) ≥ 0, ``synergy_scale`` (n,) the activation divisors s_i of
  ``params["activation_scaling"]`` (version 2: the law of :mod:`kdtransfer.synergy.scaling`,
  s_i = rms(c_i)·√939 for ``"paper"``), ``emg_scale`` (d,) the envelope reference of each
  channel, ``vaf_curve`` (NaN at ranks not fitted), ``surface_transform`` (4 × 4, camera → surface).

Versions: 3 (current) adds ``params["emg_reference"]``, the law of ``emg_scale``
(:mod:`kdtransfer.emg.reference`, default ``"rms"``). A version-2 file is read as it was fitted:
its ``emg_scale`` is the channel maximum, so it loads with ``emg_reference="max"``.
Version 1 stored s_i = ‖c_i‖₂ over the fitted session (``"unit_norm"``), which depends on
its sample count; it cannot be converted (the count was not stored), so a version-1 file is
refused with a message saying to re-fit. A reader refuses another ``format``, any other
``version``, missing or non-finite entries and wrong shapes, with a :class:`ModelFormatError`
naming the file.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from kdtransfer.exceptions import ParameterError, SessionFormatError
from kdtransfer.io.atomic import atomic_file
from kdtransfer.synergy import ForceCalibration, ForceCommand
from kdtransfer.tracking import SurfaceCalibration

FORMAT_NAME = "kdtransfer.transfer"
FORMAT_VERSION = 3
CONVERTED_VERSIONS = (2,)  # read and converted: params gain emg_reference="max"
ARRAYS = ("components", "synergy_scale", "emg_scale", "vaf_curve", "surface_transform")
_CALIBRATION_FIELDS = ("alpha", "offset", "r", "r2", "rmse", "previous_alpha")


class ModelFormatError(SessionFormatError):
    """A transfer model file is missing, corrupt or of an unknown format version."""


def write_model(model: Any, path: Path, overwrite: bool = True) -> Path:
    """Write a fitted KinodynamicTransfer to ``path``; returns the path."""
    cal = model.alpha_calibration_
    fitted = {
        "n_synergies": int(model.n_synergies_),
        "force_synergy": int(model.force_synergy_),
        "alpha": float(model.alpha_),
        "emg_rate": float(model.emg_rate_),
        "labels": list(getattr(model, "labels_", [])),
        "n_fit_samples": int(getattr(model, "n_fit_samples_", 0)),
        "force_r": {str(k): float(v) for k, v in getattr(model, "force_r_", {}).items()},
        "alpha_calibration": None
        if cal is None
        else {k: float(getattr(cal, k)) for k in _CALIBRATION_FIELDS}
        | {"n_samples": int(cal.n_samples)},
    }
    header = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        "params": model.get_params(),
        "fitted": fitted,
    }
    arrays = {
        "header": np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8),
        "components": model.components_,
        "synergy_scale": model.synergy_scale_,
        "emg_scale": model.emg_scale_,
        "vaf_curve": model.vaf_curve_,
        "surface_transform": model.calibration_.transform_,
    }
    with atomic_file(path, overwrite) as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, **arrays)
    return path


def read_model(cls: Any, path: Path) -> Any:
    """A ``cls`` (KinodynamicTransfer) with the fitted state stored in ``path``."""
    if not path.is_file():
        raise ModelFormatError(f"{path}: no such model file")
    try:
        with np.load(path, allow_pickle=False) as npz:
            entries = {k: np.asarray(npz[k]) for k in npz.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise ModelFormatError(f"{path}: not a kdtransfer model file ({exc})") from None
    header = _read_header(path, entries)
    for name in ARRAYS:
        if name not in entries:
            raise ModelFormatError(f"{path}: entry {name!r} is missing")
        # vaf_curve is NaN at the ranks the sweep did not fit (early stop, fixed n)
        bad = np.isinf if name == "vaf_curve" else lambda a: ~np.isfinite(a)
        if np.any(bad(entries[name])):
            raise ModelFormatError(f"{path}: entry {name!r} holds NaN/inf")
    try:
        return _restore(cls, path, header, entries)
    except (KeyError, TypeError) as exc:
        raise ModelFormatError(f"{path}: malformed header ({exc!r} missing or wrong)") from None
    except ParameterError as exc:
        raise ModelFormatError(f"{path}: invalid model parameters: {exc}") from None


def _restore(cls: Any, path: Path, header: dict[str, Any], entries: dict[str, np.ndarray]):
    fitted = header["fitted"]
    model = cls.from_params(header["params"])
    model._check_params()
    w = entries["components"].astype(float)
    n = int(fitted["n_synergies"])
    if w.ndim != 2 or w.shape[1] != n or np.any(w < 0):
        raise ModelFormatError(f"{path}: components must be non-negative (d, {n})")
    model.components_ = w
    model.synergy_scale_ = _shape(path, entries, "synergy_scale", (n,))
    model.emg_scale_ = _shape(path, entries, "emg_scale", (w.shape[0],))
    model.vaf_curve_ = entries["vaf_curve"].astype(float)
    model.n_synergies_ = n
    model.force_synergy_ = int(fitted["force_synergy"])
    if not 0 <= model.force_synergy_ < n:
        raise ModelFormatError(f"{path}: force_synergy must be in [0, {n - 1}]")
    model.alpha_ = float(fitted["alpha"])
    model.force_command_ = ForceCommand(model.alpha_, max_force=model.max_force)
    model.emg_rate_ = float(fitted["emg_rate"])
    model.labels_ = list(fitted.get("labels", []))
    model.n_fit_samples_ = int(fitted.get("n_fit_samples", 0))
    model.force_r_ = {int(k): float(v) for k, v in fitted.get("force_r", {}).items()}
    cal = fitted.get("alpha_calibration")
    model.alpha_calibration_ = None if cal is None else ForceCalibration(**cal)
    transform = _shape(path, entries, "surface_transform", (4, 4))
    model.calibration_ = SurfaceCalibration.from_transform(transform, **model._mapping())
    return model


def _read_header(path: Path, entries: dict[str, np.ndarray]) -> dict[str, Any]:
    raw = entries.get("header")
    if raw is None or raw.dtype != np.uint8 or raw.ndim != 1:
        raise ModelFormatError(f"{path}: no model header (is this a kdtransfer model file?)")
    try:
        header = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFormatError(f"{path}: corrupt model header ({exc})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise ModelFormatError(f"{path}: not a {FORMAT_NAME} file")
    version = header.get("version")
    if version == 1:
        raise ModelFormatError(
            f"{path}: model format version 1 is no longer read: it scaled the activations by "
            "their Euclidean norm over the fitted session, so α depended on that session's "
            f"sample count. Version {FORMAT_VERSION} refers them to the paper's 939 samples "
            "(rms · √939); re-fit the model with `kdtransfer fit SESSION -o MODEL`"
        )
    if version in CONVERTED_VERSIONS:
        # Version 2 predates emg_reference; its emg_scale is the channel maximum.
        params = dict(header.get("params") or {})
        params.setdefault("emg_reference", "max")
        return {**header, "version": FORMAT_VERSION, "params": params}
    if version != FORMAT_VERSION:
        raise ModelFormatError(
            f"{path}: model format version {version!r} is not supported; this kdtransfer reads "
            f"version {FORMAT_VERSION} (re-fit with `kdtransfer fit`)"
        )
    return header


def _shape(path: Path, entries: dict[str, np.ndarray], name: str, shape: tuple[int, ...]):
    arr = entries[name].astype(float)
    if arr.shape != shape:
        raise ModelFormatError(f"{path}: entry {name!r} must have shape {shape}, got {arr.shape}")
    return arr
