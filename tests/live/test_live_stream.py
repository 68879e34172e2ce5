"""Live mode against real pylsl outlets on loopback: F̂ equals the offline causal computation
on the same samples, stream loss marks the output stale and then stops the force."""

from __future__ import annotations

import threading
import time
import uuid

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer import cli
from kdtransfer.live import LiveConfig, LiveTransfer, StreamNotFoundError
from kdtransfer.pipeline import KinodynamicTransfer
from kdtransfer.tracking import FingertipFilter

pylsl = pytest.importorskip("pylsl")

N_EMG = 400  # 2 s at 200 Hz
CHUNK = 10  # EMG samples pushed every 50 ms
N_BACK = 40  # samples sent when the stream comes back


@pytest.fixture(scope="module")
def session():
    return kd.datasets.pilot_session(0)


@pytest.fixture(scope="module")
def model(session) -> KinodynamicTransfer:
    return KinodynamicTransfer(n_replicates=2, max_synergies=4, rank_rule="vaf").fit(session)


def _tag() -> str:
    return uuid.uuid4().hex[:8]


def _outlet(name: str, kind: str, channels: int, rate: float):
    info = pylsl.StreamInfo(name, kind, channels, rate, pylsl.cf_double64, f"{name}-src")
    return pylsl.StreamOutlet(info)


def _inlet(name: str):
    found = pylsl.resolve_byprop("name", name, 1, 5.0)
    assert found, f"output stream {name!r} not found"
    inlet = pylsl.StreamInlet(found[0])
    inlet.open_stream(5.0)
    return inlet


def _wait_consumers(outlet, timeout: float = 5.0) -> None:
    end = time.monotonic() + timeout
    while not outlet.have_consumers():
        assert time.monotonic() < end, "live mode never connected to the source"
        time.sleep(0.005)


def _sleep_until(t: float) -> None:
    """Sleep until pylsl.local_clock() reaches t (s)."""
    delay = t - pylsl.local_clock()
    if delay > 0:
        time.sleep(delay)


class Collector(threading.Thread):
    """Pull every sample of some inlets until stopped."""

    def __init__(self, inlets: dict[str, object]) -> None:
        super().__init__(daemon=True)
        self.inlets, self.done = inlets, threading.Event()
        self.data = {k: ([], []) for k in inlets}

    def run(self) -> None:
        while not self.done.is_set():
            for key, inlet in self.inlets.items():
                chunk, stamps = inlet.pull_chunk(timeout=0.01)
                self.data[key][0].extend(chunk)
                self.data[key][1].extend(stamps)

    def arrays(self, key: str) -> tuple[np.ndarray, np.ndarray]:
        x, t = self.data[key]
        return np.asarray(x, dtype=float), np.asarray(t, dtype=float)


