"""The logs of a run: everything the figures, table and report need, on disk as NPZ + JSON.

A run folder (``kdtransfer demo --out DIR``) holds::

    logs/run.json                 run metadata (α values, variants, timings, controller settings)
    logs/demonstration.npz        the fit: M, W, Ĉ, VAF curve, F_h and F̂ on the aligned clock
    logs/<variant>/trial_NN.npz   one simulated trial: reference, robot traces, mat F_r, metrics
    logs/summary_<variant>.csv    the per-trial table

Every ``.npz`` carries a ``meta`` entry (UTF-8 JSON as uint8) with ``format`` and ``version``;
files are never unpickled and are written atomically. ``kdtransfer report DIR`` rebuilds the
figures and the report from these files alone.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from kdtransfer.exceptions import SessionFormatError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.io.atomic import atomic_file

LOG_FORMAT = "kdtransfer.runlog"
LOG_VERSION = 1


class LogFormatError(SessionFormatError):
    """A run folder or one of its log files is missing, corrupt or of an unknown version."""


def write_npz(path: Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> None:
    """Write arrays and a JSON ``meta`` entry to ``path`` atomically."""
    head = {"format": LOG_FORMAT, "version": LOG_VERSION, **meta}
    entries: dict[str, np.ndarray] = {
        "meta": np.frombuffer(json.dumps(head).encode("utf-8"), dtype=np.uint8)
    }
    entries.update({k: np.asarray(v) for k, v in arrays.items()})
    with atomic_file(Path(path), True) as tmp, open(tmp, "wb") as fh:
        np.savez_compressed(fh, **entries)  # type: ignore[arg-type]


def read_npz(path: Path, kind: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a file written by :func:`write_npz`; checks format, version and ``kind``."""
    path = Path(path)
    if not path.is_file():
        raise LogFormatError(f"{path}: no such log file")
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: np.asarray(npz[k]) for k in npz.files}
        meta = json.loads(arrays.pop("meta").tobytes().decode("utf-8"))
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise LogFormatError(f"{path}: not a kdtransfer log file ({exc!r})") from None
    if not isinstance(meta, dict) or meta.get("format") != LOG_FORMAT:
        raise LogFormatError(f"{path}: not a {LOG_FORMAT} file")
    if meta.get("version") != LOG_VERSION:
        raise LogFormatError(
            f"{path}: log version {meta.get('version')!r} is not supported (this kdtransfer "
            f"reads version {LOG_VERSION})"
        )
    if meta.get("kind") != kind:
        raise LogFormatError(f"{path}: holds a {meta.get('kind')!r} log, expected {kind!r}")
    return arrays, meta


