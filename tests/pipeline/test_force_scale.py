"""The physical force scale: F̂ = α ĉ_F does not depend on the clock rate or the sample count.

ĉ = c / (rms(c) · √939) (kd.synergy.scaling) on envelopes divided by each channel's rms
(kd.emg.reference). The old law ĉ = c / ‖c‖₂ scaled F̂ by √(939 / K): 1.44 / 1.04 / 0.57 N
strong-trial peaks at 30 / 60 / 200 Hz on the same recording.
"""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import ParameterError

FIXED = {"n_synergies": 3, "n_replicates": 3}


@pytest.fixture(scope="module")
def session() -> kd.datasets.Demonstration:
    return kd.datasets.pilot_session(0)


def _per_trial(model: kd.KinodynamicTransfer, grid: kd.io.AlignedSession, n: int) -> np.ndarray:
    """(n, 2) peak and mean of F̂ per trial, F̂ read at the instants of ``grid`` (30 Hz)."""
    a, out = model.aligned_, []
    for j in range(n):
        sl, gl = a.trial_slice(j), grid.trial_slice(j)
        f = np.interp(grid.t[gl], a.t[sl], model.force_hat_[sl])
        out.append((f.max(), f.mean()))
    return np.asarray(out)


def test_force_hat_is_the_same_at_30_60_and_200_hz(session) -> None:
    models = {r: kd.KinodynamicTransfer(rate=r, **FIXED).fit(session) for r in (30.0, 60.0, 200.0)}
    grid = models[30.0].aligned_
    ref = _per_trial(models[30.0], grid, session.n_trials)
    for rate in (60.0, 200.0):
        got = _per_trial(models[rate], grid, session.n_trials)
        np.testing.assert_allclose(got, ref, rtol=0.02, err_msg=f"{rate} Hz vs 30 Hz")
    # the sample count differs 6.6×: under the old ‖c‖₂ law F̂ would differ by √6.6 = 2.6×
    assert models[200.0].aligned_.n_samples > 6 * grid.n_samples
    # α = 20 keeps the paper's range: strong-trial peaks within [0, 1.5] N
    strong = ref[grid.trials_labelled("strong"), 0]
    assert 0.9 < strong.max() <= 1.5


def _ten_more(seed: int, **params) -> float:
    """Largest relative change of the first ten trials' F̂ peak and mean (each trial) when ten
    more trials of the same kind (extra seed ``seed``, same press levels) join the fit."""
    session = kd.datasets.pilot_session(0)
    more = kd.datasets.pilot_session(0, extra_seed=seed, extra_forces="same")
    m10 = kd.KinodynamicTransfer(**FIXED, **params).fit(session)
    m20 = kd.KinodynamicTransfer(**FIXED, **params).fit(more)
    assert m20.aligned_.n_samples > 1.9 * m10.aligned_.n_samples
    a = _per_trial(m10, m10.aligned_, 10)
    b = _per_trial(m20, m20.aligned_, 10)
    return float(np.max(np.abs(b / a - 1.0)))


@pytest.mark.parametrize(("seed", "check_max"), [(1002, True), (1005, False)])
def test_force_hat_with_ten_more_trials(seed: int, check_max: bool) -> None:
    """Ten more trials (fresh seed, same subject and press levels): the first ten keep F̂
    within 2 % (each trial's peak and mean). The per-channel EMG reference is the envelope's
    rms over the session; with the paper's channel maximum F̂ moved by 6.7 % (seed 1002)."""
    assert _ten_more(seed) < 0.02
    if check_max:
        assert _ten_more(seed, emg_reference="max") > 0.04


def test_activation_scale_law() -> None:
    rng = np.random.default_rng(0)
    c = rng.uniform(0.0, 2.0, (3, 500))
    s = kd.synergy.activation_scale(c)
    np.testing.assert_allclose(s, np.sqrt(np.mean(c**2, axis=1) * 939))
    # repeating the record (twice the samples, same content) leaves the scale unchanged
    np.testing.assert_allclose(kd.synergy.activation_scale(np.tile(c, 2)), s)
    # at the paper's 939 samples it is the plain Euclidean norm
    c939 = rng.uniform(0.0, 1.0, (2, kd.synergy.PAPER_SAMPLES))
    np.testing.assert_allclose(kd.synergy.activation_scale(c939), np.linalg.norm(c939, axis=1))
    np.testing.assert_allclose(kd.synergy.activation_scale(c, "max"), c.max(axis=1))
    np.testing.assert_array_equal(kd.synergy.activation_scale(np.zeros((2, 4))), [1.0, 1.0])
    with pytest.raises(ParameterError, match="unit_norm"):
        kd.synergy.activation_scale(c, "unit_norm")


def test_force_command_always_saturates() -> None:
    cmd = kd.synergy.ForceCommand()
    assert cmd.max_force == kd.synergy.DEFAULT_MAX_FORCE == 10.0
    np.testing.assert_allclose(cmd(np.array([0.1, 0.4, 5.0, 100.0])), [2.0, 8.0, 10.0, 10.0])
    with pytest.raises(ParameterError, match=r"max_force.*always saturates"):
        kd.synergy.ForceCommand(max_force=None)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="max_force"):
        kd.synergy.ForceCommand(max_force=float("inf"))
    with pytest.raises(ParameterError, match="max_force"):
        kd.KinodynamicTransfer(max_force=None)._check_params()  # type: ignore[arg-type]


def test_version_2_model_files_load_with_the_max_reference(tmp_path) -> None:
    """A version-2 file (before emg_reference) is read as fitted: its emg_scale is the max."""
    import json

    session = kd.datasets.pilot_session(0)
    model = kd.KinodynamicTransfer(**FIXED, emg_reference="max").fit(session)
    path = model.save(tmp_path / "v3.npz")
    with np.load(path) as npz:
        entries = {k: npz[k] for k in npz.files}
    header = json.loads(entries["header"].tobytes())
    assert header["version"] == kd.pipeline.FORMAT_VERSION == 3
    header["version"] = 2
    del header["params"]["emg_reference"]
    entries["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(tmp_path / "v2.npz", **entries)
    old = kd.KinodynamicTransfer.load(tmp_path / "v2.npz")
    assert old.emg_reference == "max"
    np.testing.assert_array_equal(old.emg_scale_, model.emg_scale_)
    with pytest.raises(ParameterError, match=r"emg_reference.*'rms', 'max'.*'peak'"):
        kd.KinodynamicTransfer(emg_reference="peak").fit(session)


def test_cli_fit_takes_the_emg_reference(tmp_path, capsys) -> None:
    from kdtransfer import cli

    path = tmp_path / "m.npz"
    args = ["fit", "pilot", "-o", str(path), "--n-synergies", "3", "--replicates", "2"]
    assert cli.main([*args, "--emg-reference", "max"]) == 0
    model = kd.KinodynamicTransfer.load(path)
    assert model.emg_reference == "max"
    a = kd.io.align_session(kd.datasets.pilot_session(0))
    np.testing.assert_allclose(model.emg_scale_, a.emg_scale)  # the channel maxima
    assert cli.main([*args, "--force"]) == 0
    assert kd.KinodynamicTransfer.load(path).emg_reference == "rms"
    capsys.readouterr()
