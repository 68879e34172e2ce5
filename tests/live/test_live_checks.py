"""Live checks on a replayed stream (no LSL, no hardware): re-donning, then the drift monitor.

The model is fitted on the pilot (seed 0); the stream is ten more trials of the same subject
(``pilot_session(0, extra_seed=7)``), weak and strong alternating, fed in 0.1 s chunks.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import ParameterError
from kdtransfer.live import LiveChecks, LiveWarning

ORDER = [0, 5, 1, 6, 2, 7, 3, 8, 4, 9]
CHUNK = 20  # 0.1 s at 200 Hz


@pytest.fixture(scope="module")
def model() -> kd.KinodynamicTransfer:
    s = kd.datasets.pilot_session(0)
    return kd.KinodynamicTransfer(n_replicates=3, max_synergies=4, rank_rule="vaf").fit(s)


@pytest.fixture(scope="module")
def stream() -> np.ndarray:
    more = kd.datasets.pilot_session(0, extra_seed=7)
    return np.concatenate([more.trials[10 + j].emg for j in ORDER], axis=1)


def _rotate(raw: np.ndarray, shifts: tuple[int, int]) -> np.ndarray:
    fwd = np.concatenate([b * 8 + (np.arange(8) + k) % 8 for b, k in enumerate(shifts)])
    return raw[fwd]


def _replay(checks: LiveChecks, raw: np.ndarray, seconds: float) -> list[int]:
    """Feed ``seconds`` of ``raw``; returns the chunk indices where feed returned True."""
    changed = []
    for i, k in enumerate(range(0, min(raw.shape[1], int(seconds * 200)), CHUNK)):
        if checks.feed(raw[:, k : k + CHUNK]):
            changed.append(i)
    return changed


def test_a_rotated_armband_is_found_and_applied(model, stream) -> None:
    rotated = _rotate(stream, (1, 2))
    checks = LiveChecks(model)
    with pytest.warns(LiveWarning, match=r"armband rotation \+1, \+2"):
        changed = _replay(checks, rotated, 6.0)
    assert changed == [49]  # decided with the chunk that completes 5 s, once
    assert checks.status == "rotated" and not checks.hold
    assert checks.donning is not None and checks.donning.shifts == (1, 2)
    # the order puts the recorded channels back: F̂ from here on is the clean stream's
    np.testing.assert_array_equal(rotated[checks.order], stream)
    assert "rotation +1, +2" in checks.summary()


def test_a_clean_stream_is_ok_and_raises_no_flag(model, stream) -> None:
    checks = LiveChecks(model)
    with warnings.catch_warnings():
        warnings.simplefilter("error", LiveWarning)
        changed = _replay(checks, stream, 30.0)
    assert changed == [] and checks.status == "ok" and checks.flags == {}
    assert checks.donning is not None and checks.donning.shifts == (0, 0)
    mon = checks.monitor
    assert mon is not None and mon.history_ and mon.history_[-1].t >= 24.0
    np.testing.assert_array_equal(checks.order, np.arange(16))


def test_a_stream_that_no_rotation_explains_holds_the_force(model, stream) -> None:
    scrambled = stream[np.random.default_rng(0).permutation(16)]
    checks = LiveChecks(model)
    with pytest.warns(LiveWarning, match="donning refused.*held at 0"):
        _replay(checks, scrambled, 6.0)
    assert checks.status == "refused" and checks.hold
    assert "no electrode rotation fits" in (checks.donning_error or "")


def test_the_monitor_flags_gain_drift_after_the_check(model, stream) -> None:
    w = model.components_[:, model.force_synergy_]
    g = np.ones(16)
    g[np.argsort(-w)[:5]] = 0.7  # the force synergy's five main channels dry by 30 %
    checks = LiveChecks(model)
    with pytest.warns(LiveWarning, match="gain_drift"):
        _replay(checks, stream * g[:, None], 30.0)
    assert checks.status == "ok" and "gain_drift" in checks.flags
    # stream time, s: the check takes the first 5 s, the drift statistic 6 s more
    assert checks.flags["gain_drift"] <= 12.0
    assert "low_vaf" not in checks.flags


def test_no_check_and_bad_arguments(model, stream) -> None:
    checks = LiveChecks(model, donning_s=None, monitor=False)
    assert checks.status == "ok" and _replay(checks, _rotate(stream, (1, 1)), 6.0) == []
    with pytest.raises(ParameterError, match="donning_s"):
        LiveChecks(model, donning_s=0.0)
    with pytest.raises(ParameterError, match="fitted"):
        LiveChecks(kd.KinodynamicTransfer())
    with pytest.raises(kd.exceptions.ShapeError, match=r"\(16, k\)"):
        checks.feed(np.zeros((15, 4)))
    with pytest.raises(ParameterError, match="donning_s"):
        kd.live.LiveConfig(donning_s=-1.0).validate()
    assert dataclasses.replace(kd.live.LiveConfig(), donning_s=None).donning_s is None
