"""Per-file integrity of a folder session: SHA-256 and data-row count of every stream file.

``save_session`` records, in each trial's manifest entry, ``"integrity": {stream: {"sha256":
hex, "rows": n}}`` for the streams ``emg``, ``mat``, ``fingertip`` and (when present)
``truth``. ``load_session`` compares them with the bytes it parsed, so a CSV digit changed in
place or a file cut at a line boundary (which still parse as valid, different data) is a
``SessionFormatError`` naming the file. Every part is optional: a hand-written folder needs no
``integrity``, a stream may be left out, and an entry may give only ``sha256`` or only ``rows``.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from typing import Any

from kdtransfer.io.validate import fail

INTEGRITY = "integrity"
_HEX64 = re.compile(r"^[0-9a-fA-F]{64}$")


@dataclass(frozen=True)
class FileDigest:
    """What was read from (or written to) one stream file: SHA-256 of its bytes, data rows."""

    sha256: str
    rows: int

    @classmethod
    def of(cls, raw: bytes, rows: int) -> FileDigest:
        """Digest of the file content ``raw`` holding ``rows`` data rows."""
        return cls(hashlib.sha256(raw).hexdigest(), int(rows))

    def entry(self) -> dict[str, Any]:
        """The manifest form ``{"sha256": hex, "rows": n}``."""
        return {"sha256": self.sha256, "rows": self.rows}


def parse_integrity(value: Any, j: int, streams: tuple[str, ...], where: str) -> dict[str, dict]:
    """Validate trial ``j``'s (0-based) ``integrity`` entry; ``{}`` when it is absent or null.

    ``streams`` are the stream names the trial has (``truth`` only with a truth file).
    """
    if value is None:
        return {}
    name = f"trials[{j}].{INTEGRITY}"
    if not isinstance(value, dict):
        fail(where, f"{name} must be an object {{stream: {{'sha256': hex, 'rows': n}}}}")
    for stream, check in value.items():
        if stream not in streams:
            fail(where, f"{name} has {stream!r}; this trial's streams are {list(streams)}")
        if not isinstance(check, dict) or not set(check) <= {"sha256", "rows"}:
            fail(where, f"{name}[{stream!r}] must be an object with 'sha256' and/or 'rows'")
        sha = check.get("sha256")
        if sha is not None and not (isinstance(sha, str) and _HEX64.match(sha)):
            fail(where, f"{name}[{stream!r}]['sha256'] must be 64 hex digits, got {sha!r}")
        rows = check.get("rows")
        if rows is not None and (isinstance(rows, bool) or not isinstance(rows, int) or rows < 1):
            fail(where, f"{name}[{stream!r}]['rows'] must be a positive integer, got {rows!r}")
    return value


def verify(where: str, expected: dict[str, Any] | None, got: FileDigest) -> None:
    """Raise SessionFormatError naming ``where`` if ``got`` differs from the manifest's entry.

    The row count is compared first (its message says more), then the SHA-256.
    """
    if not expected:
        return
    fix = f"if it was edited on purpose, update or remove its '{INTEGRITY}' entry in manifest.json"
    rows = expected.get("rows")
    if rows is not None and rows != got.rows:
        fail(
            where,
            f"has {got.rows} rows, the manifest says {rows} (the file was cut or extended "
            f"after it was saved; {fix})",
        )
    sha = expected.get("sha256")
    if sha is not None and sha.lower() != got.sha256:
        fail(
            where,
            f"SHA-256 does not match the manifest (the file changed after it was saved; {fix})",
        )
