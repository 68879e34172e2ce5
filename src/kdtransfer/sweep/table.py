"""The tidy result of a sweep: one row (dict) per episode, in design order."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kdtransfer.exceptions import UnknownNameError
from kdtransfer.sweep.store import EpisodeStore, Row

# columns that differ between two runs of the same episodes (timings)
TIMING_COLUMNS = ("wall_time", "rtf")
HEAD_COLUMNS = ("episode_id", "index", "seed")
TAIL_COLUMNS = ("wall_time", "error")


class SweepTable:
    """Rows of a sweep (dicts with the same keys, sorted by ``index``) and its column order.

    Attributes:
        rows: one dict per episode (``episode_id``, ``index``, ``seed``, axis values, scenario
            fields, metrics, ``draw_completion``, ``limit_violations``, ``wall_time``,
            ``error``); a missing value is None.
        columns: the column order (the CSV header's when read from a file).
        path: the CSV file, or None for a sweep kept in memory.
    """

    def __init__(self, rows: Sequence[Row], columns: Sequence[str], path: Path | None = None):
        cols = list(columns)
        for row in rows:
            cols += [k for k in row if k not in cols]
        head = [c for c in HEAD_COLUMNS if c in cols]
        tail = [c for c in TAIL_COLUMNS if c in cols]
        cols = head + [c for c in cols if c not in head and c not in tail] + tail
        self.columns = cols
        self.rows = sorted(({c: r.get(c) for c in cols} for r in rows), key=_index)
        self.path = path

    @classmethod
    def read(cls, path: Path | str) -> SweepTable:
        """The table of an episode CSV written by ``sweep``."""
        store = EpisodeStore(path)
        if not store.columns:
            raise FileNotFoundError(f"no sweep table at {path}")
        return cls(list(store.rows.values()), store.columns, Path(path))

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[Row]:
        return iter(self.rows)

    def column(self, name: str) -> NDArray[Any]:
        """One column as an array (floats where every value is a number or None → NaN)."""
        if name not in self.columns:
            raise UnknownNameError(f"no column {name!r}; columns: {', '.join(self.columns)}")
        values = [r[name] for r in self.rows]
        if all(v is None or isinstance(v, (int, float)) for v in values):
            return np.array([np.nan if v is None else float(v) for v in values])
        return np.array(values, dtype=object)

    @property
    def errors(self) -> list[Row]:
        """Rows of the episodes that failed."""
        return [r for r in self.rows if r.get("error")]

    def comparable(self, ignore: Sequence[str] = TIMING_COLUMNS) -> list[tuple]:
        """Rows as tuples without the timing columns (equal for equal seeds on any executor)."""
        keep = sorted(c for c in self.columns if c not in ignore)
        return [tuple(repr(r.get(c)) for c in keep) for r in self.rows]

    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame`` (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.rows, columns=self.columns)


def _index(row: Row) -> int:
    idx = row.get("index")
    return int(idx) if isinstance(idx, (int, float)) else 1 << 62
