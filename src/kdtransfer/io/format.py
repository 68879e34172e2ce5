"""The kdtransfer session format (version 1): what a recording must look like on disk.

A session is either a **folder** (human-readable, what you produce from real recordings) or one
compact **.npz** file (what ``save_session(session, "x.npz")`` writes; same content).

Folder layout::

    my_session/
      manifest.json
      trial_01/emg.csv          one CSV per stream per trial, any file names (the manifest
      trial_01/mat.csv          lists them, relative to the folder)
      trial_01/fingertip.csv
      trial_01/truth.csv        optional (synthetic sessions only)
      trial_02/...

Every CSV is comma-separated with one header row; the first column is ``t``, the time stamp in
seconds from the start of the trial, strictly increasing. Every stream keeps its own rate and
its own time stamps (they need not line up; ``kd.io.align_session`` resamples them).

- ``emg.csv``: ``t`` and one column per EMG channel named as in the manifest's
  ``channel_names`` (default ``emg1`` … ``emg16``; ch 1-8 upper arm, 9-16 forearm); raw
  values (Myo: int8 counts). No empty or NaN values.
- ``mat.csv``: ``t`` and the 160 calibrated cell forces in newtons, columns ``r00c00`` …
  ``r15c09``: ``rIIcJJ`` is mat row II (along the drawing direction, surface x) and column JJ
  (surface y). ``mat_shape`` in the manifest gives (rows, columns). No NaN.
- ``fingertip.csv``: ``t, x, y, z, confidence``; position in the camera frame, metres; a frame
  where tracking was lost has ``x, y, z`` all empty or ``nan`` (never only some of them);
  confidence is an integer 0 (none), 1 (low) or 2 (medium/high).
- ``truth.csv`` (optional): ``t, force, c1 … cn, x, y, z`` with the true force (N), the true
  activations and the true fingertip (camera frame, m); with ``xs, ys, zs`` too when the
  surface-frame path is known.

``manifest.json``::

    {
      "format": "kdtransfer-session", "version": 1,
      "emg_rate": 200.0, "mat_rate": 50.0, "camera_rate": 30.0,       # nominal rates, Hz
      "channel_names": ["emg1", ..., "emg16"],
      "mat_shape": [16, 10], "mat_cell_pitch": 0.01,                  # cells, m
      "trials": [
        {"label": "weak", "emg": "trial_01/emg.csv", "mat": "trial_01/mat.csv",
         "fingertip": "trial_01/fingertip.csv",
         "truth": null,                          # or {"file": ..., "fingertip_outliers": [...],
                                                 #     "fingertip_dropouts": [...]}
         "integrity": {                          # optional; written by save_session
           "emg": {"sha256": "9f86d0…", "rows": 625},        # per stream file (and "truth")
           "mat": {...}, "fingertip": {...}}}
      ],
      "meta": {},                                # free-form; arrays as {"__ndarray__": ...}
      "synergies": null, "force_synergy": null   # ground truth W (16 × n) and its force index
    }

Only ``format``, ``version``, the three rates and ``trials`` (with ``label``, ``emg``, ``mat``,
``fingertip``) are required; the rest defaults as in :class:`~kdtransfer.datasets.Demonstration`.

A trial's ``integrity`` is optional, and so is each of its parts: ``save_session`` writes, for
every stream file of the trial (``emg``, ``mat``, ``fingertip``, and ``truth`` when there is
one), the SHA-256 of the file's bytes (64 hex digits) and its number of data rows (non-blank
lines after the header). ``load_session`` checks whatever is present after the content checks,
so a file changed in place or cut at a line boundary (which would otherwise load as different,
shorter data) is a ``SessionFormatError`` naming the file. A hand-written folder needs none of
it; **a file you edit by hand after saving must have its entry removed (or updated)**, otherwise
it is rejected. The .npz form does not use it (the zip's CRC-32 covers every entry).

Loading validates everything and raises :class:`~kdtransfer.exceptions.SessionFormatError` naming
the file, column and row (data rows are numbered from 1; the header is line 1, so row N is line
N+1). Saving writes to a temporary name and renames it into place, so a failed save never
leaves a partial folder or file behind. Floats are written with 17 significant digits, so a
save → load round trip is lossless.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from kdtransfer.datasets.session import MAT_SHAPE

FORMAT_NAME = "kdtransfer-session"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"
FINGERTIP_COLUMNS = ("t", "x", "y", "z", "confidence")
CONFIDENCE_LEVELS = (0, 1, 2)


def mat_columns(shape: tuple[int, int] = MAT_SHAPE) -> list[str]:
    """Cell column names r00c00 … in row-major order (row along surface x)."""
    return [f"r{i:02d}c{j:02d}" for i in range(shape[0]) for j in range(shape[1])]


def encode_meta(value: Any) -> Any:
    """JSON-ready ``meta``: arrays → {"__ndarray__", "dtype", "shape"}, numpy scalars → Python."""
    if isinstance(value, np.ndarray):
        return {
            "__ndarray__": value.tolist(),
            "dtype": str(value.dtype),
            "shape": list(value.shape),
        }
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): encode_meta(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [encode_meta(v) for v in value]
    return value


def decode_meta(value: Any) -> Any:
    """Inverse of :func:`encode_meta`."""
    if isinstance(value, dict):
        if "__ndarray__" in value:
            arr = np.asarray(value["__ndarray__"], dtype=value.get("dtype", "float64"))
            return arr.reshape(value.get("shape", arr.shape))
        return {k: decode_meta(v) for k, v in value.items()}
    if isinstance(value, list):
        return [decode_meta(v) for v in value]
    return value


def dumps(obj: Any) -> str:
    """JSON text of the manifest (NaN allowed, as Python's json writes it)."""
    return json.dumps(encode_meta(obj), indent=1)
