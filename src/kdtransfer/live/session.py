"""Live transfer over LSL: a 16-channel EMG stream in, F̂ and the activations out.

Per incoming EMG chunk (d × k raw samples, each with its LSL time stamp):

    e = CausalEnvelope(x) / emg_scale      (the fitted session's per-channel reference)
    c = NNLS(W, e) / synergy_scale         (``OnlineActivation``, the scale of the fit)
    F̂ = ForceCommand(α)(c_F)

computed causally, so feeding the stream in pieces gives exactly the offline causal result on
the same samples. The output stream (type ``"Force"``, float64, the EMG rate) has channels
``force_hat`` (N), ``c1..cn`` and ``stale`` (0/1); every output sample carries the time stamp of
the EMG sample it was computed from, so a consumer can measure latency against
``pylsl.local_clock()``.

An optional fingertip stream (type ``"Fingertip"``, 3 channels camera-frame xyz in m, or 4 with
a confidence 0/1/2 last) goes through the online ``FingertipFilter`` and the fitted surface
calibration to a ``"Position"`` stream with ``x``, ``y`` (m, surface frame) and ``stale``.

Checks (``kdtransfer.live.checks.LiveChecks``): the first ``LiveConfig.donning_s`` seconds of
EMG are checked for a re-donned armband (circular electrode rotation, found on W and applied to
every later sample; F̂ is held at 0 when no rotation fits), then the drift monitor (VAF on W,
force-synergy channel gain) runs on the rest; problems are raised as ``LiveWarning`` and kept
in ``LiveReport.checks`` / ``events`` / ``flags``.

Stream loss: when no EMG arrives for ``stale_after`` s the output repeats the last value with
``stale = 1`` (every ``heartbeat`` s); after ``stop_after`` s it sends one last sample with
F̂ = 0 and ``stale = 1`` and then publishes nothing until the EMG returns (the causal envelope
then restarts from empty, as after a reset). Nothing is published before the first EMG sample.
"""

from __future__ import annotations

import math
import threading
import uuid
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kdtransfer.exceptions import ParameterError
from kdtransfer.live.checks import DONNING_S, LiveChecks
from kdtransfer.live.lsl import StreamNotFoundError, describe_channels, load_pylsl, resolve_one
from kdtransfer.pipeline import KinodynamicTransfer
from kdtransfer.tracking import FingertipFilter

MAX_CHUNK = 512  # samples pulled at once


@dataclass(frozen=True)
class LiveConfig:
    """Stream names and timing of live mode (times in s).

    Attributes:
        emg_type: LSL type of the EMG stream; ``emg_name`` selects by name instead.
        fingertip_type: LSL type of the optional fingertip stream (None: do not look for one).
        output_name: name of the force outlet (the position outlet adds ``"-position"``).
        stale_after: silence after which the output is marked stale.
        stop_after: silence after which force publishing stops (>= stale_after).
        heartbeat: period of the stale samples.
        resolve_timeout: how long to wait for the EMG stream at start.
        fingertip_timeout: how long to look for the fingertip stream at start.
        poll: longest wait for new EMG samples per loop iteration.
        donning_s: seconds of EMG for the re-donning check (None: no check).
        monitor: run the drift monitor after the check.
    """

    emg_type: str = "EMG"
    emg_name: str | None = None
    fingertip_type: str | None = "Fingertip"
    output_name: str = "kdtransfer"
    stale_after: float = 0.25
    stop_after: float = 1.0
    heartbeat: float = 0.05
    resolve_timeout: float = 10.0
    fingertip_timeout: float = 0.5
    poll: float = 0.01
    donning_s: float | None = DONNING_S
    monitor: bool = True

    def validate(self) -> None:
        for name in ("stale_after", "stop_after", "heartbeat", "resolve_timeout", "poll"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"LiveConfig.{name} must be a finite time > 0 s, got {v!r}")
        d = self.donning_s
        if d is not None and not (math.isfinite(d) and d > 0):
            raise ParameterError(f"LiveConfig.donning_s must be None or a time > 0 s, got {d!r}")
        if self.stop_after < self.stale_after:
            raise ParameterError("LiveConfig.stop_after must be >= stale_after")


