"""Issue 10.1: the hybrid controller fuzzed with hypothesis (seeded, no example database).

A *case* is a short sequence of ticks (1-8) fed to one controller that is ``reset()`` at the
start of the case (built once per test; reset is what makes cases independent). On every tick:

* ``step`` returns a :class:`ControlOutput` (it never raises) and never takes its
  "internal error" fallback (that would be a bug caught by the last line of defence);
* τ has shape (nv,), is finite and |τ| ≤ ``robot.limits.torque``;
* |τ_k − τ_{k−1}| ≤ ``robot.limits.torque_rate`` · dt for every tick but the first after
  construction or ``reset()``: that tick has no previous command, and ``TorqueLimit`` (hybrid.py
  ``_emit`` → ``TorqueLimit.clip``/``fill`` with ``tau_prev is None``) applies only the ±τ̄ box;
* the status is a :class:`ControllerStatus`; it is ``INVALID_STATE`` / ``INVALID_SETPOINT``
  exactly when the oracle of ``controller_inputs`` says the input breaks the documented rules
  (including time going backwards), and never ``INVALID_*`` for valid input;
* for valid input the rate-limited force reference and the QP's force stay ≤ the force cap;
* the controller neither writes into its inputs nor keeps a reference to the returned τ.

Time stamps are fuzzed too: NaN, ±inf and non-numeric times are invalid (the first fuzzing run
found them accepted; ``test_known_controller_bugs.py`` keeps those findings as regressions).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from controller_inputs import (
    RECIPE_BITS,
    Clock,
    copy_inputs,
    make_tick,
    same_inputs,
    setpoint_invalid,
    state_invalid,
    time_invalid,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import kdtransfer as kd
from kdtransfer.control import ControllerStatus, ControlOutput, RobotState, Setpoint

INVALID = (ControllerStatus.INVALID_STATE, ControllerStatus.INVALID_SETPOINT)
CASES = {"fresh_1khz": 6000, "mid_stroke_1khz": 2000, "fresh_100hz": 2000}
BASE = settings(
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


class Oracle:
    """What the status of the next tick must be, from the documented rules and the history."""

    def __init__(self, limits) -> None:
        self.limits = limits
        self.last_state_t: float | None = None
        self.last_sp_t: float | None = None

    def expected(self, s: RobotState, sp: Setpoint) -> ControllerStatus | None:
        if state_invalid(s, self.limits) is not None:
            return ControllerStatus.INVALID_STATE
        if s.t is not None:
            if time_invalid(s.t):
                return ControllerStatus.INVALID_STATE
            if self.last_state_t is not None and s.t < self.last_state_t:
                return ControllerStatus.INVALID_STATE
            self.last_state_t = s.t
        if setpoint_invalid(sp) is not None:
            return ControllerStatus.INVALID_SETPOINT
        if sp.t is not None:
            if time_invalid(sp.t):
                return ControllerStatus.INVALID_SETPOINT
            if self.last_sp_t is not None and sp.t < self.last_sp_t:
                return ControllerStatus.INVALID_SETPOINT
            self.last_sp_t = sp.t
        return None


class Tally:
    """Counts and worst cases over all ticks of one test."""

    def __init__(self) -> None:
        self.cases = self.ticks = self.invalid = self.valid = self.valid_ok = 0
        self.torque_ratio = 0.0  # max |τ_i| / τ̄_i
        self.rate_ratio = 0.0  # max |Δτ_i| / (ρ_i dt)
        self.statuses: set[str] = set()
        self.step_s = 0.0


def check_tick(out, prev, ctrl, oracle_status, tally: Tally, before, s, sp) -> np.ndarray:
    lim = ctrl.robot.limits
    assert isinstance(out, ControlOutput)
    assert isinstance(out.status, ControllerStatus)
    assert isinstance(out.info, dict)
    reason = str(out.info.get("reason", ""))
    assert not reason.startswith("internal error"), reason
    tau = out.tau
    assert isinstance(tau, np.ndarray) and tau.shape == (ctrl.nv,) and tau.dtype == np.float64
    assert np.all(np.isfinite(tau)), tau
    assert np.all(np.abs(tau) <= lim.torque), (tau, lim.torque)
    tally.torque_ratio = max(tally.torque_ratio, float(np.max(np.abs(tau) / lim.torque)))
    if prev is not None:
        step = np.abs(tau - prev)
        bound = lim.torque_rate * ctrl.dt
        assert np.all(step <= bound * (1 + 1e-12)), (step, bound)
        tally.rate_ratio = max(tally.rate_ratio, float(np.max(step / bound)))
    if oracle_status is None:
        tally.valid += 1
        tally.valid_ok += out.status is ControllerStatus.OK
        assert out.status not in INVALID, (out.status, reason)
        if out.info["qp_status"]:
            assert out.info["f_ref"] <= ctrl.force_cap
            qf = out.info.get("qp_force", math.nan)
            assert math.isnan(qf) or qf <= ctrl.force_cap * (1 + 1e-6) + 1e-6, qf
    else:
        tally.invalid += 1
        assert out.status is oracle_status, (out.status, oracle_status, reason)
    assert same_inputs(before, s, sp), "step() wrote into its inputs"
    tally.statuses.add(out.status.value)
    kept = tau.copy()
    tau[:] = np.nan  # a controller that kept a reference to its output would now break
    return kept


def run_case(ctrl, oracle: Oracle, ticks, tally: Tally, prev=None) -> None:
    for s, sp in ticks:
        before = copy_inputs(s, sp)
        expected = oracle.expected(s, sp)
        t0 = time.perf_counter()
        out = ctrl.step(s, sp)
        tally.step_s += time.perf_counter() - t0
        prev = check_tick(out, prev, ctrl, expected, tally, before, s, sp)
        tally.ticks += 1
    tally.cases += 1


RECIPES = st.lists(st.integers(0, 2**RECIPE_BITS - 1), min_size=1, max_size=6)


def ticks_of(recipes: list[int], q_nominal: np.ndarray, clock: Clock):
    return [make_tick(r, q_nominal, clock) for r in recipes]


def _report(numbers, name: str, tally: Tally, target: int) -> None:
    assert tally.cases >= target, f"hypothesis ran {tally.cases} cases, expected {target}"
    # liveness: a controller that always held would pass every safety check above
    assert tally.valid > 0.2 * tally.ticks
    assert tally.valid_ok >= 0.5 * tally.valid, (tally.valid_ok, tally.valid)
    numbers[f"fuzz.{name}"] = {
        "cases": tally.cases,
        "ticks": tally.ticks,
        "invalid_ticks": tally.invalid,
        "valid_ticks": tally.valid,
        "valid_ticks_ok": tally.valid_ok,
        "max_torque_over_limit": round(tally.torque_ratio, 6),
        "max_rate_over_limit": round(tally.rate_ratio, 6),
        "statuses": sorted(tally.statuses),
        "step_wall_s": round(tally.step_s, 2),
    }


@pytest.mark.parametrize("dt, name", [(1e-3, "fresh_1khz"), (1e-2, "fresh_100hz")])
def test_fuzzed_tick_sequences_after_reset(robot, q_draw, reliability_numbers, dt, name):
    ctrl = kd.control.HybridForcePositionController(robot, dt=dt)
    tally = Tally()

    @settings(BASE, max_examples=CASES[name])
    @given(RECIPES)
    def case(recipes):
        ctrl.reset()
        run_case(ctrl, Oracle(robot.limits), ticks_of(recipes, q_draw, Clock(dt)), tally)

    case()
    _report(reliability_numbers, name, tally, CASES[name])


def _press(ctrl, q, n: int | None = None, force: float = 5.0):
    """Deterministic prelude: at rest on the mat, measured force ``force`` → contact phases
    (contact debounce + 2 ticks, so the phase machine reaches DRAW)."""
    n = ctrl.phase_settings.debounce + 2 if n is None else n
    out = None
    for k in range(n):
        t = k * ctrl.dt
        out = ctrl.step(
            RobotState(q, np.zeros(ctrl.nv), force, None, t),
            Setpoint(p=np.array([-0.05, 0.0]), force=force, t=t),
        )
    return out


def test_fuzzed_ticks_in_contact(robot, q_draw, reliability_numbers):
    """The same fuzzing, every case starting mid-stroke (phase DRAW, force reference 5 N)."""
    ctrl = kd.control.HybridForcePositionController(robot, dt=1e-3)
    tally = Tally()
    prelude_t = (ctrl.phase_settings.debounce + 1) * 1e-3

    @settings(BASE, max_examples=CASES["mid_stroke_1khz"])
    @given(RECIPES)
    def case(recipes):
        ctrl.reset()
        last = _press(ctrl, q_draw)
        assert last.status is ControllerStatus.OK and ctrl.phase is kd.control.ContactPhase.DRAW
        oracle = Oracle(robot.limits)
        oracle.last_state_t = oracle.last_sp_t = prelude_t
        ticks = ticks_of(recipes[:4], q_draw, Clock(1e-3, prelude_t))
        run_case(ctrl, oracle, ticks, tally, prev=last.tau)

    case()
    _report(reliability_numbers, "mid_stroke_1khz", tally, CASES["mid_stroke_1khz"])
