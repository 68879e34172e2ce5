"""The per-tick closed loop of :func:`kdtransfer.sim.simulate` (see ``sim/runner.py`` for the
timing of one physics tick, the reference clock and the stop rules).

Everything the loop touches is bound to locals before it starts, and it allocates nothing per
tick but what the controller and the force source return. Cost per 1 ms tick
(``python -m benchmarks.sim_rtf``, 2 cores, load ≈ 0.6): 18.7 µs with the arm
held above the surface by a constant-torque controller (wrist sensor), against 9.1 µs for bare
``mj_step`` (40.5 µs before the layout below); on the nominal 8 N stroke with the hybrid
controller's torques replayed, 24.2 µs per tick in contact (median) against 14.3 µs for bare
``mj_step`` on the same trajectory (40.2 µs before the contact sensors of ``robot/mjcf.py``
and the sensor reads below). Inside the closed loop with the hybrid
controller the same work costs 36 µs per tick in contact (42 µs while the controller handed
every QP to ProxSuite, 59 µs before the layout below): the controller's memory traffic evicts
MuJoCo's from the caches. The whole 1 kHz tick in contact takes 78 µs, 12.9× real time. How:

* **Physics**: one ``mj_step`` per tick, split into ``mj_step1``/``mj_step2`` around the
  controller only for a force source or an inner-loop command mode with ``reads_kinematics``
  (same numbers either way).
* **Logs** are written through flat :class:`memoryview` s of the preallocated
  :class:`~kdtransfer.sim.result.TickLog` arrays (a slice assignment of a MuJoCo field's
  memoryview is a plain memory copy: 150 ns against 400 ns for a NumPy row assignment of 6
  floats, measured with ``timeit``). Quantities that follow from the tick index — ``t``,
  ``ctrl_tick``, ``ref_clock`` (given the stroke's first tick), ``mat_force`` (the latest
  frame's F_r) and the setpoint's ``p``/``v`` (a row of the reference table, below) — are
  filled vectorised after the last tick, still inside the timed loop.
* **Reference**: the reference clock only takes the values ``t_hold + k·dt`` (k ticks since the
  stroke start), so the setpoint's p, v, a and force are tabulated once per run by
  :func:`kdtransfer.sim.runner.reference_grid` (vectorised, bit-identical to
  ``Reference.sample_into`` at those times; built inside the timed region) and a tick picks its
  row: ``Setpoint.p``, ``.v``, ``.a`` are read-only row views.
* **State**: ``RobotState.q``/``.v`` are read-only views of ``MjData.qpos``/``qvel``, i.e. the
  state of the tick being controlled; a controller must copy what it wants to keep (as before,
  when they were views of the log rows).
* **Contact**: the true pen/surface force is the scene's ``pen_contact`` sensor, summed over
  the contacts by MuJoCo (``robot/mjcf.py``) and copied like the other logs; the mat reads its
  contacts from the ``surface_contacts`` sensor (``sim/mat.py``); no Python loop over
  ``MjData.contact``. The wrist source's record is nine multiply-adds on the pen body's
  ``cfrc_int`` with its noise and weight compensation tabulated per tick (``sim/sensors.py``).
* MuJoCo's warning counters are read every ``WARNING_CHECK_TICKS`` steps through a persistent
  view; the status/phase codes are looked up only when they change.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kdtransfer.exceptions import SimulationError
from kdtransfer.interface.messages import ContactPhase, RobotState, Setpoint
from kdtransfer.sim.command import TorqueCommand
from kdtransfer.sim.engine import SimEngine
from kdtransfer.sim.result import NO_PHASE, PHASE_CODE, STATUS_CODE

HOLD_PHASES = (ContactPhase.APPROACH, ContactPhase.RAMP_UP)
PROGRESS_EVERY = 200  # ticks between progress-bar updates
FAULT_EPS_S = 1e-9  # s, tolerance of fault times against the tick grid
WARNING_CHECK_TICKS = 10  # MuJoCo warnings are checked every 10 physics steps and at the end
NAN_ROW = -1  # setpoint row code of a NaN-reference tick (the table's appended NaN row)


def _flat(a: np.ndarray) -> Any:
    """A flat float/int memoryview of a C-contiguous array (writes go to the array)."""
    return memoryview(a).cast("B").cast(a.dtype.char)  # type: ignore[arg-type]


class ClosedLoop:
    """The per-tick loop; ``run`` returns the number of ticks simulated (state on the instance)."""

    def __init__(
        self, scn, ctrl, engine: SimEngine, source, mat, log, t_hold, hold, cmd, raise_on_warning
    ) -> None:
        self.scn, self.ctrl, self.engine = scn, ctrl, engine
        self.source, self.mat, self.log = source, mat, log
        self.t_hold, self.hold, self.cmd = t_hold, hold, cmd
        self.raise_on_warning = raise_on_warning
        self.approach_budget = scn.approach_timeout  # s (the runner sets Scenario.approach_budget)
        self.stroke_start = math.nan
        self.stroke_end = math.nan
        self.events: dict[str, float] = {}
        self.warnings: list[str] = []
        self.warning_count = 0
        self.surface_shift = 0.0
        self._names = engine.warning_names
        self._seen = np.zeros(len(self._names), dtype=np.int64)
        self._sp_row = np.zeros(log.capacity, dtype=np.int64)  # reference-table row per tick
        self._table: tuple[np.ndarray, np.ndarray] | None = None
        self._i_start: int | None = None  # tick the stroke started at
        # optional per-tick observer (e.g. sim/video.py's recorder): ``start(loop)`` returns
        # the first tick to observe, ``observe(i)`` (after tick i's physics and logs) the next
        self.observer: Any = None

    def _check_warnings(self, t: float) -> None:
        eng = self.engine
        num = np.asarray(eng.warning_number[: len(self._names)], dtype=np.int64)
        new = num - self._seen
        if not new.any() and abs(eng.time - t) < 0.5 * eng.dt:
            return
        names = [f"{self._names[k]}×{int(new[k])}" for k in np.flatnonzero(new)]
        if not names:
            names = [f"simulation reset ({eng.name} time {eng.time:.4f} s, expected {t:.4f} s)"]
            self.warning_count += 1
        self.warning_count += int(new.sum())
        self._seen = num.copy()
        msg = f"t = {t:.4f} s: " + ", ".join(names)
        self.warnings.append(msg)
        if self.raise_on_warning:
            raise SimulationError(f"{eng.name} warning in scenario {self.scn.name!r} at {msg}")
        eng.time = t  # keep the clocks aligned after a reset

    def _surface_faults(self, s: float, t: float, rm_at: float, step_at: float) -> float:
        """Apply the surface faults due at stroke time ``s``; the next one's time (inf: none)."""
        scn = self.scn
        if s >= rm_at and "surface_removed" not in self.events:
            self.engine.remove_surface()
            self.events["surface_removed"] = t
        if s >= step_at and "surface_step" not in self.events:
            self.engine.move_surface(scn.surface_step[1])
            self.surface_shift += scn.surface_step[1]
            self.events["surface_step"] = t
        pending = [
            x
            for x, name in ((rm_at, "surface_removed"), (step_at, "surface_step"))
            if name not in self.events
        ]
        return min(pending, default=math.inf)

    def run(self, n_max: int, bar, table) -> int:
        """Simulate up to ``n_max`` ticks (``table``: from ``runner.reference_grid``)."""
        scn, ctrl, eng, source, mat, log = (
            self.scn,
            self.ctrl,
            self.engine,
            self.source,
            self.mat,
            self.log,
        )
        nv = eng.nv
        dt = eng.dt
        hold = self.hold
        tab_p, tab_v, tab_a, tab_f, k_end = table
        self._table = (tab_p, tab_v)
        step1, step2, step = eng.step1, eng.step2, eng.step
        # mj_step1 (kinematics, collisions) before the controller only when the force source
        # reads kinematics at its read (the joint-torque source's Jacobian) or an inner-loop
        # command mode does in ``actuate``; else one mj_step
        split = getattr(source, "reads_kinematics", True) or (
            self.cmd.inner_loop and getattr(self.cmd, "reads_kinematics", True)
        )
        if eng.split_required:
            split = True  # e.g. MuJoCo's RK4: mj_step1 + mj_step2 is not mj_step
        qpos, qvel, ctrl_in = eng.qpos, eng.qvel, eng.ctrl
        mq, mv, mctrl = _flat(qpos), _flat(qvel), _flat(ctrl_in)
        m_pen_force = _flat(eng.pen_force)
        m_tip = _flat(eng.tip_pos)
        m_rot = _flat(eng.tip_rot)
        tip_row = eng.tip_pos
        n_real = eng.surface.normal
        o_real = eng.surface.origin
        warn_num = eng.warning_number  # a persistent (strided) view of the counters
        tol_t = 0.5 * dt
        # logs: flat memoryviews of the preallocated arrays
        lq, lv, ltau = _flat(log.q), _flat(log.v), _flat(log.tau)
        ltip, lrot = _flat(log.tip_pos), _flat(log.tip_rot)
        lstatus, lphase = _flat(log.status), _flat(log.phase)
        lflags = _flat(log.flags)
        lmf, lmt = _flat(log.measured_force), _flat(log.measured_tangential)
        lcw = _flat(log.contact_world)
        lspf, lspt = _flat(log.setpoint_force), _flat(log.setpoint_t)
        lrow = _flat(self._sp_row)
        tau_log = log.tau
        status_code, phase_code = STATUS_CODE, PHASE_CODE
        has_phase = hasattr(ctrl, "phase")
        ctrl_step = ctrl.step
        cmd = self.cmd
        cmd_set = cmd.set
        fast_torque = type(cmd) is TorqueCommand  # inline its set: ctrl ← τ, log τ from ctrl
        inner = cmd.inner_loop
        actuate = cmd.actuate
        read, record = source.read, source.record
        has_tan = source.has_tangential
        src_tan = getattr(source, "tangential_out", None)  # the (2,) array ``read`` hands out
        if not (
            isinstance(src_tan, np.ndarray) and src_tan.shape == (2,) and src_tan.dtype == float
        ):
            src_tan = None
        m_src_tan = None if src_tan is None else _flat(src_tan)
        mat_period, capture = mat.period, eng.capture_mat
        nan2 = np.full(2, np.nan)
        nan2.setflags(write=False)
        frozen_tan = np.zeros(2)
        frozen_f = 0.0
        q_ro, v_ro = qpos.view(), qvel.view()
        q_ro.setflags(write=False)
        v_ro.setflags(write=False)
        state = RobotState(q=q_ro, v=v_ro, force=0.0, tangential=None, t=0.0)
        sp = Setpoint(p=tab_p[0], v=tab_v[0], a=tab_a[0], force=tab_f[0], t=0.0)
        sp_row = 0  # the table row sp's arrays are views of (NAN_ROW: NaN)
        eps = FAULT_EPS_S
        inf = math.inf
        drop_lo, drop_hi, stale_lo, stale_hi, nan_lo, nan_hi = (
            x
            for w in (scn.sensor_dropout, scn.stale_reference, scn.nan_reference)
            for x in ((inf, inf) if w is None else (w[0] - eps, w[1] - eps))
        )
        drop_nan = scn.sensor_dropout_mode == "nan"
        freeze = scn.sensor_dropout is not None and not drop_nan
        fstep_at, fstep_f = (inf, 0.0) if scn.force_step is None else scn.force_step
        fstep_at -= eps
        rm_at = inf if scn.surface_removed_at is None else scn.surface_removed_at - eps
        step_at = inf if scn.surface_step is None else scn.surface_step[0] - eps
        next_fault = min(rm_at, step_at)
        fault_s = min(drop_lo, stale_lo, nan_lo, fstep_at)  # all >= -eps
        lift, clearance, settle = ContactPhase.LIFT, scn.lift_clearance, scn.settle_time
        approach_timeout = self.approach_budget
        events = self.events
        started = False
        i_start = 0
        k = 0  # ticks since the stroke start
        s = -1.0  # stroke clock, s (negative: not started)
        ended = False
        t_end = inf
        ph = None
        last_status, status_c = None, 0
        last_ph, phase_c = None, NO_PHASE
        next_ctrl = 0
        next_warn = 0
        next_mat = 0
        next_bar = 0 if bar is not None else -1
        observer = self.observer
        next_obs = observer.start(self) if observer is not None else -1
        for i in range(n_max):
            t = i * dt
            if started:
                k = i - i_start
                s = k * dt
                if s >= next_fault:
                    next_fault = self._surface_faults(s, t, rm_at, step_at)
            if split:
                step1()
            a = i * nv
            b = a + nv
            lq[a:b] = mq
            lv[a:b] = mv
            if i == next_ctrl:
                next_ctrl += hold
                f, tan = read(i)
                timed = s >= fault_s  # a timed fault may be active (s < 0 before the stroke)
                if timed and drop_lo <= s < drop_hi:
                    events.setdefault("sensor_dropout", t)
                    if drop_nan:
                        f, tan = math.nan, (nan2 if has_tan else None)
                    else:
                        f, tan = frozen_f, (frozen_tan if has_tan else None)
                elif freeze:  # remember the last good reading for a frozen dropout
                    frozen_f = f
                    if tan is not None:
                        frozen_tan[:] = tan
                state.force, state.tangential, state.t = f, tan, t
                if timed and stale_lo <= s < stale_hi:
                    events.setdefault("stale_reference", t)
                else:
                    row = k if k < k_end else k_end
                    if row != sp_row:
                        sp.p, sp.v, sp.a = tab_p[row], tab_v[row], tab_a[row]
                        sp_row = row
                    sp.force = tab_f[row]
                    sp.t = t
                    if started and row == k_end:  # the clock reached the reference's end
                        sp.force = 0.0
                        if not ended:
                            ended = True
                            self.stroke_end = t_end = t
                    elif timed and s >= fstep_at:
                        sp.force = fstep_f
                        events.setdefault("force_step", t)
                    if timed and nan_lo <= s < nan_hi:
                        sp.p = sp.v = sp.a = nan2
                        sp_row = NAN_ROW
                        sp.force = math.nan
                        events.setdefault("nan_reference", t)
                out = ctrl_step(state, sp)
                if fast_torque:
                    tau = out.tau
                    if getattr(tau, "shape", None) != (nv,):
                        cmd_set(out, ctrl_in)  # raises with the message of TorqueCommand
                    ctrl_in[...] = tau  # (faster than [:] for a NumPy source)
                    ltau[a:b] = mctrl
                else:
                    tau_log[i] = cmd_set(out, ctrl_in)
                st = out.status
                if st is not last_status:
                    last_status, status_c = st, status_code[st]
                lstatus[i] = status_c
                lflags[i] = getattr(out, "flags", 0)
                ph = ctrl.phase if has_phase else None
                if ph is not last_ph:
                    last_ph, phase_c = ph, (NO_PHASE if ph is None else phase_code[ph])
                lphase[i] = phase_c
                lmf[i] = f
                if tan is src_tan:  # the source's own buffer: a plain memory copy
                    lmt[2 * i : 2 * i + 2] = m_src_tan
                elif tan is None:
                    lmt[2 * i] = lmt[2 * i + 1] = math.nan
                else:
                    lmt[2 * i], lmt[2 * i + 1] = tan.tolist()
                lrow[i] = sp_row
                lspf[i] = sp.force
                lspt[i] = math.nan if sp.t is None else sp.t
                if not started and ph not in HOLD_PHASES:
                    started = True
                    i_start = self._i_start = i
                    s = 0.0
                    self.stroke_start = t
            if inner:
                actuate(eng)
            if split:
                step2()
            else:
                step()  # = step1 + step2 for this engine, one call
            if i == next_warn:
                next_warn += WARNING_CHECK_TICKS
                if any(warn_num.tolist()) or abs(eng.time - t - dt) > tol_t:
                    self._check_warnings(t + dt)
            lcw[3 * i : 3 * i + 3] = m_pen_force  # MuJoCo's pen_contact sensor of this step
            record(i)
            ltip[3 * i : 3 * i + 3] = m_tip
            lrot[9 * i : 9 * i + 9] = m_rot
            if i == next_mat:
                next_mat += mat_period
                capture(mat, t)
            if i == next_bar:
                next_bar += PROGRESS_EVERY
                bar.update(PROGRESS_EVERY)
            if i == next_obs:
                next_obs = observer.observe(i)
            if ended:
                if ph is lift:
                    h = float((tip_row - o_real) @ n_real) - self.surface_shift
                    if h >= clearance:
                        return self._finish(i + 1)
                if t - t_end >= settle:
                    return self._finish(i + 1)
            elif not started and t >= approach_timeout:
                return self._finish(i + 1)
        return self._finish(n_max)

    def _finish(self, n: int) -> int:
        """Final warning check, then the logs that follow from the tick index."""
        dt = self.engine.dt
        t = n * dt
        eng = self.engine
        if any(eng.warning_number.tolist()) or abs(eng.time - t) > 0.5 * dt:
            self._check_warnings(t)
        log = self.log
        ticks = np.arange(n)
        log.t[:n] = ticks * dt
        log.ctrl_tick[: n : self.hold] = True
        frames = self.mat.frame_sum
        log.mat_force[:n] = frames[ticks // self.mat.period]
        # the reference clock: held at t_hold up to the stroke's first tick, then t_hold + s
        log.ref_clock[:n] = self.t_hold
        if self._i_start is not None and self._i_start + 1 < n:
            k = np.arange(1, n - self._i_start)
            log.ref_clock[self._i_start + 1 : n] = self.t_hold + k * dt
        if self._table is not None:
            tab_p, tab_v = self._table
            rows = self._sp_row[:n]
            log.setpoint_p[:n] = tab_p[rows]
            log.setpoint_v[:n] = tab_v[rows]
        return n
