"""Reading and writing one stream table as CSV (header row + numeric rows).

Writing uses 17 significant digits (``%.17g``), enough to restore every float64 exactly, and
``nan`` for missing values. Reading accepts empty fields and ``nan``/``NaN`` as missing and
reports the first bad row precisely: wrong field count, or a value that is not a number.
A file is read once, as bytes; the SHA-256 of exactly those bytes and the number of data rows
parsed from them are returned with the columns (see :mod:`kdtransfer.io.integrity`).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.io.integrity import FileDigest
from kdtransfer.io.validate import fail


def format_table(columns: Sequence[str], data: FloatArray) -> str:
    """CSV text of ``data`` (rows × len(columns)) with a header row."""
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    if data.size:
        np.savetxt(buf, data, delimiter=",", fmt="%.17g")
    return buf.getvalue()


def read_table(
    path: Path, where: str, required: Sequence[str]
) -> tuple[dict[str, FloatArray], FileDigest]:
    """Columns of the CSV at ``path`` by name (``required`` must all be present) and the
    digest (SHA-256 of the bytes parsed, number of non-blank data rows).

    Raises:
        SessionFormatError naming ``where`` with the missing column or the bad row.
    """
    try:
        raw = path.read_bytes()
        text = raw.decode("utf-8")
    except FileNotFoundError:
        fail(where, "file not found")
    except (OSError, UnicodeDecodeError) as exc:
        fail(where, f"cannot read file ({exc})")
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        fail(where, "empty file; expected a header row " + ",".join(required[:3]) + ",...")
    header = [h.strip() for h in next(csv.reader([lines[0]]))]
    dup = sorted({h for h in header if header.count(h) > 1})
    if dup:
        fail(where, f"duplicate column(s) {dup}")
    missing = [c for c in required if c not in header]
    if missing:
        shown = ", ".join(repr(c) for c in missing[:5]) + (" ..." if len(missing) > 5 else "")
        fail(where, f"missing column(s) {shown} ({len(missing)} of {len(required)} required)")
    body = [ln for ln in lines[1:] if ln.strip()]
    if not body:
        fail(where, "no data rows")
    data = _parse(body, header, where)
    columns = {name: data[:, header.index(name)] for name in header}
    return columns, FileDigest.of(raw, len(body))


def _parse(body: list[str], header: list[str], where: str) -> FloatArray:
    """Fast path with numpy; on failure find the offending row and field."""
    try:
        data = np.loadtxt(io.StringIO("\n".join(body)), delimiter=",", ndmin=2, dtype=float)
        if data.shape[1] == len(header):
            return np.asarray(data)
    except ValueError:
        pass
    width = len(header)
    out = np.empty((len(body), width))
    for r, fields in enumerate(csv.reader(body), start=1):
        if len(fields) != width:
            fail(where, f"{len(fields)} fields, the header has {width}", row=r)
        for c, field in enumerate(fields):
            s = field.strip()
            if s == "":
                out[r - 1, c] = np.nan
                continue
            try:
                out[r - 1, c] = float(s)
            except ValueError:
                fail(where, f"{s!r} is not a number", header[c], r)
    return out
