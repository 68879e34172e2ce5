"""End-to-end latency of live mode over LSL on loopback (issue 8), against a plain relay.

Usage:
    python -m benchmarks.live_latency           # 10 s per configuration
    python -m benchmarks.live_latency --quick   # 2 s per configuration

A synthetic 16-channel EMG outlet (a pilot trial's raw EMG, looped) pushes one sample every
5 ms (200 Hz) stamped with ``pylsl.local_clock()`` at the push. A receiver subscribed to the
output stream records ``local_clock()`` at arrival minus that stamp, per sample. Rows, all
measured in this process one after the other:

1. *relay*: a thread that pulls the EMG like live mode does and republishes each sample
   unchanged in an output of the same width — LSL's own two hops, the baseline;
2. *live*: ``kdtransfer.live.LiveTransfer`` (causal envelope, NNLS, F̂) on the same stream;
3. *compute only*: the per-sample processing of live mode without LSL
   (``OnlineActivation.update_raw`` and the force command), µs.

LSL is confined to this machine (``ResolveScope = machine``, known peer 127.0.0.1) through a
temporary ``$LSLAPICFG``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np

LOOPBACK_CFG = (
    "[ports]\nIPv6 = disable\n[multicast]\nResolveScope = machine\n"
    "[lab]\nKnownPeers = {127.0.0.1}\n[log]\nlevel = -2\n"
)
RATE = 200.0


def _configure_lsl() -> None:
    if "LSLAPICFG" not in os.environ:
        cfg = Path(tempfile.mkdtemp(prefix="kdtransfer-lsl-")) / "lsl_api.cfg"
        cfg.write_text(LOOPBACK_CFG)
        os.environ["LSLAPICFG"] = str(cfg)


class Relay:
    """Pull EMG as live mode does and republish every sample unchanged (width n + 2)."""

    def __init__(self, pylsl, emg_type: str, name: str, width: int) -> None:
        self.pylsl, self.emg_type, self.name, self.width = pylsl, emg_type, name, width
        self.ready, self.done = threading.Event(), threading.Event()

    def run(self) -> None:
        lsl = self.pylsl
        info = lsl.resolve_byprop("type", self.emg_type, 1, 10.0)[0]
        inlet = lsl.StreamInlet(info, max_buflen=30)
        inlet.open_stream(10.0)
        out = lsl.StreamOutlet(
            lsl.StreamInfo(self.name, "Force", self.width, RATE, lsl.cf_double64, self.name)
        )
        self.ready.set()
        row = np.zeros(self.width)
        while not self.done.is_set():
            sample, stamp = inlet.pull_sample(timeout=0.01)
            if stamp is None:
                continue
            chunk, stamps = inlet.pull_chunk(timeout=0.0)
            for s, t in zip([sample, *chunk], [stamp, *stamps], strict=True):
                row[0] = s[0]
                out.push_sample(row.tolist(), t)


def _measure(
    pylsl, raw: np.ndarray, seconds: float, emg_type: str, out_name: str, start_system, stop_system
) -> np.ndarray:
    """Stream ``raw`` at 200 Hz for ``seconds``; returns per-sample latencies (ms)."""
    src = pylsl.StreamOutlet(
        pylsl.StreamInfo(f"src-{emg_type}", emg_type, 16, RATE, pylsl.cf_double64, emg_type)
    )
    ready = start_system()
    assert ready.wait(15.0), "system under test did not start"
    found = pylsl.resolve_byprop("name", out_name, 1, 10.0)
    rx = pylsl.StreamInlet(found[0])
    rx.open_stream(10.0)
    while not src.have_consumers():
        time.sleep(0.005)
    lat: list[float] = []
    done = threading.Event()

    def receive() -> None:  # wake on the first sample, then drain: no polling delay
        while not done.is_set():
            sample, stamp = rx.pull_sample(timeout=0.01)
            if stamp is None:
                continue
            chunk, stamps = rx.pull_chunk(timeout=0.0)
            now = pylsl.local_clock()
            for s, t in zip([sample, *chunk], [stamp, *stamps], strict=True):
                if s[-1] == 0.0:  # skip the stale samples sent after the stream ends
                    lat.append(1e3 * (now - t))

    th = threading.Thread(target=receive, daemon=True)
    th.start()
    n = int(seconds * RATE)
    t0 = pylsl.local_clock()
    for k in range(n):
        due = t0 + k / RATE
        delay = due - pylsl.local_clock()
        if delay > 0:
            time.sleep(delay)
        src.push_sample(raw[:, k % raw.shape[1]].tolist(), pylsl.local_clock())
    time.sleep(0.3)
    done.set()
    th.join(5.0)
    stop_system()
    return np.asarray(lat)


def _stats(lat: np.ndarray) -> tuple[int, float, float, float, float]:
    return (
        int(lat.size),
        float(np.median(lat)),
        float(np.percentile(lat, 95)),
        float(np.percentile(lat, 99)),
        float(lat.max()),
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2 s per configuration")
    parser.add_argument("--seconds", type=float, default=None, help="s per configuration")
    parser.add_argument("--model", default=None, help="a fitted model (default: fit the pilot)")
    args = parser.parse_args(list(argv) if argv is not None else None)
    seconds = args.seconds or (2.0 if args.quick else 10.0)
    _configure_lsl()
    import pylsl

    import kdtransfer as kd
    from benchmarks.common import load_average, markdown_table
    from kdtransfer.live import LiveConfig, LiveTransfer

    session = kd.datasets.pilot_session(0)
    if args.model:
        model = kd.KinodynamicTransfer.load(args.model)
    else:
        model = kd.KinodynamicTransfer(n_replicates=2, max_synergies=4, rank_rule="vaf").fit(
            session
        )
    raw = np.concatenate([tr.emg for tr in session.trials[5:7]], axis=1)
    width = model.n_synergies_ + 2
    results: dict[str, np.ndarray] = {}

    tag = uuid.uuid4().hex[:8]
    relay = Relay(pylsl, f"EMG-relay-{tag}", f"relay-{tag}", width)
    relay_thread = threading.Thread(target=relay.run, daemon=True)

    def start_relay():
        relay_thread.start()
        return relay.ready

    def stop_relay():
        relay.done.set()
        relay_thread.join(5.0)

    results["relay (LSL only)"] = _measure(
        pylsl, raw, seconds, f"EMG-relay-{tag}", f"relay-{tag}", start_relay, stop_relay
    )

    live = LiveTransfer(
        model,
        LiveConfig(
            emg_type=f"EMG-live-{tag}",
            fingertip_type=None,
            output_name=f"live-{tag}",
            resolve_timeout=10.0,
        ),
    )
    report = {}
    live_thread = threading.Thread(target=lambda: report.update(r=live.run()), daemon=True)

    def start_live():
        live_thread.start()
        return live.ready

    def stop_live():
        live.stop()
        live_thread.join(5.0)

    results["live (envelope + NNLS + F̂)"] = _measure(
        pylsl, raw, seconds, f"EMG-live-{tag}", f"live-{tag}", start_live, stop_live
    )

    online = model.online_activation()
    cmd, j, scale = model.force_command_, model.force_synergy_, model.synergy_scale_
    reps = min(raw.shape[1], 2000)
    t0 = time.perf_counter()
    for k in range(reps):
        c = online.update_raw(raw[:, k]) / scale
        cmd(c[j])
    compute_us = 1e6 * (time.perf_counter() - t0) / reps

    base = np.median(results["relay (LSL only)"])
    rows = []
    for name, lat in results.items():
        n, med, p95, p99, mx = _stats(lat)
        rows.append(
            [name, n, f"{med:.3f}", f"{p95:.3f}", f"{p99:.3f}", f"{mx:.3f}", f"{med / base:.2f}"]
        )
    rows.append(
        [
            "compute only, per sample (no LSL)",
            reps,
            f"{compute_us / 1e3:.4f}",
            "",
            "",
            "",
            f"{compute_us / 1e3 / base:.3f}",
        ]
    )
    print(
        f"live latency: EMG sample stamped → F̂ received, {seconds:g} s at 200 Hz per row; "
        f"{load_average()}"
    )
    print(
        markdown_table(
            [
                "configuration",
                "samples",
                "median ms",
                "p95 ms",
                "p99 ms",
                "max ms",
                "median / relay",
            ],
            rows,
        )
    )
    if "r" in report:
        s = report["r"].latency_stats()
        print(
            f"live mode's own report (stamp → published): median {s['median']:.3f} ms, "
            f"p95 {s['p95']:.3f} ms over {s['n']} samples"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