def _split(obj: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Dataclass → (array fields, JSON fields)."""
    arrays, meta = {}, {}
    for f in fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, np.ndarray):
            arrays[f.name] = value
        else:
            meta[f.name] = value
    return arrays, meta


def _build(cls: type, path: Path, arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> Any:
    kwargs = {}
    for f in fields(cls):
        if f.name in arrays:
            kwargs[f.name] = arrays[f.name]
        elif f.name in meta:
            kwargs[f.name] = meta[f.name]
        else:
            raise LogFormatError(f"{path}: entry {f.name!r} is missing")
    return cls(**kwargs)


@dataclass
class DemonstrationLog:
    """The fit on the demonstration (aligned clock, K samples, trials concatenated).

    Attributes:
        M: EMG envelopes (16, K), normalised per channel.  components: W (16, n), unit columns.
        activations: Ĉ (n, K), scaled as the transfer's ``activation_scaling``.
        vaf_curve: VAF for n = 1..len; ``n_synergies``, ``force_synergy`` the choices made.
        t: time within its trial, s (K,); ``boundaries`` (n_trials + 1,) trial offsets.
        force: F_h, N (K,); ``force_hat``: F̂ = α ĉ_F at ``alpha`` (K,).
        alpha: the gain of ``force_hat``; ``alpha_calibrated`` the least-squares α and
            ``calibration`` its fit statistics (r, r2, rmse).
        labels, channel_names: per trial / per channel; ``session`` a description.
    """

    M: FloatArray
    components: FloatArray
    activations: FloatArray
    vaf_curve: FloatArray
    t: FloatArray
    boundaries: NDArray[np.int64]
    force: FloatArray
    force_hat: FloatArray
    n_synergies: int
    force_synergy: int
    alpha: float
    alpha_calibrated: float
    calibration: dict[str, float]
    labels: list[str]
    channel_names: list[str]
    session: str

    def trial_slice(self, j: int) -> slice:
        return slice(int(self.boundaries[j]), int(self.boundaries[j + 1]))

    def save(self, path: Path) -> None:
        arrays, meta = _split(self)
        write_npz(path, arrays, {"kind": "demonstration", **meta})

    @classmethod
    def load(cls, path: Path) -> DemonstrationLog:
        arrays, meta = read_npz(path, "demonstration")
        return _build(cls, path, arrays, meta)


@dataclass
class TrialLog:
    """One simulated trial of one variant (α).

    Human side (trial clock, s): ``human_t``/``human_force``/``human_force_hat`` on the aligned
    clock (F_h, F̂ in N); ``human_path_t``/``human_path`` the calibrated fingertip xy (m).
    Reference: ``ref_t``, ``ref_p`` (m), ``ref_force`` (N), ``ref_human_t`` (human time of each
    reference sample). Robot (simulation clock, s, one row a 1 ms tick): ``t``,
    ``contact_force`` (true normal force, N), ``setpoint_force`` (N), ``tip_xy`` (m, nominal
    surface frame), ``ref_clock`` (reference time sampled), ``status``/``phase`` codes into
    ``status_names``/``phase_names`` (−1: none); mat frames ``mat_t``, ``mat_sum`` (F_r, N).
    """

    index: int
    label: str
    variant: str
    alpha: float
    human_t: FloatArray
    human_force: FloatArray
    human_force_hat: FloatArray
    human_path_t: FloatArray
    human_path: FloatArray
    ref_t: FloatArray
    ref_p: FloatArray
    ref_force: FloatArray
    ref_human_t: FloatArray
    t: FloatArray
    contact_force: FloatArray
    setpoint_force: FloatArray
    tip_xy: FloatArray
    ref_clock: FloatArray
    status: NDArray[np.int8]
    phase: NDArray[np.int8]
    ctrl_tick: NDArray[np.bool_]
    mat_t: FloatArray
    mat_sum: FloatArray
    stroke_start: float
    stroke_end: float
    metrics: dict[str, float]
    status_names: list[str]
    phase_names: list[str]
    wall_time: float
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def stroke_mask(self) -> NDArray[np.bool_]:
        """Ticks of the stroke (``stroke_start <= t <= stroke_end``)."""
        end = self.stroke_end if np.isfinite(self.stroke_end) else np.inf
        return (self.t >= self.stroke_start) & (self.t <= end)

    @property
    def mat_stroke_mask(self) -> NDArray[np.bool_]:
        end = self.stroke_end if np.isfinite(self.stroke_end) else np.inf
        return (self.mat_t >= self.stroke_start) & (self.mat_t <= end)

    def human_time_of(self, t_sim: FloatArray) -> FloatArray:
        """Human (demonstration) time of simulation times, through the reference clock and the
        retiming warp (NaN before the stroke starts)."""
        k = np.clip(
            np.round(np.asarray(t_sim) / (self.t[1] - self.t[0])).astype(int), 0, len(self.t) - 1
        )
        out = np.interp(self.ref_clock[k], self.ref_t, self.ref_human_t)
        return np.where(np.asarray(t_sim) >= self.stroke_start, out, np.nan)

    def save(self, path: Path) -> None:
        arrays, meta = _split(self)
        write_npz(path, arrays, {"kind": "trial", **meta})

    @classmethod
    def load(cls, path: Path) -> TrialLog:
        arrays, meta = read_npz(path, "trial")
        return _build(cls, path, arrays, meta)


@dataclass
class RunLog:
    """A whole run: the fit, the simulated trials per variant and the run metadata."""

    demonstration: DemonstrationLog
    trials: dict[str, list[TrialLog]]
    meta: dict[str, Any]

    def save(self, out: Path) -> Path:
        """Write under ``out/logs``; returns that folder."""
        logs = Path(out) / "logs"
        logs.mkdir(parents=True, exist_ok=True)
        self.demonstration.save(logs / "demonstration.npz")
        for variant, trials in self.trials.items():
            (logs / variant).mkdir(exist_ok=True)
            for tr in trials:
                tr.save(logs / variant / f"trial_{tr.index + 1:02d}.npz")
        meta = {
            **self.meta,
            "variants": {v: [t.index for t in ts] for v, ts in self.trials.items()},
        }
        with atomic_file(logs / "run.json", True) as tmp:
            tmp.write_text(
                json.dumps({"format": LOG_FORMAT, "version": LOG_VERSION, **meta}, indent=2)
            )
        return logs

    @classmethod
    def load(cls, out: Path) -> RunLog:
        """Read a run folder written by :meth:`save` (``out`` or ``out/logs``)."""
        out = Path(out)
        if not out.is_dir():
            raise LogFormatError(f"{out}: no such run folder")
        logs = out / "logs" if (out / "logs").is_dir() else out
        run_json = logs / "run.json"
        if not run_json.is_file():
            raise LogFormatError(
                f"{out}: not a run folder (no logs/run.json); run `kdtransfer demo`"
            )
        try:
            meta = json.loads(run_json.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise LogFormatError(f"{run_json}: corrupt run metadata ({exc})") from None
        if not isinstance(meta, dict) or meta.get("format") != LOG_FORMAT:
            raise LogFormatError(f"{run_json}: not a {LOG_FORMAT} file")
        if meta.get("version") != LOG_VERSION:
            raise LogFormatError(
                f"{run_json}: log version {meta.get('version')!r} is not supported"
            )
        demo = DemonstrationLog.load(logs / "demonstration.npz")
        variants = meta.get("variants")
        if not isinstance(variants, dict):
            raise LogFormatError(f"{run_json}: 'variants' is missing")
        trials = {
            v: [TrialLog.load(logs / v / f"trial_{int(j) + 1:02d}.npz") for j in idx]
            for v, idx in variants.items()
        }
        return cls(demonstration=demo, trials=trials, meta=meta)
