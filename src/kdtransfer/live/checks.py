"""Live checks of the EMG stream against the fitted synergies: re-donning, then drift.

:class:`LiveChecks` takes the raw EMG chunks of a live stream (d × k, as recorded) and runs,
without any hardware dependence (it is fed arrays; ``LiveTransfer`` feeds it from LSL):

1. **Donning check** (first ``donning_s`` seconds). The causal envelope in raw units is
   buffered (at most ``BUFFER_RATE`` samples a second); once ``donning_s`` s are in,
   ``kd.synergy.find_rotation`` picks the circular electrode rotation of each 8-channel
   armband with the highest VAF on W, with the floor of
   :func:`kdtransfer.pipeline.recalibration.donning_floor` (the fitted session's own VAF
   at n less 0.04). Status ``"checking"`` until then; ``"ok"`` (as recorded) or
   ``"rotated"`` (``order`` then maps the recorded channels to the demonstration's, and
   ``feed`` returns True once so that the caller restarts its envelope on the new order); or
   ``"refused"`` when no rotation fits: the force command must then be held at 0 (``hold``).
   Models whose channels are not whole armbands skip the check (status ``"ok"``).
2. **Monitor** (afterwards): the normalised envelopes in the demonstration's channel order
   go to ``kd.synergy.SessionMonitor`` (VAF floor ``"low_vaf"``, force-synergy channel gain
   ``"gain_drift"``, see its laws). A flag is raised once, with a :class:`LiveWarning`
   naming it and the stream time, and kept in ``flags``.

F̂ during the check window is computed on the channels as recorded; ``LiveTransfer`` marks
it with the status. Every status change is appended to ``events`` as (stream time s, text);
the donning decision's time is the first sample of the chunk from which ``order`` applies
(the caller restarts its envelope there), a flag's the end of the chunk that raised it.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kdtransfer.emg.streaming import CausalEnvelope
from kdtransfer.exceptions import ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.pipeline import recalibration
from kdtransfer.synergy import DonningError, RotationReport, SessionMonitor, find_rotation
from kdtransfer.synergy.donning import ARMBAND_SIZE

BUFFER_RATE = 50.0  # envelope samples a second kept for the donning check
DONNING_S = 5.0


class LiveWarning(UserWarning):
    """A live check found a problem (rotation refused, low VAF, gain drift)."""


class LiveChecks:
    """Donning check on the first seconds of a stream, then the drift monitor (module doc).

    Args:
        model: a fitted or loaded ``KinodynamicTransfer``.
        fs: the raw EMG rate, Hz (default: the model's ``emg_rate_``).
        donning_s: seconds of stream used for the donning check (> 0); None skips it.
        monitor: run the :class:`~kdtransfer.synergy.SessionMonitor` after the check
            (watching the force synergy); extra keyword arguments go to it.
    """

    def __init__(
        self,
        model: Any,
        *,
        fs: float | None = None,
        donning_s: float | None = DONNING_S,
        monitor: bool = True,
        **monitor_options: Any,
    ) -> None:
        if not hasattr(model, "components_"):
            raise ParameterError("LiveChecks needs a fitted or loaded KinodynamicTransfer")
        if donning_s is not None and not (np.isfinite(donning_s) and donning_s > 0):
            raise ParameterError(f"donning_s must be None or a time > 0 s, got {donning_s!r}")
        self.model = model
        self.fs = float(model.emg_rate_ if fs is None else fs)
        d = model.components_.shape[0]
        self._env = CausalEnvelope(d, self.fs, model.window_s, scale=None)
        self._stride = max(1, int(np.ceil(self.fs / BUFFER_RATE)))
        self._need = 0 if donning_s is None else max(2, round(donning_s * self.fs / self._stride))
        self._chunks: list[FloatArray] = []
        self._kept = 0
        self._seen = 0
        self.order: NDArray[np.int64] = np.arange(d)
        self.donning: RotationReport | None = None
        self.donning_error: str | None = None
        self.events: list[tuple[float, str]] = []
        self.flags: dict[str, float] = {}
        self.monitor = (
            SessionMonitor(
                model.components_, fs=self.fs, watch=model.force_synergy_, **monitor_options
            )
            if monitor
            else None
        )
        checking = donning_s is not None and d % ARMBAND_SIZE == 0
        self.status = "checking" if checking else "ok"
        if not checking:
            self._need = 0

    @property
    def hold(self) -> bool:
        """True when the force command must be held at 0 (no rotation fits the stream)."""
        return self.status == "refused"

    def feed(self, raw: ArrayLike) -> bool:
        """Take the next raw EMG samples (d, k), channels as recorded; returns True when the
        channel order has just changed (restart the envelope and apply ``order``)."""
        x = np.asarray(raw, dtype=float)
        d = self.order.size
        if x.ndim != 2 or x.shape[0] != d:
            raise ShapeError(f"raw EMG must be ({d}, k), got shape {x.shape}")
        env = self._env.process(x)
        first = (-self._seen) % self._stride
        self._seen += x.shape[1]
        t = self._seen / self.fs
        changed = False
        if self.status == "checking":
            kept = env[:, first :: self._stride]
            self._chunks.append(kept)
            self._kept += kept.shape[1]
            if self._kept >= self._need:
                # the new order applies from this chunk's first sample on
                t_from = (self._seen - x.shape[1]) / self.fs
                changed = self._decide(np.concatenate(self._chunks, axis=1), t_from)
                self._chunks = []
        elif self.status != "refused" and self.monitor is not None:
            self._watch(env, t)
        return changed

    def _decide(self, m_raw: FloatArray, t: float) -> bool:
        model = self.model
        try:
            rep = find_rotation(
                model.components_,
                m_raw,
                model.emg_scale_,
                min_vaf=recalibration.donning_floor(model),
            )
        except DonningError as exc:
            self.status, self.donning_error = "refused", str(exc)
            self._event(t, f"donning refused: {exc}; F̂ held at 0", warn=True)
            return False
        self.donning = rep
        self.order = np.asarray(rep.order, dtype=np.int64)
        self.status = "rotated" if rep.rotated else "ok"
        self._event(t, rep.summary(), warn=rep.rotated or rep.ambiguous)
        return rep.rotated

    def _watch(self, env: FloatArray, t: float) -> None:
        assert self.monitor is not None
        scale = np.asarray(self.model.emg_scale_, dtype=float)[:, None]
        state = self.monitor.update(env[self.order] / scale)
        if state is None:
            return
        for flag in state.flags:
            if flag not in self.flags:
                self.flags[flag] = t
                detail = (
                    f"VAF {state.vaf:.3f} of the last window on W"
                    if flag == "low_vaf"
                    else "force-synergy main channels' gain "
                    f"{state.group_gains[self.model.force_synergy_]:.2f}"
                    if state.group_gains is not None
                    else ""
                )
                self._event(t, f"{flag} at {t:.1f} s ({detail})", warn=True)

    def _event(self, t: float, text: str, *, warn: bool) -> None:
        self.events.append((t, text))
        if warn:
            warnings.warn(f"live check: {text}", LiveWarning, stacklevel=3)

    def summary(self) -> str:
        """One line: donning status and flags."""
        flags = ", ".join(f"{k} at {v:.1f} s" for k, v in self.flags.items()) or "no flags"
        what = self.donning.summary() if self.donning is not None else self.status
        if self.donning_error:
            what = f"refused ({self.donning_error})"
        return f"donning: {what}; monitor: {flags}"