@dataclass
class LiveReport:
    """What a live run did; latencies are EMG time stamp → F̂ published, in ms."""

    samples_in: int = 0
    samples_out: int = 0
    stale_samples: int = 0
    stale_events: int = 0
    stops: int = 0
    fingertip_in: int = 0
    position_out: int = 0
    duration: float = 0.0
    latencies_ms: list[float] = field(default_factory=list, repr=False)
    stream: str = ""
    checks: str = ""
    events: list[tuple[float, str]] = field(default_factory=list)
    flags: dict[str, float] = field(default_factory=dict)

    def latency_stats(self) -> dict[str, float]:
        lat = np.asarray(self.latencies_ms, dtype=float)
        if lat.size == 0:
            return {"n": 0, "median": math.nan, "p95": math.nan, "max": math.nan}
        return {
            "n": int(lat.size),
            "median": float(np.median(lat)),
            "p95": float(np.percentile(lat, 95)),
            "max": float(lat.max()),
        }

    def summary(self) -> str:
        s = self.latency_stats()
        return (
            f"live: {self.samples_in} EMG samples in, {self.samples_out} F̂ samples out "
            f"({self.stale_samples} stale, {self.stale_events} stale events, {self.stops} stops), "
            f"{self.fingertip_in} fingertip frames → {self.position_out} positions, "
            f"{self.duration:.2f} s; latency EMG stamp → F̂ out: median {s['median']:.3f} ms, "
            f"p95 {s['p95']:.3f} ms, max {s['max']:.3f} ms"
            + (f"\n{self.checks}" if self.checks else "")
        )


