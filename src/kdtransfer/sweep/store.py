"""The append-only episode table of a sweep: one CSV line per episode, keyed by ``episode_id``.

Format: a header line, then one line per finished episode (every cell on one line: the
``error`` text is already one line). Floats are written with ``repr`` (read back bit for bit),
``None`` as an empty cell, tuples as JSON, and a string that would read back as something
else (``"nan"``, ``"12"``, empty) with a leading ``'``. Rows are appended and flushed as they
arrive, so a crash or Ctrl-C loses at most the line being written.

Opening an existing table for a resumed sweep reads it back and

* drops a last line that is incomplete (no final newline, or a wrong number of cells) by
  truncating the file to its last complete line;
* raises :class:`SweepStoreError` on a damaged line elsewhere (naming the line), or a header
  without ``episode_id``;
* keeps the first row of an id that appears twice (``append`` never writes a known id).

A row with columns the header lacks (the first successful episode after failed ones brings the
metric columns) rewrites the file once with the wider header, atomically
(:func:`kdtransfer.io.atomic.atomic_file`); existing rows get empty cells there.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from kdtransfer.exceptions import KdTransferError
from kdtransfer.io.atomic import atomic_file

Row = dict[str, Any]
KEY = "episode_id"
_INT = re.compile(r"^-?\d+$")
QUOTE = "'"  # leads a string cell that would otherwise read back as a number, list or None


class SweepStoreError(KdTransferError, ValueError):
    """A sweep's episode table is damaged (the message names the file and line)."""


def format_cell(value: Any) -> str:
    """One CSV cell: repr for floats, JSON for tuples/lists, '' for None."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (tuple, list)):
        return json.dumps(list(value))
    if hasattr(value, "item"):  # NumPy scalar
        return format_cell(value.item())
    text = " ".join(str(value).split())
    if text.startswith(QUOTE) or not isinstance(parse_cell(text), str):
        return QUOTE + text  # a string that would read back as something else ("nan", "12")
    return text


def parse_cell(text: str) -> Any:
    """The inverse of :func:`format_cell` (ints, floats, JSON lists as tuples, strings)."""
    if text == "":
        return None
    if text.startswith(QUOTE):
        return text[1:]
    if _INT.match(text):
        return int(text)
    if text.startswith("["):
        try:
            return tuple(json.loads(text))
        except ValueError:
            return text
    try:
        return float(text)
    except ValueError:
        return text


def normalise(row: Row) -> Row:
    """A row as it reads back from the table (cells formatted, then parsed)."""
    return {k: parse_cell(format_cell(v)) for k, v in row.items()}


def _line(values: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


class EpisodeStore:
    """An episode table on disk (see the module docstring); ``rows`` holds what it contains."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self.columns: list[str] = []
        self.rows: dict[str, Row] = {}
        self.dropped_partial = False
        if self.path.exists():
            self._load()

    def _load(self) -> None:
        data = self.path.read_bytes()
        if not data:
            return
        end = data.rfind(b"\n") + 1
        if end < len(data):  # an incomplete last line (killed while writing)
            self._truncate(end)
            data = data[:end]
        lines = data.decode("utf-8").splitlines()
        if not lines:
            return
        header = next(csv.reader([lines[0]]))
        if KEY not in header:
            raise SweepStoreError(f"{self.path}: line 1 is not a sweep header (no {KEY!r} column)")
        self.columns = header
        offset = len(lines[0].encode()) + 1
        for number, text in enumerate(lines[1:], start=2):
            cells = next(csv.reader([text]), [])
            if len(cells) != len(header):
                if number == len(lines):  # damaged last line: drop it
                    self._truncate(offset)
                    break
                raise SweepStoreError(
                    f"{self.path}: line {number} has {len(cells)} cells, expected "
                    f"{len(header)} (the header's)"
                )
            row = {k: parse_cell(c) for k, c in zip(header, cells, strict=True)}
            key = str(row[KEY])
            self.rows.setdefault(key, row)
            offset += len(text.encode()) + 1

    def _truncate(self, size: int) -> None:
        with open(self.path, "rb+") as fh:
            fh.truncate(size)
        self.dropped_partial = True

    def __contains__(self, episode_id: object) -> bool:
        return episode_id in self.rows

    def __len__(self) -> int:
        return len(self.rows)

    def _rewrite(self, columns: list[str]) -> None:
        with atomic_file(self.path, overwrite=True) as tmp, open(tmp, "w", newline="") as fh:
            fh.write(_line(columns))
            for row in self.rows.values():
                fh.write(_line([format_cell(row.get(c)) for c in columns]))
        self.columns = columns

    def append(self, rows: Iterable[Row]) -> list[Row]:
        """Write the rows whose id is new (in order) and flush; returns them as read back."""
        fresh: list[Row] = []
        for row in rows:
            key = str(row[KEY])
            if key in self.rows or any(key == str(r[KEY]) for r in fresh):
                continue
            fresh.append(row)
        if not fresh:
            return []
        wanted = list(self.columns)
        for row in fresh:
            wanted += [k for k in row if k not in wanted]
        if wanted != self.columns:
            if self.rows or (self.path.exists() and self.path.stat().st_size):
                self._rewrite(wanted)
            else:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.path.write_text(_line(wanted))
                self.columns = wanted
        out = []
        text = []
        for row in fresh:
            cells = [format_cell(row.get(c)) for c in self.columns]
            text.append(_line(cells))
            back = {c: parse_cell(x) for c, x in zip(self.columns, cells, strict=True)}
            self.rows[str(row[KEY])] = back
            out.append(back)
        with open(self.path, "a", newline="") as fh:
            fh.write("".join(text))
            fh.flush()
        return out


def is_nan(value: Any) -> bool:
    return isinstance(value, float) and math.isnan(value)
