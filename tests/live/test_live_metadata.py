"""The live outlets describe their channels (label, unit) the way LabRecorder stores them."""

from __future__ import annotations

import threading
import uuid

import pytest

import kdtransfer as kd
from kdtransfer.live import LiveConfig, LiveTransfer

pylsl = pytest.importorskip("pylsl")


def _channels(info) -> list[tuple[str, str]]:
    out, ch = [], info.desc().child("channels").child("channel")
    while not ch.empty():
        out.append((ch.child_value("label"), ch.child_value("unit")))
        ch = ch.next_sibling("channel")
    return out


def test_force_outlet_carries_channel_labels_and_units() -> None:
    session = kd.datasets.pilot_session(0)
    model = kd.KinodynamicTransfer(n_replicates=1, max_synergies=3, rank_rule="vaf").fit(session)
    tag = uuid.uuid4().hex[:8]
    src = pylsl.StreamOutlet(
        pylsl.StreamInfo(f"emg-{tag}", f"EMG-{tag}", 16, 200.0, pylsl.cf_double64, tag)
    )
    cfg = LiveConfig(
        emg_type=f"EMG-{tag}", fingertip_type=None, output_name=f"kd-{tag}", resolve_timeout=5.0
    )
    live = LiveTransfer(model, cfg)
    runner = threading.Thread(target=lambda: live.run(duration=20.0))
    runner.start()
    try:
        assert live.ready.wait(10.0)
        found = pylsl.resolve_byprop("name", f"kd-{tag}", 1, 5.0)
        assert found
        info = pylsl.StreamInlet(found[0]).info(5.0)  # the full header, desc included
        n = model.n_synergies_
        assert info.type() == "Force" and info.channel_count() == n + 2
        expected = [("force_hat", "N"), *[(f"c{i + 1}", "a.u.") for i in range(n)]]
        assert _channels(info) == [*expected, ("stale", "bool")]
    finally:
        live.stop()
        runner.join(10.0)
        del src
