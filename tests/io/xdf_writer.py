"""A small XDF writer for the tests (pyxdf only reads), following the XDF 1.0 specification.

File: the magic bytes ``XDF:``, then chunks. A chunk is

    [NumLengthBytes: 1 byte, 1/4/8] [Length: that many bytes, little-endian uint] [Tag: uint16 LE]
    [Content]

with Length counting Tag and Content. Tags: 1 FileHeader (XML), 2 StreamHeader (uint32
StreamId + XML), 3 Samples (uint32 StreamId, a variable-length NumSamples, then per sample a
1-byte TimeStampBytes, 8 or 0, the float64 stamp when 8, and the values: little-endian numbers
of the channel format, or for strings a variable-length byte count and the UTF-8 bytes of each
channel), 4 ClockOffset (uint32 StreamId, float64 CollectionTime, float64 OffsetValue),
5 Boundary (16 fixed bytes), 6 StreamFooter (uint32 StreamId + XML). A variable-length integer
is a NumBytes byte (1, 4 or 8) followed by the value in that many bytes.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import escape

import numpy as np

FORMATS = {"float32": "<f4", "double64": "<f8", "int8": "<i1", "int16": "<i2", "int32": "<i4"}
BOUNDARY = bytes.fromhex("4382aef0e97f41d1a3d0d5a2b07d2a5a")  # any fixed 16 bytes
CHUNK_SAMPLES = 64


@dataclass
class XdfStream:
    """One stream to write: stamps (k,) in the stream's own clock, values (k, channels)."""

    name: str
    type: str
    channel_format: str
    nominal_srate: float
    time_stamps: np.ndarray
    time_series: np.ndarray | list[list[str]]
    labels: list[str] = field(default_factory=list)
    units: list[str] = field(default_factory=list)
    clock_offset: float = 0.0  # recorder clock − stream clock, s (constant here)

    @property
    def channel_count(self) -> int:
        if self.channel_format == "string":
            return len(self.time_series[0]) if len(self.time_series) else 1
        return int(np.asarray(self.time_series).shape[1])


def _varlen(n: int) -> bytes:
    if n < 256:
        return b"\x01" + struct.pack("<B", n)
    if n < 2**32:
        return b"\x04" + struct.pack("<I", n)
    return b"\x08" + struct.pack("<Q", n)


def _chunk(tag: int, content: bytes) -> bytes:
    length = len(content) + 2
    return _varlen(length) + struct.pack("<H", tag) + content


def _header_xml(s: XdfStream, sid: int) -> bytes:
    channels = "".join(
        f"<channel><label>{escape(lab)}</label><unit>{escape(unit)}</unit></channel>"
        for lab, unit in zip(s.labels, s.units or [""] * len(s.labels), strict=True)
    )
    xml = (
        '<?xml version="1.0"?><info>'
        f"<name>{escape(s.name)}</name><type>{escape(s.type)}</type>"
        f"<channel_count>{s.channel_count}</channel_count>"
        f"<nominal_srate>{s.nominal_srate!r}</nominal_srate>"
        f"<channel_format>{s.channel_format}</channel_format>"
        f"<source_id>test-{sid}</source_id><version>1.1</version><created_at>0</created_at>"
        f"<uid>uid-{sid}</uid><session_id>default</session_id><hostname>localhost</hostname>"
        f"<desc><channels>{channels}</channels></desc></info>"
    )
    return xml.encode("utf-8")


def _samples(s: XdfStream, sid: int, lo: int, hi: int) -> bytes:
    out = [struct.pack("<I", sid), _varlen(hi - lo)]
    for k in range(lo, hi):
        out.append(b"\x08" + struct.pack("<d", float(s.time_stamps[k])))
        if s.channel_format == "string":
            for value in s.time_series[k]:
                raw = str(value).encode("utf-8")
                out.append(_varlen(len(raw)) + raw)
        else:
            row = np.asarray(s.time_series[k], dtype=FORMATS[s.channel_format])
            out.append(row.tobytes())
    return b"".join(out)


def write_xdf(path: Path, streams: list[XdfStream]) -> Path:
    """Write ``streams`` to ``path`` as an XDF 1.0 file (chunks interleaved in time)."""
    parts = [b"XDF:", _chunk(1, b'<?xml version="1.0"?><info><version>1.0</version></info>')]
    for sid, s in enumerate(streams, start=1):
        parts.append(_chunk(2, struct.pack("<I", sid) + _header_xml(s, sid)))
    # samples in chunks, the streams interleaved, a clock offset per stream at each round
    cursors = [0] * len(streams)
    while any(c < len(s.time_stamps) for c, s in zip(cursors, streams, strict=True)):
        for sid, s in enumerate(streams, start=1):
            lo = cursors[sid - 1]
            if lo >= len(s.time_stamps):
                continue
            hi = min(lo + CHUNK_SAMPLES, len(s.time_stamps))
            parts.append(_chunk(3, _samples(s, sid, lo, hi)))
            t = float(s.time_stamps[hi - 1])
            parts.append(_chunk(4, struct.pack("<Idd", sid, t, s.clock_offset)))
            cursors[sid - 1] = hi
        parts.append(_chunk(5, BOUNDARY))
    for sid, s in enumerate(streams, start=1):
        n = len(s.time_stamps)
        first = float(s.time_stamps[0]) if n else 0.0
        last = float(s.time_stamps[-1]) if n else 0.0
        footer = (
            '<?xml version="1.0"?><info>'
            f"<first_timestamp>{first!r}</first_timestamp>"
            f"<last_timestamp>{last!r}</last_timestamp>"
            f"<sample_count>{n}</sample_count>"
            "<clock_offsets>"
            f"<offset><time>{first!r}</time><value>{s.clock_offset!r}</value></offset>"
            "</clock_offsets></info>"
        )
        parts.append(_chunk(6, struct.pack("<I", sid) + footer.encode("utf-8")))
    path.write_bytes(b"".join(parts))
    return path
