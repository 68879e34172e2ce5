"""KinodynamicTransfer on the embedded pilot: fitted state, references, model file."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.exceptions import NotFittedError, ParameterError, ShapeError
from kdtransfer.pipeline import FORMAT_VERSION, KinodynamicTransfer, ModelFormatError

FAST = {"n_replicates": 3, "max_synergies": 4, "rank_rule": "vaf"}  # n = 3; fit in ~1-2 s


@pytest.fixture(scope="module")
def session() -> kd.datasets.Demonstration:
    return kd.datasets.pilot_session(0)


@pytest.fixture(scope="module")
def fitted(session) -> KinodynamicTransfer:
    return KinodynamicTransfer(**FAST).fit(session)


@pytest.fixture(scope="module")
def model_file(fitted, tmp_path_factory):
    return fitted.save(tmp_path_factory.mktemp("model") / "model.npz")


def test_synergies_and_force_synergy(fitted, session) -> None:
    assert fitted.n_synergies_ == 3
    # the selected synergy is the generator's force synergy (matched by direction: NMF may
    # order the synergies differently)
    cos = fitted.components_.T @ session.synergies
    assert int(np.argmax(cos[:, session.force_synergy])) == fitted.force_synergy_
    assert cos[fitted.force_synergy_, session.force_synergy] > 0.95
    np.testing.assert_allclose(np.linalg.norm(fitted.components_, axis=0), 1.0)
    # the paper law: ĉ has rms 1/√939, i.e. unit norm referred to the paper's 939 samples
    k = fitted.aligned_.n_samples
    np.testing.assert_allclose(np.linalg.norm(fitted.activations_, axis=1), np.sqrt(k / 939))
    # rescaling keeps the factorisation: W diag(s) Ĉ = W C of the extractor
    ext = fitted.extractor_
    np.testing.assert_allclose(
        fitted.components_ @ (fitted.synergy_scale_[:, None] * fitted.activations_),
        ext.components_ @ ext.activations_,
    )
    assert fitted.vaf_curve_.size == 4 and fitted.vaf_curve_[2] >= 0.9


def test_force_command_matches_the_paper_scale(fitted) -> None:
    a = fitted.aligned_
    assert fitted.alpha_ == 20.0
    np.testing.assert_allclose(fitted.force_hat_, 20.0 * fitted.activations_[fitted.force_synergy_])
    weak = np.concatenate([fitted.force_hat_[a.trial_slice(j)] for j in a.trials_labelled("weak")])
    strong = np.concatenate(
        [fitted.force_hat_[a.trial_slice(j)] for j in a.trials_labelled("strong")]
    )
    assert strong.mean() > 2.0 * weak.mean()
    assert 0.8 < strong.max() < 2.0  # the paper: F̂_strong within [0, 1.5] N
    assert weak.max() < strong.max()


def test_calibrated_alpha_fits_the_human_force(session, fitted) -> None:
    c = fitted.activations_[fitted.force_synergy_]
    f_h = fitted.aligned_.force
    cal = fitted.alpha_calibration_
    assert cal.alpha == pytest.approx(float(c @ f_h) / float(c @ c))
    model = KinodynamicTransfer(calibrate_alpha=True, **FAST).fit(session)
    assert model.alpha_ == pytest.approx(cal.alpha)
    rmse = lambda f: float(np.sqrt(np.mean((f - f_h) ** 2)))  # noqa: E731
    assert rmse(model.force_hat_) < 0.5 * rmse(fitted.force_hat_)


def test_reference_follows_the_true_path_and_carries_f_hat(session) -> None:
    model = KinodynamicTransfer(calibration="session", **FAST).fit(session)
    j = 7
    ref = model.reference(j)
    rep = model.retiming(j)
    truth = session.trials[j].truth
    true_xy = np.column_stack(
        [np.interp(rep.human_t, truth.t, truth.fingertip_surface[i]) for i in range(2)]
    )
    assert np.linalg.norm(ref.p - true_xy, axis=1).max() < 3e-3  # within 3 mm of the truth
    assert ref.dt == pytest.approx(1e-3)
    sl = model.aligned_.trial_slice(j)
    f_trial = model.force_hat_[sl]
    # F̂ at each sample's human time (the retiming slows some parts, so the plain mean over
    # robot time weights them more): the mean over the human clock is the trial's
    t_trial = model.aligned_.t[sl]
    np.testing.assert_allclose(ref.force, np.interp(rep.human_t, t_trial, f_trial), atol=1e-12)
    assert ref.force.max() == pytest.approx(f_trial.max(), rel=0.05)
    # another α scales the force, not the path
    ref2 = model.reference(j, alpha=40.0)
    np.testing.assert_array_equal(ref2.p, ref.p)
    np.testing.assert_allclose(ref2.force, 2.0 * ref.force, rtol=1e-12)


def test_references_one_per_trial(fitted, session) -> None:
    refs = fitted.references()
    assert len(refs) == session.n_trials
    for ref in refs:
        assert isinstance(ref, kd.tracking.Reference)
        assert np.all(ref.force >= 0) and np.abs(ref.p).max() < 0.08  # on the mat
        assert ref.p[-1, 0] - ref.p[0, 0] > 0.08  # a left-to-right line


def test_save_load_round_trip(fitted, model_file, session) -> None:
    model = KinodynamicTransfer.load(model_file)
    for name in ("components_", "synergy_scale_", "emg_scale_", "vaf_curve_"):
        np.testing.assert_array_equal(getattr(model, name), getattr(fitted, name))
    assert (model.force_synergy_, model.alpha_) == (fitted.force_synergy_, fitted.alpha_)
    np.testing.assert_allclose(model.calibration_.transform_, fitted.calibration_.transform_)
    assert model.alpha_calibration_ == fitted.alpha_calibration_
    assert model.get_params() == fitted.get_params()
    # a loaded model maps a session to references like the fitted one (NNLS vs NMF's C)
    ref, ref7 = model.transform(session, trials=[2, 7])
    ref_fit = fitted.reference(2)
    np.testing.assert_allclose(ref.p, ref_fit.p, atol=1e-9)
    np.testing.assert_allclose(ref.force, ref_fit.force, atol=5e-3)
    np.testing.assert_allclose(ref7.p, fitted.reference(7).p, atol=1e-9)
    with pytest.raises(ParameterError, match=r"indices in \[0, 9\]"):
        model.transform(session, trials=[10])
    with pytest.raises(NotFittedError, match="transform"):
        model.references()


def test_save_is_atomic_and_respects_overwrite(fitted, tmp_path) -> None:
    path = tmp_path / "m.npz"
    fitted.save(path)
    fitted.save(path)  # replaced in place
    with pytest.raises(FileExistsError):
        fitted.save(path, overwrite=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.npz"]


def _rewrite(src, dst, header_change=None, drop=None, replace=None) -> None:
    with np.load(src) as npz:
        entries = {k: npz[k] for k in npz.files}
    header = json.loads(entries["header"].tobytes())
    if header_change:
        header.update(header_change)
    entries["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    if drop:
        entries.pop(drop)
    if replace:
        entries.update(replace)
    np.savez(dst, **entries)


def test_bad_model_files_give_clear_errors(model_file, tmp_path) -> None:
    with pytest.raises(ModelFormatError, match="no such model file"):
        KinodynamicTransfer.load(tmp_path / "missing.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"\x00garbage" * 50)
    with pytest.raises(ModelFormatError, match="not a kdtransfer model file"):
        KinodynamicTransfer.load(junk)
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(model_file.read_bytes()[:300])
    with pytest.raises(ModelFormatError):
        KinodynamicTransfer.load(truncated)
    bad = tmp_path / "bad.npz"
    _rewrite(model_file, bad, header_change={"version": FORMAT_VERSION + 1})
    with pytest.raises(ModelFormatError, match=f"version {FORMAT_VERSION + 1} is not supported"):
        KinodynamicTransfer.load(bad)
    _rewrite(model_file, bad, header_change={"version": 1})
    with pytest.raises(ModelFormatError, match=r"version 1 is no longer read.*re-fit"):
        KinodynamicTransfer.load(bad)
    _rewrite(model_file, bad, header_change={"format": "something.else"})
    with pytest.raises(ModelFormatError, match=r"not a kdtransfer\.transfer file"):
        KinodynamicTransfer.load(bad)
    _rewrite(model_file, bad, drop="emg_scale")
    with pytest.raises(ModelFormatError, match="'emg_scale' is missing"):
        KinodynamicTransfer.load(bad)
    _rewrite(model_file, bad, replace={"synergy_scale": np.array([1.0, np.nan, 1.0])})
    with pytest.raises(ModelFormatError, match="NaN"):
        KinodynamicTransfer.load(bad)
    _rewrite(model_file, bad, replace={"surface_transform": np.eye(3)})
    with pytest.raises(ModelFormatError, match="shape"):
        KinodynamicTransfer.load(bad)
    _rewrite(model_file, bad, header_change={"params": {"alpha": -1.0}})
    with pytest.raises(ModelFormatError, match="alpha"):
        KinodynamicTransfer.load(bad)
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr("header.npy", b"not an array")
    with pytest.raises(ModelFormatError):
        KinodynamicTransfer.load(bad)


def test_bad_parameters_and_unfitted_use(session) -> None:
    with pytest.raises(ParameterError, match="activation_scaling"):
        KinodynamicTransfer(activation_scaling="zscore").fit(session)
    with pytest.raises(ParameterError, match="alpha"):
        KinodynamicTransfer(alpha=0.0).fit(session)
    with pytest.raises(ParameterError, match="Demonstration"):
        KinodynamicTransfer().fit("session.npz")  # type: ignore[arg-type]
    with pytest.raises(NotFittedError):
        KinodynamicTransfer().references()
    with pytest.raises(ParameterError, match="unexpected keyword"):
        KinodynamicTransfer.from_params({"alpha": 20.0, "gain": 3.0})


def test_degenerate_demonstrations(session) -> None:
    import dataclasses

    # a dead mat (F_h = 0 throughout): eq. (2) cannot pick a force synergy
    dead = dataclasses.replace(
        session,
        trials=[dataclasses.replace(tr, mat=np.zeros_like(tr.mat)) for tr in session.trials],
    )
    with pytest.raises(ParameterError, match="does not increase with the force"):
        KinodynamicTransfer(**FAST).fit(dead)
    # EMG rows that do not match the channel names
    short = dataclasses.replace(
        session, trials=[dataclasses.replace(tr, emg=tr.emg[:15]) for tr in session.trials]
    )
    with pytest.raises(ShapeError, match=r"trial 0 .*15 channels.*needs 16"):
        KinodynamicTransfer(**FAST).fit(short)
    # one weak trial only: the force synergy is poorly determined and fit says so
    with pytest.warns(UserWarning, match="poorly determined"):
        KinodynamicTransfer(**FAST).fit(dataclasses.replace(session, trials=session.trials[:1]))


def test_transform_checks_the_channel_count(fitted, session) -> None:
    import dataclasses

    short = dataclasses.replace(
        session,
        trials=[dataclasses.replace(tr, emg=tr.emg[:15]) for tr in session.trials],
        channel_names=session.channel_names[:15],
    )
    with pytest.raises(ShapeError, match="the fitted model needs 16 channels"):
        fitted.transform(short, trials=[0])