def test_live_matches_offline_and_handles_stream_loss(model, session) -> None:
    tag = _tag()
    trial = session.trials[7]  # a strong trial
    raw = trial.emg[:, :N_EMG]
    frames = np.flatnonzero(trial.fingertip_t <= N_EMG / session.emg_rate)
    emg_src = _outlet(f"emg-{tag}", f"EMG-{tag}", 16, session.emg_rate)
    tip_src = _outlet(f"tip-{tag}", f"Fingertip-{tag}", 4, session.camera_rate)
    cfg = LiveConfig(
        emg_type=f"EMG-{tag}",
        fingertip_type=f"Fingertip-{tag}",
        output_name=f"kd-{tag}",
        stale_after=0.2,
        stop_after=0.6,
        resolve_timeout=5.0,
        fingertip_timeout=5.0,
    )
    live = LiveTransfer(model, cfg)
    result = {}
    runner = threading.Thread(target=lambda: result.update(rep=live.run(duration=15.0)))
    runner.start()
    try:
        assert live.ready.wait(10.0)
        rx = Collector({"force": _inlet(f"kd-{tag}"), "pos": _inlet(f"kd-{tag}-position")})
        rx.start()
        _wait_consumers(emg_src)
        _wait_consumers(tip_src)
        t_base = pylsl.local_clock()
        stamps = t_base + np.arange(N_EMG) / session.emg_rate  # real-time clock of the samples
        tip_stamps = (t_base + trial.fingertip_t[frames]).tolist()
        sent_tip = 0
        for k0 in range(0, N_EMG, CHUNK):
            _sleep_until(stamps[k0 + CHUNK - 1])
            emg_src.push_chunk(raw[:, k0 : k0 + CHUNK].T.copy(), stamps[k0 : k0 + CHUNK].tolist())
            while sent_tip < frames.size and tip_stamps[sent_tip] <= stamps[k0 + CHUNK - 1]:
                i = frames[sent_tip]
                sample = [*trial.fingertip[:, i].tolist(), float(trial.fingertip_confidence[i])]
                tip_src.push_sample(sample, tip_stamps[sent_tip])
                sent_tip += 1
        time.sleep(1.2)  # silence: stale after 0.2 s, force stopped after 0.6 s
        # the stream comes back: live again, the causal envelope restarted from empty
        raw2 = trial.emg[:, N_EMG : N_EMG + N_BACK]
        stamps2 = pylsl.local_clock() + np.arange(N_BACK) / session.emg_rate
        _sleep_until(stamps2[-1])
        emg_src.push_chunk(raw2.T.copy(), stamps2.tolist())
        time.sleep(0.3)
    finally:
        live.stop()
        runner.join(20.0)
    time.sleep(0.2)
    rx.done.set()
    rx.join(5.0)
    rep = result["rep"]
    out, out_t = rx.arrays("force")
    n = model.n_synergies_

    # the live samples: one per EMG sample, same stamps, same values as offline causal
    fresh = out[:, n + 1] == 0.0
    assert rep.samples_in == N_EMG + N_BACK and fresh.sum() == N_EMG + N_BACK
    i_stop = N_EMG + int(np.flatnonzero(out[N_EMG:, 0] == 0.0)[0])  # the final F̂ = 0 sample
    back = np.zeros(out.shape[0], dtype=bool)
    back[i_stop + 1 : i_stop + 1 + N_BACK] = True  # the samples after the stream's return
    assert fresh[back].all() and not fresh[i_stop + 1 + N_BACK :].any()
    fresh[back] = False
    np.testing.assert_array_equal(out_t[fresh], stamps)
    np.testing.assert_array_equal(out_t[back], stamps2)
    online = model.online_activation()
    c = online.process_raw(raw) / model.synergy_scale_[:, None]
    f_hat = model.force_command_(c[model.force_synergy_])
    np.testing.assert_allclose(out[fresh, 0], f_hat, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[fresh, 1 : n + 1], c.T, rtol=0, atol=1e-12)
    assert f_hat.max() > 0.3  # a strong trial presses
    online.reset()
    c2 = online.process_raw(raw2) / model.synergy_scale_[:, None]
    np.testing.assert_allclose(
        out[back, 0], model.force_command_(c2[model.force_synergy_]), rtol=0, atol=1e-9
    )

    # stream loss: stale repeats of the last F̂, then one final F̂ = 0 sample, then nothing
    # until the stream returns
    stale = np.arange(N_EMG, i_stop + 1)
    assert stale.size >= 3 and not fresh[stale].any()
    np.testing.assert_allclose(out[stale[:-1], 0], f_hat[-1])
    assert out[stale[-1], 0] == 0.0
    assert out_t[stale[0]] - stamps[-1] >= cfg.stale_after
    assert out_t[stale[-1]] - stamps[-1] >= cfg.stop_after
    assert rep.stops == 1 and rep.stale_events >= 1  # a second one once the return ends
    lat = rep.latency_stats()
    assert lat["n"] == N_EMG + N_BACK and np.isfinite(lat["median"]) and lat["median"] > 0

    # fingertip → online filter → surface calibration, as offline on the same frames
    pos, pos_t = rx.arrays("pos")
    flt = FingertipFilter()
    expect, expect_t = [], []
    for i, t in zip(frames, tip_stamps, strict=True):
        step = flt.step(t, trial.fingertip[:, i], int(trial.fingertip_confidence[i]))
        if step.valid:
            xy = model.calibration_.to_drawing(step.position.reshape(3, 1), check=False)[0]
            expect.append([*xy, float(step.stale)])
            expect_t.append(t)
    assert rep.fingertip_in == frames.size and len(expect) >= frames.size - 10
    np.testing.assert_allclose(pos, np.asarray(expect), atol=1e-12)
    np.testing.assert_array_equal(pos_t, expect_t)


def test_wrong_channel_count_or_rate_is_refused(model) -> None:
    tag = _tag()
    src = _outlet(f"emg8-{tag}", f"EMG-{tag}", 8, 200.0)
    live = LiveTransfer(
        model, LiveConfig(emg_type=f"EMG-{tag}", fingertip_type=None, resolve_timeout=3.0)
    )
    with pytest.raises(StreamNotFoundError, match="has 8 channels; the model needs 16"):
        live.run(duration=1.0)
    del src
    tag = _tag()
    src100 = _outlet(f"emg100-{tag}", f"EMG-{tag}", 16, 100.0)
    live = LiveTransfer(
        model, LiveConfig(emg_type=f"EMG-{tag}", fingertip_type=None, resolve_timeout=3.0)
    )
    with pytest.raises(StreamNotFoundError, match="runs at 100 Hz; the model was fitted at 200"):
        live.run(duration=1.0)
    del src100


