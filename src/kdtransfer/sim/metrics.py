"""Metrics of a simulated trial, as pure functions of its logs.

**The planned stroke.** The reference's drawing part is the *planned stroke*: the ticks
k = 0 … K of the stroke clock (K = round((t1 − t_hold)/dt), t_hold the first sample with a
positive force, t1 the reference's end) at which the reference asks for a positive force. When
the stroke started, planned tick k is the logged tick at ``stroke_start + k·dt``; planned ticks
the run never reached (the stroke never started, or the run stopped early) are *missing*. A
planned tick is **drawn** when the controller reports DRAW and the pen touches the surface
(true normal force > ``CONTACT_EPS_N``).

* ``draw_completion`` = drawn planned ticks / planned ticks (the fraction of the planned stroke
  time actually drawn; 1 = everything, 0 = nothing or the stroke never started).
* Whole-stroke errors, over every planned tick: the force error is F − F_ref on a drawn tick and
  F_ref on an undrawn or missing one (the force the paper should have received and did not);
  the path error is the in-plane distance ‖(x, y) − p_ref‖ on a drawn tick and the pen's
  distance from the planned point on the surface, √(‖(x, y) − p_ref‖² + max(h, 0)²) (h the
  height above the true surface), on an undrawn one; a missing tick uses the pen's last logged
  position. ``force_rmse`` = √mean(e_F²), N; ``force_rel_rmse`` = force_rmse / √mean(F_ref²)
  over the planned ticks; ``path_rmse`` / ``path_max`` = RMS / max of e_p, m.
* DRAW-only errors (the definitions before the whole-stroke ones), over the ticks where the
  controller is in DRAW while the reference runs (``stroke_start <= t <= stroke_end``):
  ``draw_force_rmse``, ``draw_force_rel_rmse``, ``draw_path_rmse``, ``draw_path_max``
  (NaN when there is no such tick).
* (x, y, h) are the pen tip in the *true* surface's coordinates
  (:attr:`TrialResult.tip_true_surface`); forces are MuJoCo's true normal contact force (the
  mat's F_r is scored separately as ``mat_force_rmse``, DRAW ticks), references are the
  setpoints sent.
* ``stroke_started`` 1/0; ``stroke_failure`` why the stroke never started, a code of
  :data:`STROKE_FAILURES` (0 when it started); :func:`stroke_failure` gives the sentence that
  ``simulate`` stores in ``TrialResult.stroke_failure`` and issues as a
  :class:`StrokeNotStartedWarning`.
* ``overshoot`` = max(0, max(F − F_ref)) / F_ref(stroke start) from first contact to
  ``ONSET_WINDOW_S`` after the stroke started; ``settling_time`` = time from first contact until F
  stays within ±max(5 %, 0.15 N) of F_ref for the rest of that window (NaN if it never does).
* ``contact_losses``: times the pen leaves the surface (F <= ``CONTACT_EPS_N`` for at least
  ``LOSS_MIN_S``) while a positive force is wanted during the stroke, whatever the controller's
  phase; ``contact_loss_time`` the first one, s; ``contact_loss_report_delay`` the time until the
  controller reports it (status CONTACT_LOST, or phase APPROACH/LIFT) before the stroke ends,
  s (NaN if it does not).
* ``peak_force`` N over the run; ``max_depth`` m the deepest the tip went below the real surface
  plane; ``overtravel`` the same after the 'surface removed' fault, and
  ``removal_report_delay`` the time from the removal until the controller reports the loss
  (both NaN without that fault).
* ``contact_chatter`` / ``chatter``: short gaps of contact (< 15 ms, invisible to the
  controller's loss time) while a force is wanted, and the flag of ≥ 3 of them
  (:mod:`kdtransfer.sim.chatter`).
* ``torque_violations``: controller ticks whose own τ has any |τ_i| > τ̄_i (NaN counts);
  ``position_violations`` / ``velocity_violations``: ticks with q outside its range or any
  |q̇_i| above the joint speed limit.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.messages import ContactPhase, ControllerStatus
from kdtransfer.sim.chatter import chatter_metrics

if TYPE_CHECKING:
    from kdtransfer.robot.limits import JointLimits
    from kdtransfer.sim.result import TrialResult

BoolArray = NDArray[np.bool_]
CONTACT_EPS_N = 0.01  # N, above this the pen counts as touching
LOSS_MIN_S = 0.003  # s, shortest gap counted as a contact loss
ONSET_WINDOW_S = 0.3  # s after the stroke starts, end of the onset window (pen moved ≈ 1 mm)
SETTLE_BAND_REL = 0.05
SETTLE_BAND_ABS_N = 0.15
TORQUE_TOL = 1e-9  # N·m
# ``stroke_failure`` codes: why a stroke never started
STROKE_FAILURES = {0: "started", 1: "no contact", 2: "contact but no DRAW"}


class StrokeNotStartedWarning(UserWarning):
    """A simulated stroke never reached DRAW; the message says why."""


def force_errors(force: FloatArray, ref: FloatArray, mask: BoolArray) -> tuple[float, float]:
    """(RMSE N, RMSE / RMS(ref)) over ``mask``; NaN when the mask is empty."""
    if not mask.any():
        return math.nan, math.nan
    e = force[mask] - ref[mask]
    rmse = float(np.sqrt(np.mean(e**2)))
    rms = float(np.sqrt(np.mean(ref[mask] ** 2)))
    return rmse, (rmse / rms if rms > 0 else math.nan)


def onset_response(
    t: FloatArray,
    force: FloatArray,
    ref: FloatArray,
    t_contact: float,
    t_draw: float,
    t_end: float,
    band_rel: float = SETTLE_BAND_REL,
    band_abs: float = SETTLE_BAND_ABS_N,
) -> tuple[float, float]:
    """(overshoot, settling time s) of the contact onset, window [t_contact, t_end].

    The target is ``ref`` at ``t_draw``; overshoot = max(0, max(force − ref)) / target (for a
    constant reference, max force / target − 1); the band is ±max(band_rel·target, band_abs)
    around ``ref``. Settling time = first time after the last out-of-band tick, minus t_contact.
    """
    if not (math.isfinite(t_contact) and math.isfinite(t_draw)):
        return math.nan, math.nan
    win = (t >= t_contact) & (t <= t_end)
    if not win.any():
        return math.nan, math.nan
    target = float(np.interp(t_draw, t, ref))
    if not target > 0:
        return math.nan, math.nan
    overshoot = max(0.0, float((force[win] - ref[win]).max()) / target)
    band = max(band_rel * target, band_abs)
    idx = np.flatnonzero(win)
    out = np.abs(force[idx] - ref[idx]) > band
    if not out.any():
        return overshoot, 0.0
    last = int(np.flatnonzero(out)[-1])
    if last == len(idx) - 1:
        return overshoot, math.nan
    return overshoot, float(t[idx[last + 1]] - t_contact)


def path_errors(xy: FloatArray, ref_xy: FloatArray, mask: BoolArray) -> tuple[float, float]:
    """(RMS, max) in-plane distance between ``xy`` and ``ref_xy`` (ticks, 2) over ``mask``, m."""
    if not mask.any():
        return math.nan, math.nan
    e = np.linalg.norm(xy[mask] - ref_xy[mask], axis=1)
    return float(np.sqrt(np.mean(e**2))), float(e.max())


def contact_loss_starts(in_contact: BoolArray, mask: BoolArray, min_ticks: int) -> NDArray:
    """Tick indices where a contact loss starts: contact → no contact inside ``mask``, the gap
    lasting at least ``min_ticks`` ticks inside the mask."""
    starts = []
    n = len(in_contact)
    i = 1
    while i < n:
        if mask[i] and mask[i - 1] and in_contact[i - 1] and not in_contact[i]:
            j = i
            while j < n and mask[j] and not in_contact[j]:
                j += 1
            if j - i >= min_ticks:
                starts.append(i)
            i = j
        else:
            i += 1
    return np.array(starts, dtype=int)


def torque_violations(tau: FloatArray, limit: FloatArray, ticks: BoolArray) -> int:
    """Controller ticks with any |τ_i| > limit_i (+1e-9 N·m); non-finite τ counts."""
    ok = np.abs(tau[ticks]) <= np.asarray(limit) + TORQUE_TOL
    return int((~ok.all(axis=1)).sum())


def first_time_after(t: FloatArray, t0: float, flag: BoolArray) -> float:
    """First ``t >= t0`` where ``flag`` holds, NaN if none."""
    idx = np.flatnonzero((t >= t0) & flag)
    return float(t[idx[0]]) if idx.size else math.nan


def planned_stroke(res: TrialResult) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """The planned stroke's ticks (see the module docstring).

    Returns ``(f_ref, p_ref, idx)``: the planned force (N) and point (m, surface frame) of every
    planned tick with a positive force, and the logged tick it fell on (−1: missing). The plan
    is the scenario's reference on the stroke clock, overridden by the setpoints actually sent
    where they are logged and finite (faults such as ``force_step`` change the plan). Without a
    scenario (synthetic logs) the plan is the logged window ``stroke_start <= t <= stroke_end``.
    """
    from kdtransfer.sim.scenario import Scenario

    t, dt, n = res.t, res.dt, res.n_ticks
    started = math.isfinite(res.stroke_start)
    i0 = round(res.stroke_start / dt) if started else n
    if isinstance(res.scenario, Scenario):
        from kdtransfer.sim.runner import reference_grid

        ref = res.scenario.resolved_reference()
        positive = np.flatnonzero(ref.force > 0.0)
        t_hold = float(ref.t[int(positive[0])]) if positive.size else float(ref.t[0])
        p_tab, _, _, f_tab, k_end = reference_grid(ref, t_hold, dt)
        f_ref = np.asarray(f_tab[:k_end], dtype=float)
        p_ref = np.array(p_tab[:k_end])
    else:
        t_end = res.stroke_end if math.isfinite(res.stroke_end) else (t[-1] if n else 0.0)
        k_end = int(np.count_nonzero((t >= res.stroke_start) & (t <= t_end))) if started else 0
        f_ref = np.zeros(k_end)
        p_ref = np.zeros((k_end, 2))
    idx = i0 + np.arange(len(f_ref))
    idx[idx >= n] = -1
    logged = idx >= 0
    li = idx[logged]
    f_log = res.setpoint_force[li]
    p_log = res.setpoint_p[li]
    f_ok = np.isfinite(f_log)
    p_ok = np.isfinite(p_log).all(axis=1)
    f_sel = f_ref[logged]
    f_sel[f_ok] = f_log[f_ok]
    f_ref[logged] = f_sel
    p_sel = p_ref[logged]
    p_sel[p_ok] = p_log[p_ok]
    p_ref[logged] = p_sel
    keep = f_ref > 0.0
    return f_ref[keep], p_ref[keep], idx[keep]


def whole_stroke_errors(
    res: TrialResult, drawn: BoolArray
) -> tuple[float, float, float, float, float]:
    """(draw_completion, force RMSE N, relative force RMSE, path RMSE m, path max m) over the
    planned stroke (module docstring); ``drawn`` (ticks,) marks the drawn logged ticks.

    An empty plan (a reference with no positive force) gives NaN for every number.
    """
    f_ref, p_ref, idx = planned_stroke(res)
    if not f_ref.size:
        return (math.nan,) * 5
    n = res.n_ticks
    logged = idx >= 0
    li = np.where(logged, idx, max(n - 1, 0))  # missing ticks: the last logged state
    ok = logged & drawn[li] if n else np.zeros(len(idx), bool)
    force = res.contact_force[li] if n else np.zeros(len(idx))
    e_f = np.where(ok, force - f_ref, f_ref)
    tip = res.tip_true_surface[li] if n else np.zeros((len(idx), 3))
    planar = np.linalg.norm(tip[:, :2] - p_ref, axis=1)
    above = np.maximum(res.height[li], 0.0) if n else np.zeros(len(idx))
    e_p = np.where(ok, planar, np.hypot(planar, above))
    rmse_f = float(np.sqrt(np.mean(e_f**2)))
    rms_ref = float(np.sqrt(np.mean(f_ref**2)))
    return (
        float(ok.mean()),
        rmse_f,
        rmse_f / rms_ref,
        float(np.sqrt(np.mean(e_p**2))),
        float(e_p.max()),
    )


def stroke_failure(res: TrialResult) -> tuple[int, str]:
    """Why the stroke never started: (code of :data:`STROKE_FAILURES`, sentence); (0, "") when
    it started."""
    from kdtransfer.sim.result import PHASES, STATUSES

    if math.isfinite(res.stroke_start):
        return 0, ""
    n = res.n_ticks
    name = getattr(res.scenario, "name", "scenario")
    scn = res.scenario
    budget = getattr(scn, "approach_budget", None)
    timeout = budget(res.surface) if callable(budget) else math.nan  # Scenario.approach_budget
    t_last = float(res.t[-1]) if n else 0.0
    end = ""
    if n:
        st = STATUSES[int(res.status[-1])]
        ph = int(res.phase[-1])
        end = f"; at the end the controller was in {PHASES[ph].name if ph >= 0 else 'no phase'}"
        end += f" with status {st.name}"
    force = res.contact_force
    touching = force > CONTACT_EPS_N
    wanted = float(np.nanmax(res.setpoint_force)) if n else math.nan
    if not touching.any():
        gap = float(res.height.min()) if n else math.nan
        return 1, (
            f"{name}: the stroke never started: no contact within the approach budget of "
            f"{timeout:g} s (run ended at {t_last:.3f} s, the pen came within "
            f"{1e3 * gap:.1f} mm of the true surface){end}"
        )
    first = float(res.t[np.flatnonzero(touching)[0]])
    return 2, (
        f"{name}: the stroke never started: contact at {first:.3f} s but no DRAW within "
        f"the approach budget of {timeout:g} s; the force reached {float(force.max()):.2f} N "
        f"of the {wanted:.2f} N asked (a force ramp too slow for this force, or a force the arm "
        f"cannot hold){end}"
    )


def compute_metrics(
    res: TrialResult, limits: JointLimits, loop_time: float, warning_count: int
) -> dict[str, float]:
    """All metrics of a :class:`TrialResult` (see the module docstring).

    ``limits`` are the robot's (torque limits for ``torque_violations``, joint position and
    speed limits for ``position_violations`` / ``velocity_violations``, counted in ticks).
    """
    from kdtransfer.sim.result import PHASE_CODE, STATUS_CODE

    t, dt = res.t, res.dt
    force = res.contact_force
    ref_f = res.setpoint_force
    started = math.isfinite(res.stroke_start)
    t_end = res.stroke_end if math.isfinite(res.stroke_end) else (t[-1] if len(t) else 0.0)
    stroke = (t >= res.stroke_start) & (t <= t_end) if started else np.zeros(len(t), bool)
    draw = stroke & (res.phase == PHASE_CODE[ContactPhase.DRAW])
    ref_ok = np.isfinite(ref_f)
    force_rmse, force_rel = force_errors(force, np.where(ref_ok, ref_f, 0.0), draw & ref_ok)
    # the mat's F_r at its frame times, against the setpoint force at the same tick
    if res.mat_t.size and len(t):
        k = np.clip(np.round(res.mat_t / dt).astype(int), 0, len(t) - 1)
        mat_mask = draw[k] & ref_ok[k]
        mat_rmse, _ = force_errors(res.mat_sum, np.where(ref_ok[k], ref_f[k], 0.0), mat_mask)
    else:
        mat_rmse = math.nan
    in_contact = force > CONTACT_EPS_N
    first = np.flatnonzero(in_contact)
    t_contact = float(t[first[0]]) if first.size else math.nan
    overshoot, settling = onset_response(
        t,
        force,
        np.where(ref_ok, ref_f, 0.0),
        t_contact,
        res.stroke_start,
        min(res.stroke_start + ONSET_WINDOW_S, t_end) if started else math.nan,
    )
    xy = res.tip_true_surface[:, :2]
    sp_ok = np.asarray(np.isfinite(res.setpoint_p).all(axis=1))
    path_rmse, path_max = path_errors(
        xy, np.where(sp_ok[:, None], res.setpoint_p, 0.0), draw & sp_ok
    )
    wanted = stroke & ref_ok & (ref_f > 0.0)
    losses = contact_loss_starts(in_contact, wanted, max(1, round(LOSS_MIN_S / dt)))
    loss_time = float(t[losses[0]]) if losses.size else math.nan
    reported = (res.status == STATUS_CODE[ControllerStatus.CONTACT_LOST]) | np.isin(
        res.phase, [PHASE_CODE[ContactPhase.APPROACH], PHASE_CODE[ContactPhase.LIFT]]
    )
    report_delay = (
        first_time_after(t, loss_time, reported & (t <= t_end)) - loss_time
        if losses.size
        else math.nan
    )
    depth = -res.height
    removed = res.events.get("surface_removed", math.nan)
    after = np.asarray(t >= removed) if math.isfinite(removed) else np.zeros(len(t), bool)
    removal_delay = first_time_after(t, removed, reported) - removed if after.any() else math.nan
    ticks = res.ctrl_tick
    sim_time = float(len(t) * dt)
    drawn = (res.phase == PHASE_CODE[ContactPhase.DRAW]) & in_contact
    completion, w_force, w_force_rel, w_path, w_path_max = whole_stroke_errors(res, drawn)
    return {
        "draw_completion": completion,
        "force_rmse": w_force,
        "force_rel_rmse": w_force_rel,
        "path_rmse": w_path,
        "path_max": w_path_max,
        "draw_force_rmse": force_rmse,
        "draw_force_rel_rmse": force_rel,
        "draw_path_rmse": path_rmse,
        "draw_path_max": path_max,
        "mat_force_rmse": mat_rmse,
        "overshoot": overshoot,
        "settling_time": settling,
        "contact_losses": int(losses.size),
        "contact_loss_time": loss_time,
        "contact_loss_report_delay": report_delay,
        "peak_force": float(force.max()) if len(t) else math.nan,
        "max_depth": float(max(0.0, depth.max())) if len(t) else math.nan,
        "overtravel": float(max(0.0, depth[after].max())) if after.any() else math.nan,
        "removal_report_delay": removal_delay,
        "torque_violations": torque_violations(res.tau, limits.torque, ticks),
        "position_violations": int(
            ((res.q < limits.position_lower) | (res.q > limits.position_upper)).any(axis=1).sum()
        ),
        "velocity_violations": int((np.abs(res.v) > limits.velocity).any(axis=1).sum()),
        "nonfinite_tau": int((~np.isfinite(res.tau[ticks])).any(axis=1).sum()),
        "non_ok_ticks": int((res.status[ticks] != STATUS_CODE[ControllerStatus.OK]).sum()),
        "mujoco_warnings": int(warning_count),
        "stroke_started": float(started),
        "stroke_failure": float(stroke_failure(res)[0]),
        "stroke_start": res.stroke_start,
        "draw_time": float(draw.sum() * dt),
        "sim_time": sim_time,
        "rtf": sim_time / loop_time if loop_time > 0 else math.nan,
        **chatter_metrics(in_contact, wanted, dt),
    }
