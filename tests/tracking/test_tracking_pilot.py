"""Issue 4's done-when criteria on the embedded pilot session (kd.datasets.pilot_session)."""

from __future__ import annotations

import numpy as np
import pytest

import kdtransfer as kd
from kdtransfer.tracking import CartesianLimits, FingertipFilter, SurfaceCalibration, retime

SEEDS = [0, 1, 2, 3]


@pytest.fixture(scope="module", params=SEEDS)
def session(request: pytest.FixtureRequest) -> kd.datasets.Demonstration:
    return kd.datasets.pilot_session(request.param)


def truth_at_frames(trial: kd.datasets.Trial) -> np.ndarray:
    return np.vstack(
        [np.interp(trial.fingertip_t, trial.truth.t, x) for x in trial.truth.fingertip]
    )


def long_gap(trial: kd.datasets.Trial) -> np.ndarray | None:
    d = trial.truth.fingertip_dropouts
    if d.size == 0:
        return None
    run = max(np.split(d, np.flatnonzero(np.diff(d) > 1) + 1), key=len)
    return run if run.size >= 5 else None


def test_filter_accuracy_outliers_and_dropouts(session: kd.datasets.Demonstration) -> None:
    raw_se, filt_se, n_gaps = [], [], 0
    for trial in session.trials:
        res = FingertipFilter().filter_trial(trial)
        truth = truth_at_frames(trial)
        assert res.valid.all()
        clean = np.isfinite(trial.fingertip[0])
        clean[trial.truth.fingertip_outliers] = False
        raw_se.append(np.sum((trial.fingertip[:, clean] - truth[:, clean]) ** 2, axis=0))
        filt_se.append(np.sum((res.position - truth) ** 2, axis=0))
        # every injected outlier is rejected
        assert set(trial.truth.fingertip_outliers) <= set(res.rejected_indices)
        assert np.all(res.missing[trial.truth.fingertip_dropouts])
        gap = long_gap(trial)
        if gap is not None:
            n_gaps += 1
            err = np.linalg.norm(res.position[:, gap] - truth[:, gap], axis=0)
            assert err.max() <= 5e-3  # the ~200 ms gap is bridged within 5 mm
            assert not res.stale[gap].any()  # ... and within the default 0.25 s budget
    raw = np.sqrt(np.mean(np.concatenate(raw_se)))
    filt = np.sqrt(np.mean(np.concatenate(filt_se)))
    assert filt <= 0.5 * raw and filt <= 1.5e-3
    assert n_gaps >= 1


def test_stale_only_past_the_budget(session: kd.datasets.Demonstration) -> None:
    budget = 0.1
    for trial in session.trials:
        gap = long_gap(trial)
        if gap is None:
            continue
        res = FingertipFilter(coast_budget=budget).filter_trial(trial)
        last = trial.fingertip_t[gap[0] - 1]
        np.testing.assert_allclose(res.coast_time[gap], trial.fingertip_t[gap] - last)
        np.testing.assert_array_equal(res.stale[gap], trial.fingertip_t[gap] - last > budget)
        assert res.stale[gap].any() and not res.stale[gap[0]]
        # online, the coasted prediction through the gap (no future frames) stays bounded
        kf = FingertipFilter(coast_budget=budget)
        steps = [
            kf.step(t, trial.fingertip[:, i], int(trial.fingertip_confidence[i]))
            for i, t in enumerate(trial.fingertip_t)
        ]
        truth = truth_at_frames(trial)
        err = max(np.linalg.norm(steps[i].position - truth[:, i]) for i in gap)
        assert err <= 15e-3  # measured worst case 11.4 mm over seeds 0-7 (see module notes)
        assert [steps[i].stale for i in gap] == list(res.stale[gap])


def test_calibration_on_the_pilot(session: kd.datasets.Demonstration) -> None:
    T = session.meta["camera_to_surface"]
    known = SurfaceCalibration.from_transform(T)
    for trial in session.trials[:3]:
        np.testing.assert_allclose(
            known.to_surface(trial.truth.fingertip), trial.truth.fingertip_surface, atol=1e-9
        )
    tracks = [FingertipFilter().filter_trial(tr) for tr in session.trials]
    fitted = SurfaceCalibration().fit([tr.position[:, tr.valid] for tr in tracks])
    # Straight strokes only: the roll about the stroke is unobservable (flagged), the tilt
    # along the stroke is recovered from the data.
    assert fitted.degenerate_
    n = T[:3, :3] @ fitted.normal_  # fitted normal in true surface axes
    assert abs(np.degrees(np.arctan2(n[0], n[2]))) < 0.6
    assert np.degrees(np.arccos(n[2])) < 2.5  # at most the generator's 2° tilt remains
    for tr in tracks:
        fitted.to_drawing(tr.position[:, tr.valid])  # every stroke fits on the mat


def test_retime_pilot_trials() -> None:
    session = kd.datasets.pilot_session(0)
    cal = SurfaceCalibration.from_transform(session.meta["camera_to_surface"])
    lim = CartesianLimits()
    for trial in session.trials[::3]:
        track = FingertipFilter().filter_trial(trial)
        xy = cal.to_drawing(track.position[:, track.valid])
        ref, rep = retime(track.t[track.valid], xy, force=trial.force, force_t=trial.force_t)
        assert rep.within_limits and rep.max_deviation <= 1e-3 and rep.max_path_distance <= 1e-3
        assert np.linalg.norm(ref.v, axis=1).max() <= lim.max_speed
        assert np.linalg.norm(ref.a, axis=1).max() <= lim.max_acceleration
        jerk = np.linalg.norm(np.diff(ref.a, axis=0), axis=1) / np.diff(ref.t)
        assert jerk.max() <= lim.max_jerk
        assert np.all(ref.force >= 0) and ref.force.max() > 0