def test_no_stream_gives_a_clear_error(model, tmp_path, capsys) -> None:
    tag = _tag()
    live = LiveTransfer(model, LiveConfig(emg_type=f"EMG-{tag}", resolve_timeout=0.3))
    with pytest.raises(StreamNotFoundError, match=f"type 'EMG-{tag}' found within 0.3 s"):
        live.run(duration=1.0)
    path = model.save(tmp_path / "model.npz")
    code = cli.main(
        [
            "live",
            "--model",
            str(path),
            "--emg-type",
            f"EMG-{tag}",
            "--resolve-timeout",
            "0.3",
            "--no-fingertip",
        ]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and err[-1].startswith("kdtransfer: error: no LSL stream")
    assert not any("Traceback" in line for line in err)


def test_cli_live_runs_until_max_samples(model, session, tmp_path, capsys) -> None:
    tag = _tag()
    path = model.save(tmp_path / "model.npz")
    src = _outlet(f"emg-{tag}", f"EMG-{tag}", 16, session.emg_rate)
    codes = []
    argv = [
        "live",
        "--model",
        str(path),
        "--emg-type",
        f"EMG-{tag}",
        "--no-fingertip",
        "--output-name",
        f"kd-{tag}",
        "--max-samples",
        "40",
        "--duration",
        "10",
    ]
    runner = threading.Thread(target=lambda: codes.append(cli.main(argv)))
    runner.start()
    _wait_consumers(src)
    raw = session.trials[0].emg[:, :40]
    stamps = pylsl.local_clock() + np.arange(40) / session.emg_rate
    _sleep_until(stamps[-1])
    src.push_chunk(raw.T.copy(), stamps.tolist())
    runner.join(15.0)
    assert codes == [0]
    assert "live: 40 EMG samples in, 40 F̂ samples out" in capsys.readouterr().out


def _run_checked(model, raw: np.ndarray, rate: float):
    """Live mode with the default 5 s donning check on ``raw`` (16, k) pushed as fast as it goes;
    returns the report and the force outlet's samples."""
    tag = _tag()
    n = raw.shape[1]
    emg_src = _outlet(f"emg-{tag}", f"EMG-{tag}", 16, rate)
    cfg = LiveConfig(
        emg_type=f"EMG-{tag}",
        fingertip_type=None,
        output_name=f"kd-{tag}",
        resolve_timeout=5.0,
    )
    live = LiveTransfer(model, cfg)
    result = {}
    runner = threading.Thread(target=lambda: result.update(rep=live.run(max_samples=n)))
    runner.start()
    try:
        assert live.ready.wait(10.0)
        rx = Collector({"force": _inlet(f"kd-{tag}")})
        rx.start()
        _wait_consumers(emg_src)
        stamps = pylsl.local_clock() + np.arange(n) / rate
        for k0 in range(0, n, CHUNK):
            emg_src.push_chunk(raw[:, k0 : k0 + CHUNK].T.copy(), stamps[k0 : k0 + CHUNK].tolist())
            time.sleep(0.005)
    finally:
        runner.join(20.0)
        live.stop()
    time.sleep(0.3)
    rx.done.set()
    rx.join(5.0)
    out, _ = rx.arrays("force")
    assert out.shape[0] == n
    return result["rep"], out


def _two_strong_trials(session) -> np.ndarray:
    """About 6 s of raw EMG: strong trials 6 and 7 back to back."""
    return np.concatenate([session.trials[j].emg for j in (6, 7)], axis=1)


def test_live_finds_a_rotated_armband_and_applies_it(model, session) -> None:
    """A re-donned armband (+1, +2 electrodes): after the donning check (5 s) F̂ is the
    clean stream's, computed on the channels put back in order."""
    clean = _two_strong_trials(session)
    fwd = np.concatenate([b * 8 + (np.arange(8) + k) % 8 for b, k in enumerate((1, 2))])
    rotated = clean[fwd]
    rep, out = _run_checked(model, rotated, session.emg_rate)
    assert "armband rotation +1, +2" in rep.checks and rep.flags == {}
    k = round(rep.events[0][0] * session.emg_rate)  # the first sample on the new channel order
    assert 900 < k < clean.shape[1]
    online = model.online_activation()
    scale = model.synergy_scale_[:, None]
    before = model.force_command_(
        (online.process_raw(rotated[:, :k]) / scale)[model.force_synergy_]
    )
    online.reset()
    after = model.force_command_((online.process_raw(clean[:, k:]) / scale)[model.force_synergy_])
    np.testing.assert_allclose(out[:k, 0], before, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[k:, 0], after, rtol=0, atol=1e-9)


def test_live_holds_the_force_when_no_rotation_fits(model, session) -> None:
    raw = _two_strong_trials(session)[np.random.default_rng(0).permutation(16)]
    rep, out = _run_checked(model, raw, session.emg_rate)
    assert "refused" in rep.checks and "no electrode rotation fits" in rep.checks
    k = round(rep.events[0][0] * session.emg_rate)
    assert 900 < k < raw.shape[1] - 2 * CHUNK
    assert out[: k - 1, 0].max() > 0.0  # F̂ as recorded during the check
    np.testing.assert_array_equal(out[k + CHUNK :, 0], 0.0)  # held at 0 once refused
