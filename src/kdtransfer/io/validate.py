"""Checks of loaded stream tables; every failure names the file, column and row.

A *table* is a 2-D float array with one row per sample and named columns, the first being the
time stamp ``t``. ``where`` is the file (or NPZ entry) the table came from. Row numbers in
messages count data rows from 1 (CSV line = row + 1).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from kdtransfer.exceptions import SessionFormatError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.io.format import CONFIDENCE_LEVELS


def fail(where: str, message: str, column: str | None = None, row: int | None = None) -> None:
    """Raise SessionFormatError 'where, column 'c', row r: message'."""
    parts = [where]
    if column is not None:
        parts.append(f"column {column!r}")
    if row is not None:
        parts.append(f"row {row} (line {row + 1})")
    raise SessionFormatError(", ".join(parts) + ": " + message)


def check_time(where: str, t: FloatArray, column: str = "t") -> None:
    """Time stamps: at least one, finite, strictly increasing."""
    if t.size == 0:
        fail(where, "no data rows")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        fail(where, f"time stamp is {t[bad[0]]}, must be finite seconds", column, int(bad[0]) + 1)
    back = np.flatnonzero(np.diff(t) <= 0)
    if back.size:
        j = int(back[0]) + 1
        fail(
            where,
            f"time {t[j]:.6g} s is not after the previous row's {t[j - 1]:.6g} s "
            "(time must be strictly increasing)",
            column,
            j + 1,
        )


def check_finite(where: str, values: FloatArray, columns: Sequence[str]) -> None:
    """No NaN/inf anywhere in ``values`` (rows × columns)."""
    bad = np.argwhere(~np.isfinite(values))
    if bad.size:
        r, c = bad[0]
        fail(where, f"value is {values[r, c]}; this stream must be finite", columns[c], int(r) + 1)


def check_fingertip(where: str, xyz: FloatArray, confidence: FloatArray) -> None:
    """Rows of x, y, z are either all finite or all NaN (lost); confidence ∈ {0, 1, 2}."""
    nan = np.isnan(xyz)
    partial = np.flatnonzero(nan.any(axis=1) & ~nan.all(axis=1))
    if partial.size:
        r = int(partial[0])
        col = "xyz"[int(np.flatnonzero(nan[r])[0])]
        fail(where, "only part of x, y, z is missing; a lost frame has all three empty", col, r + 1)
    inf = np.argwhere(np.isinf(xyz))
    if inf.size:
        fail(where, "position is infinite", "xyz"[inf[0][1]], int(inf[0][0]) + 1)
    ok = np.isin(confidence, CONFIDENCE_LEVELS)
    if not ok.all():
        r = int(np.flatnonzero(~ok)[0])
        fail(
            where,
            f"confidence {confidence[r]} is not one of {CONFIDENCE_LEVELS}",
            "confidence",
            r + 1,
        )
