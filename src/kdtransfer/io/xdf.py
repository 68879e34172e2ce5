"""Read a LabRecorder ``.xdf`` recording (EMG, fingertip and mat streams) into a session.

``load_xdf(path, streams=...)`` reads the file with pyxdf (the ``xdf`` extra) and builds a
:class:`~kdtransfer.datasets.session.Demonstration`:

* **Streams**, each found by LSL *type* or *name* (``streams`` maps a role to it; defaults in
  :data:`DEFAULT_STREAMS`):

  - ``emg`` — d channels of raw EMG (any numeric format, any units; the Myo pair: 16 channels,
    int8 counts, 200 Hz). Its rate is the stream's ``nominal_srate`` (must be > 0). Channel
    names come from the stream's ``<desc><channels><channel><label>`` when present.
  - ``fingertip`` — 3 channels (x, y, z in m, camera frame) or 4 (plus a confidence 0/1/2;
    2 is assumed when absent); NaN samples are lost frames.
  - ``mat`` — rows × columns cells per sample (default 16 × 10 = 160 channels, row-major:
    channel ``i · columns + j`` is cell (i, j)), newtons per cell.
  - ``markers`` (optional) — a string stream whose samples ``"trial_start:<label>"`` and
    ``"trial_end"`` delimit the trials (a sample belongs to a trial when start ≤ t ≤ end);
    without it the span that every stream covers is one trial labelled ``"recording"``.

* **Clock.** pyxdf puts every stream on the recorder's clock with the recorded clock offsets
  (``synchronize_clocks``) and, with ``dejitter=True`` (default), replaces each stream's time
  stamps by a least-squares linear fit per segment (``dejitter_timestamps``): that is the only
  change to the data, of the size of the stamps' jitter. Each trial's stamps are then counted
  from its ``trial_start`` marker (s). ``dejitter=False`` keeps the recorded stamps exactly.

* **Errors** (:class:`XdfFormatError`, a ``SessionFormatError``) name the file and the role:
  a role that no stream or more than one stream matches (with the streams the file has), a
  wrong channel count, a zero or missing rate, an EMG stream with non-finite samples, markers
  that do not pair up, a trial in which a stream has fewer than 2 samples.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from kdtransfer.datasets.session import MAT_SHAPE, Demonstration, Trial
from kdtransfer.exceptions import KdTransferError, SessionFormatError

DEFAULT_STREAMS: dict[str, str | None] = {
    "emg": "EMG",
    "fingertip": "Fingertip",
    "mat": "Mat",
    "markers": "Markers",
}
TRIAL_START = "trial_start"
TRIAL_END = "trial_end"
INSTALL_HINT = "pip install 'kdtransfer[xdf]' (or: pip install pyxdf)"


class XdfFormatError(SessionFormatError):
    """An XDF recording lacks a stream, or a stream does not have the expected shape."""


class XdfUnavailableError(KdTransferError, RuntimeError):
    """pyxdf is not installed."""


def load_xdf(
    path: str | Path,
    streams: Mapping[str, str | None] | None = None,
    *,
    mat_shape: tuple[int, int] = MAT_SHAPE,
    dejitter: bool = True,
    synchronize_clocks: bool = True,
) -> Demonstration:
    """A Demonstration from a LabRecorder ``.xdf`` file (module docstring for the rules).

    Args:
        path: the ``.xdf`` (or ``.xdfz``) file.
        streams: role → LSL stream type or name, overriding :data:`DEFAULT_STREAMS`; a role
            set to None is not looked for (only ``markers`` is optional).
        mat_shape: (rows, columns) of the mat's cells.
        dejitter, synchronize_clocks: passed to pyxdf (``dejitter_timestamps``).
    """
    try:
        import pyxdf
    except ImportError as exc:
        raise XdfUnavailableError(f"reading .xdf needs pyxdf: {INSTALL_HINT}") from exc
    p = Path(path)
    if not p.is_file():
        raise XdfFormatError(f"{p}: no such XDF file")
    roles = dict(DEFAULT_STREAMS)
    roles.update(streams or {})
    unknown = set(roles) - set(DEFAULT_STREAMS)
    if unknown:
        raise XdfFormatError(
            f"streams has unknown roles {sorted(unknown)}; valid: {sorted(DEFAULT_STREAMS)}"
        )
    try:
        found, _ = pyxdf.load_xdf(
            str(p), synchronize_clocks=synchronize_clocks, dejitter_timestamps=dejitter
        )
    except (OSError, ValueError, KeyError, EOFError) as exc:
        raise XdfFormatError(f"{p}: not a readable XDF file ({exc})") from None
    pick = {role: _find(p, found, role, want) for role, want in roles.items()}
    emg, finger, mat = pick["emg"], pick["fingertip"], pick["mat"]
    for role in ("emg", "fingertip", "mat"):
        if pick[role] is None:
            raise XdfFormatError(f"{p}: the {role!r} stream is required (streams[{role!r}])")
    rows, cols = mat_shape
    _check_channels(p, "fingertip", finger, (3, 4))
    _check_channels(p, "mat", mat, (rows * cols,))
    rates = {r: _rate(p, r, pick[r]) for r in ("emg", "fingertip", "mat")}
    emg_x = np.asarray(emg["time_series"], dtype=float)
    if emg_x.ndim != 2 or emg_x.shape[1] < 1:
        raise XdfFormatError(f"{p}: the 'emg' stream has no numeric channels")
    if not np.all(np.isfinite(emg_x)):
        i, ch = np.argwhere(~np.isfinite(emg_x))[0]
        raise XdfFormatError(f"{p}: 'emg' stream sample {i}, channel {ch} is not finite")
    spans = _trial_spans(p, pick["markers"], [emg, finger, mat])
    trials = [_trial(p, label, t0, t1, emg, finger, mat, mat_shape) for label, t0, t1 in spans]
    names = _labels(emg) or [f"emg{i + 1}" for i in range(emg_x.shape[1])]
    return Demonstration(
        trials=trials,
        emg_rate=rates["emg"],
        mat_rate=rates["mat"],
        camera_rate=rates["fingertip"],
        channel_names=names,
        meta={
            "source": str(p),
            "format": "xdf",
            "streams": {r: _info(s, "name") for r, s in pick.items() if s is not None},
            "emg_units": _units(emg),
            "dejittered": bool(dejitter),
        },
    )


def _info(stream: dict[str, Any], key: str) -> str:
    value = stream["info"].get(key, [""])
    return str(value[0] if isinstance(value, list) and value else value)


def _find(path: Path, found: list[dict[str, Any]], role: str, want: str | None) -> Any:
    if want is None:
        return None
    hits = [s for s in found if want in (_info(s, "type"), _info(s, "name"))]
    if len(hits) == 1:
        return hits[0]
    have = ", ".join(f"{_info(s, 'name')!r} (type {_info(s, 'type')!r})" for s in found)
    if not hits:
        if role == "markers" and want == DEFAULT_STREAMS["markers"]:
            return None  # optional: one trial
        raise XdfFormatError(
            f"{path}: no stream of type or name {want!r} for {role!r}; the file has: "
            f"{have or 'no streams'}"
        )
    raise XdfFormatError(
        f"{path}: {len(hits)} streams match {want!r} for {role!r} ({have}); pass the stream's "
        f"name, streams={{{role!r}: NAME}}"
    )


def _check_channels(path: Path, role: str, stream: dict[str, Any], valid: tuple[int, ...]):
    n = int(_info(stream, "channel_count") or 0)
    if n not in valid:
        raise XdfFormatError(
            f"{path}: the {role!r} stream {_info(stream, 'name')!r} has {n} channels; expected "
            + " or ".join(str(v) for v in valid)
        )


def _rate(path: Path, role: str, stream: dict[str, Any]) -> float:
    try:
        rate = float(_info(stream, "nominal_srate"))
    except ValueError:
        rate = 0.0
    if not np.isfinite(rate) or rate <= 0:
        raise XdfFormatError(
            f"{path}: the {role!r} stream {_info(stream, 'name')!r} has nominal_srate "
            f"{_info(stream, 'nominal_srate')!r}; a regular stream with a rate > 0 Hz is needed"
        )
    return rate


def _channels_desc(stream: dict[str, Any]) -> list[dict[str, Any]]:
    desc = stream["info"].get("desc")
    try:
        return list(desc[0]["channels"][0]["channel"])
    except (TypeError, KeyError, IndexError):
        return []


def _labels(stream: dict[str, Any]) -> list[str]:
    out = []
    for ch in _channels_desc(stream):
        label = ch.get("label", [None])[0] if isinstance(ch, dict) else None
        if not label:
            return []
        out.append(str(label))
    return out if len(out) == int(_info(stream, "channel_count") or 0) else []


def _units(stream: dict[str, Any]) -> str | None:
    units = {str(ch.get("unit", [""])[0]) for ch in _channels_desc(stream) if isinstance(ch, dict)}
    return units.pop() if len(units) == 1 else None


def _trial_spans(
    path: Path, markers: dict[str, Any] | None, data: list[dict[str, Any]]
) -> list[tuple[str, float, float]]:
    if markers is None:
        t0 = max(float(s["time_stamps"][0]) for s in data if len(s["time_stamps"]))
        t1 = min(float(s["time_stamps"][-1]) for s in data if len(s["time_stamps"]))
        return [("recording", t0, t1)]
    spans, open_at, label = [], None, ""
    for value, t in zip(markers["time_series"], markers["time_stamps"], strict=True):
        text = str(value[0] if isinstance(value, (list, tuple, np.ndarray)) else value)
        if text.startswith(TRIAL_START):
            if open_at is not None:
                raise XdfFormatError(f"{path}: marker {text!r} at {t:.3f} s inside a trial")
            open_at, label = float(t), text.partition(":")[2] or "trial"
        elif text == TRIAL_END:
            if open_at is None:
                raise XdfFormatError(f"{path}: marker 'trial_end' at {t:.3f} s without a start")
            spans.append((label, open_at, float(t)))
            open_at = None
    if open_at is not None or not spans:
        raise XdfFormatError(
            f"{path}: the markers stream must pair '{TRIAL_START}:<label>' with "
            f"'{TRIAL_END}'; found {len(spans)} complete trials"
            + (" and one left open" if open_at is not None else "")
        )
    return spans


def _take(path: Path, role: str, stream: dict[str, Any], t0: float, t1: float, label: str):
    t = np.asarray(stream["time_stamps"], dtype=float)
    keep = (t >= t0) & (t <= t1)
    if keep.sum() < 2:
        raise XdfFormatError(
            f"{path}: trial {label!r} ({t0:.3f}-{t1:.3f} s) has {int(keep.sum())} samples of "
            f"the {role!r} stream; at least 2 are needed"
        )
    return t[keep] - t0, np.asarray(stream["time_series"], dtype=float)[keep]


def _trial(
    path: Path,
    label: str,
    t0: float,
    t1: float,
    emg: dict[str, Any],
    finger: dict[str, Any],
    mat: dict[str, Any],
    mat_shape: tuple[int, int],
) -> Trial:
    emg_t, emg_x = _take(path, "emg", emg, t0, t1, label)
    cam_t, cam_x = _take(path, "fingertip", finger, t0, t1, label)
    mat_t, mat_x = _take(path, "mat", mat, t0, t1, label)
    if cam_x.shape[1] == 4:
        conf = np.nan_to_num(cam_x[:, 3], nan=0.0).round().astype(np.int64)
    else:
        conf = np.full(cam_t.size, 2, dtype=np.int64)
    return Trial(
        label=label,
        emg_t=emg_t,
        emg=emg_x.T.copy(),
        mat_t=mat_t,
        mat=mat_x.reshape(mat_t.size, *mat_shape),
        fingertip_t=cam_t,
        fingertip=cam_x[:, :3].T.copy(),
        fingertip_confidence=np.clip(conf, 0, 2),
    )