class LiveTransfer:
    """Run a fitted (or loaded) :class:`KinodynamicTransfer` on live LSL streams."""

    def __init__(self, model: KinodynamicTransfer, config: LiveConfig | None = None) -> None:
        if not hasattr(model, "components_"):
            raise ParameterError("LiveTransfer needs a fitted or loaded KinodynamicTransfer")
        self.model = model
        self.config = config or LiveConfig()
        self.config.validate()
        self._stop = threading.Event()
        self.ready = threading.Event()  # set once the outlets exist

    def stop(self) -> None:
        """Ask a running :meth:`run` to return (thread-safe)."""
        self._stop.set()

    # ------------------------------------------------------------------ set-up
    def _open_emg(self, lsl):
        cfg, model = self.config, self.model
        prop, value = ("name", cfg.emg_name) if cfg.emg_name else ("type", cfg.emg_type)
        info = resolve_one(lsl, prop, value, cfg.resolve_timeout)
        if info is None:
            raise StreamNotFoundError(
                f"no LSL stream with {prop} {value!r} found within {cfg.resolve_timeout:g} s"
            )
        d = model.components_.shape[0]
        if info.channel_count() != d:
            raise StreamNotFoundError(
                f"EMG stream {info.name()!r} has {info.channel_count()} channels; the model "
                f"needs {d}"
            )
        rate = info.nominal_srate()
        if not (rate > 0 and abs(rate - model.emg_rate_) <= 0.01 * model.emg_rate_):
            raise StreamNotFoundError(
                f"EMG stream {info.name()!r} runs at {rate:g} Hz; the model was fitted at "
                f"{model.emg_rate_:g} Hz"
            )
        inlet = lsl.StreamInlet(info, max_buflen=30, recover=True)
        inlet.open_stream(cfg.resolve_timeout)
        return info, inlet

    def _force_outlet(self, lsl, info):
        n = self.model.n_synergies_
        out = lsl.StreamInfo(
            self.config.output_name,
            "Force",
            n + 2,
            info.nominal_srate(),
            lsl.cf_double64,
            f"{self.config.output_name}-{uuid.uuid4().hex[:8]}",
        )
        describe_channels(
            out,
            ["force_hat", *[f"c{i + 1}" for i in range(n)], "stale"],
            ["N", *["a.u."] * n, "bool"],
        )
        return lsl.StreamOutlet(out)

    def _open_fingertip(self, lsl):
        cfg = self.config
        if cfg.fingertip_type is None:
            return None
        info = resolve_one(lsl, "type", cfg.fingertip_type, cfg.fingertip_timeout)
        if info is None:
            return None
        if info.channel_count() not in (3, 4):
            raise StreamNotFoundError(
                f"fingertip stream {info.name()!r} must have 3 (xyz, m) or 4 (xyz, confidence) "
                f"channels, got {info.channel_count()}"
            )
        inlet = lsl.StreamInlet(info, max_buflen=30, recover=True)
        inlet.open_stream(cfg.fingertip_timeout)
        pos = lsl.StreamInfo(
            f"{cfg.output_name}-position",
            "Position",
            3,
            info.nominal_srate(),
            lsl.cf_double64,
            f"{cfg.output_name}-position-{uuid.uuid4().hex[:8]}",
        )
        describe_channels(pos, ["x", "y", "stale"], ["m", "m", "bool"])
        return inlet, lsl.StreamOutlet(pos), FingertipFilter(**(self.model.filter_params or {}))

    # ------------------------------------------------------------------ loop
    def run(self, duration: float | None = None, max_samples: int | None = None) -> LiveReport:
        """Process streams until ``duration`` s, ``max_samples`` EMG samples or :meth:`stop`."""
        if duration is not None and not (math.isfinite(duration) and duration > 0):
            raise ParameterError(f"duration must be a finite time > 0 s, got {duration!r}")
        if max_samples is not None and int(max_samples) < 1:
            raise ParameterError(f"max_samples must be >= 1, got {max_samples!r}")
        lsl = load_pylsl()
        cfg, model = self.config, self.model
        info, inlet = self._open_emg(lsl)
        outlet = self._force_outlet(lsl, info)
        finger = self._open_fingertip(lsl)
        offset = inlet.time_correction(cfg.resolve_timeout)  # blocks ~0.5 s the first time
        self.ready.set()
        online = model.online_activation()
        checks = LiveChecks(model, donning_s=cfg.donning_s, monitor=cfg.monitor)
        scale = model.synergy_scale_[:, None]
        k_f, command = model.force_command_, model.force_synergy_
        n = model.n_synergies_
        rep = LiveReport(stream=info.name())
        clock = lsl.local_clock
        t0 = clock()
        # "waiting" (no data yet, or force stopped), "live", "stale"
        last_data, last_beat, state = t0, t0, "waiting"
        last = np.zeros(n + 2)
        while not self._stop.is_set():
            now = clock()
            if duration is not None and now - t0 >= duration:
                break
            if max_samples is not None and rep.samples_in >= max_samples:
                break
            limit = (
                MAX_CHUNK if max_samples is None else min(MAX_CHUNK, max_samples - rep.samples_in)
            )
            chunk, stamps = self._pull(inlet, limit)
            if stamps:
                if state == "waiting" and rep.samples_in:
                    online.reset()  # the stream came back after a stop: start afresh
                x = np.asarray(chunk, dtype=float).T
                if checks.feed(x):  # a rotation was found: restart on the new channel order
                    online.reset()
                c = online.process_raw(x[checks.order]) / scale
                out = np.empty((len(stamps), n + 2))
                out[:, 0] = 0.0 if checks.hold else k_f(c[command])
                out[:, 1 : n + 1] = c.T
                out[:, n + 1] = 0.0
                outlet.push_chunk(out, list(stamps))
                done = clock()
                rep.latencies_ms.extend((1e3 * (done - (np.asarray(stamps) + offset))).tolist())
                rep.samples_in += len(stamps)
                rep.samples_out += len(stamps)
                last, last_data, state = out[-1].copy(), done, "live"
            else:
                gap = now - last_data
                if state == "live" and gap > cfg.stale_after:
                    state, last_beat = "stale", -math.inf
                    rep.stale_events += 1
                if state == "stale" and gap > cfg.stop_after:
                    final = last.copy()
                    final[0], final[n + 1] = 0.0, 1.0
                    outlet.push_sample(final.tolist(), now)
                    rep.stale_samples += 1
                    rep.stops += 1
                    state = "waiting"
                elif state == "stale" and now - last_beat >= cfg.heartbeat:
                    beat = last.copy()
                    beat[n + 1] = 1.0
                    outlet.push_sample(beat.tolist(), now)
                    rep.stale_samples += 1
                    last_beat = now
            if finger is not None:
                self._fingertip(finger, rep)
        rep.duration = clock() - t0
        rep.checks, rep.events, rep.flags = checks.summary(), checks.events, dict(checks.flags)
        return rep

    def _pull(self, inlet, limit: int) -> tuple[Any, list[float]]:
        """Wait up to ``poll`` s for one sample, then take what else is there (≤ limit)."""
        sample, stamp = inlet.pull_sample(timeout=self.config.poll)
        if stamp is None:
            return [], []
        chunk, stamps = [sample], [stamp]
        if limit > 1:
            more, more_t = inlet.pull_chunk(timeout=0.0, max_samples=limit - 1)
            chunk.extend(more)
            stamps.extend(more_t)
        return chunk, stamps

    def _fingertip(self, finger, rep: LiveReport) -> None:
        inlet, outlet, flt = finger
        chunk, stamps = inlet.pull_chunk(timeout=0.0)
        cal = self.model.calibration_
        for row, t in zip(chunk, stamps, strict=True):
            rep.fingertip_in += 1
            conf = int(row[3]) if len(row) > 3 else 2
            try:
                step = flt.step(t, row[:3], conf if conf in (0, 1, 2) else 0)
            except ParameterError:  # time went backwards: a restarted stream
                flt.reset()
                continue
            if not step.valid:
                continue
            xy = cal.to_drawing(step.position.reshape(3, 1), check=False)[0]
            outlet.push_sample([float(xy[0]), float(xy[1]), float(step.stale)], t)
            rep.position_out += 1
