"""QP solvers on the controller's own QPs: record the sequence a drawing run solves, replay it.

Usage:
    python -m benchmarks.qp_solvers            # full run (~4 min on a quiet machine)
    python -m benchmarks.qp_solvers --quick    # shorter runs, 1 repetition (~25 s)

Two sequences are recorded in closed loop with the Kinova Gen2 and the pure-Pinocchio
rigid-contact plant (``kdtransfer.sim.rigid_contact``), through a backend wrapper that copies
every QP the controller hands to its persistent ProxSuite solver, in order (relaxed re-solves
included):

* **nominal**: approach, press 8 N, min-jerk line of 10 cm, release;
* **stressed**: 30 N (cap 40 N), wrist torques limited to 3 N·m, torque rates at 20 %, joints
  1, 4, 6 confined to ±0.05 rad around the start posture and joints 2, 3, 5 to the range a
  12 cm stroke needs + 0.05 rad, a 12 cm line in 1 s: many active bounds, and some infeasible
  QPs (after which the controller re-solves with its acceleration bounds relaxed).

Each sequence is replayed, in the recorded order, through: ProxSuite persistent and
warm-started (the controller's backend), ProxSuite persistent without warm start, ProxSuite
rebuilt every tick, every solver ``qpsolvers`` has installed (dense inputs, as a user would
call it; proxqp with the controller's eps_abs = 1e-9, eps_rel = 0, max_iter = 200, the others
with their defaults), DAQP through its own API, and ``casadi.conic`` with the QP plugins
shipped in the casadi wheel. Variants are interleaved over repetitions; each tick's time is the
best over repetitions (the machine is shared with other jobs).

Reference: ProxSuite at eps_abs = 1e-11, then the KKT system on its active set solved with
LAPACK (accepted when it is primal and dual feasible to 1e-9), DAQP's active set if ProxSuite
fails. A QP that both report infeasible counts as infeasible and is left out of the error
statistics (the table lists how often each solver still claims success on those).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import gc
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
import qpsolvers
from proxsuite import proxqp

import kdtransfer as kd
from benchmarks.common import (
    SGM_SHIFT_US,
    DrawingRun,
    QPSequence,
    Report,
    aligned_copy,
    best_of_reps,
    drawing_run,
    fmt,
    info_array,
    nominal_length,
    pct,
    quiet_native_output,
    recording_controller,
    shifted_geomean,
)
from kdtransfer.control import PhaseSettings
from kdtransfer.control.hybrid.solvers import (
    DaqpBackend,
    ProxSuiteBackend,
    ProxSuiteRebuiltBackend,
    QPBackend,
)

NAME = "qp_solvers"
NAN = float("nan")
REF_EPS = 1e-11
FEAS_TOL = 1e-9
CASADI_PLUGINS = ("qpoases", "osqp", "daqp", "proxqp")
# the stressed run
STRESS_FORCE_N = 30.0  # N, with a force cap of 40 N
STRESS_FORCE_RATE = 60.0  # N/s (default 20): the force ramp pushes the torque-rate bounds
STRESS_LENGTH_M = 0.12  # m, drawn in 1 s
STRESS_RANGE_RAD = 0.05  # rad of joint range beyond the stroke's (joints 1, 4, 6: around q0)
STRESS_WRIST_TORQUE_NM = 3.0  # N·m on joints 4-6 (safety limit 5.78)
STRESS_TORQUE_RATE_FRACTION = 0.2  # of the Gen2's torque-rate limits
# qpsolvers' proxqp gets the controller backend's settings, iteration limit included: with
# ProxSuite's default max_iter it took 35-50 s to give up on some infeasible stressed QPs.
QPSOLVERS_OPTIONS: dict[str, dict[str, Any]] = {
    "proxqp": {"eps_abs": 1e-9, "eps_rel": 0.0, "max_iter": 200}
}


# --------------------------------------------------------------------------- sequences
def stressed_gen2(q_start: np.ndarray, q_end: np.ndarray) -> kd.robot.RobotModel:
    """A Gen2 with tight limits around a stroke from posture ``q_start`` to ``q_end``.

    Joints 2, 3, 5 (the ones the stroke moves) may use their range over the stroke + 0.05 rad,
    joints 1, 4, 6 only ±0.05 rad around the start; wrist torques 3 N·m; torque rates 20 %.
    """
    robot = kd.robot.kinova_gen2()
    lim = robot.limits
    lo = np.maximum(lim.position_lower, np.minimum(q_start, q_end) - STRESS_RANGE_RAD)
    hi = np.minimum(lim.position_upper, np.maximum(q_start, q_end) + STRESS_RANGE_RAD)
    fixed = [0, 3, 5]
    lo[fixed] = q_start[fixed] - STRESS_RANGE_RAD
    hi[fixed] = q_start[fixed] + STRESS_RANGE_RAD
    torque = lim.torque.copy()
    torque[3:] = STRESS_WRIST_TORQUE_NM
    robot.limits = dataclasses.replace(
        lim,
        position_lower=lo,
        position_upper=hi,
        torque=torque,
        torque_rate=STRESS_TORQUE_RATE_FRACTION * lim.torque_rate,
    )
    return robot


def _meta(run: DrawingRun, force: float, ticks: int) -> dict:
    """Run summary, plus what the ticks whose first QP failed cost the controller in the loop
    (``info['tick_us']``, measured while recording: a failed ProxSuite solve runs to max_iter,
    is retried from a cold start, then re-solved with relaxed acceleration bounds)."""
    tick = info_array(run.info, "tick_us")
    relaxed = np.array([bool(i.get("relaxed", False)) for i in run.info])
    return {
        "run": run.summary(force),
        "ticks": ticks,
        "relaxed_ticks": int(relaxed.sum()),
        "tick_relaxed_us": tick[relaxed],
        "tick_other_us": tick[~relaxed],
    }


def record_sequences(ticks: int | None, quick: bool) -> dict[str, tuple[QPSequence, dict]]:
    """Record the nominal and the stressed QP sequences (with a short description each)."""
    robot = kd.robot.kinova_gen2()
    n_nom, dur = nominal_length(quick, ticks)
    q0 = kd.control.start_posture(robot, xy=(-0.05, 0.0), height=0.003)
    ctrl = recording_controller(robot)
    nominal = drawing_run(robot, q0, ctrl, force=8.0, length=0.10, duration=dur, ticks=n_nom)
    out = {"nominal": (nominal.qps, _meta(nominal, 8.0, n_nom))}

    half = STRESS_LENGTH_M / 2
    q_start = kd.control.start_posture(robot, xy=(-half, 0.0), height=0.003)
    q_end = kd.control.start_posture(robot, xy=(half, 0.0), height=0.0, seed_q=q_start)
    stressed_robot = stressed_gen2(q_start, q_end)
    ctrl = recording_controller(
        stressed_robot, force_cap=40.0, phases=PhaseSettings(force_rate=STRESS_FORCE_RATE)
    )
    n_str = ticks or (1800 if quick else 3000)
    stressed = drawing_run(
        stressed_robot,
        q_start,
        ctrl,
        force=STRESS_FORCE_N,
        length=STRESS_LENGTH_M,
        duration=1.0,
        ticks=n_str,
    )
    out["stressed"] = (stressed.qps, _meta(stressed, STRESS_FORCE_N, n_str))
    return out


# --------------------------------------------------------------------------- reference
@dataclasses.dataclass
class Reference:
    x: list[np.ndarray | None]  # None: infeasible
    source: list[str]  # "kkt", "proxsuite", "infeasible"
    kkt_residual: np.ndarray  # max of stationarity, equality and bound residuals per QP
    active: np.ndarray  # number of active bounds per QP


def _kkt_on_active_set(H, g, A, b, lb, ub, x0, z0, tol=1e-9):
    """Solve the equality-constrained KKT system for the bounds active at (x0, z0).

    Returns (x, residual) if the result is primal and dual feasible, else None."""
    n = H.shape[0]
    scale_lo, scale_hi = tol * (1 + np.abs(lb)), tol * (1 + np.abs(ub))
    at_lo = (x0 - lb <= 1e3 * scale_lo) & (z0 < 0)
    at_hi = (ub - x0 <= 1e3 * scale_hi) & (z0 > 0)
    at_hi &= ~at_lo
    act = np.flatnonzero(at_lo | at_hi)
    m, k = A.shape[0], act.size
    kkt = np.zeros((n + m + k, n + m + k))
    kkt[:n, :n] = H
    kkt[:n, n : n + m] = A.T
    kkt[n : n + m, :n] = A
    E = np.zeros((k, n))
    E[np.arange(k), act] = 1.0
    kkt[:n, n + m :] = E.T
    kkt[n + m :, :n] = E
    rhs = np.concatenate([-g, b, np.where(at_lo[act], lb[act], ub[act])])
    sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    x, y, za = sol[:n], sol[n : n + m], sol[n + m :]
    z = np.zeros(n)
    z[act] = za
    res = residuals(H, g, A, b, lb, ub, x, y, z)
    sign_ok = np.all(z[at_lo] <= tol) and np.all(z[at_hi] >= -tol)
    if res <= 1e3 * tol and sign_ok:
        return x, res, k
    return None


def residuals(H, g, A, b, lb, ub, x, y, z) -> float:
    """max(‖Hx + g + Aᵀy + z‖∞, ‖Ax − b‖∞, worst bound violation), scaled by 1 + ‖x‖∞."""
    stat = np.abs(H @ x + g + A.T @ y + z).max()
    eq = np.abs(A @ x - b).max()
    bound = max(np.max(lb - x), np.max(x - ub), 0.0)
    return float(max(stat, eq, bound) / (1.0 + np.abs(x).max()))


def _proxsuite_reference(seq: QPSequence, H, g, A, b, lb, ub, max_iter: int):
    qp = proxqp.dense.QP(seq.n, seq.n_eq, 0, True)
    qp.settings.eps_abs, qp.settings.eps_rel = REF_EPS, 0.0
    qp.settings.max_iter, qp.settings.verbose = max_iter, False
    qp.init(H, g, A, b, None, None, None, l_box=lb, u_box=ub)
    qp.solve()
    ok = qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
    return ok, np.array(qp.results.x), np.array(qp.results.y), np.array(qp.results.z)


def reference_solutions(seq: QPSequence) -> Reference:
    """High-accuracy solutions: ProxSuite at eps 1e-11 polished by the KKT system on its
    active set. DAQP screens for infeasibility first (it decides in a few pivots where an
    iterative solver would run to its iteration limit); a QP is called infeasible only if
    ProxSuite (2000 iterations) fails as well."""
    xs, src, kres, nact = [], [], [], []
    for i in range(len(seq)):
        H, g, A, b, lb, ub = seq.problem(i)
        d = qpsolvers.solve_problem(qpsolvers.Problem(H, g, A=A, b=b, lb=lb, ub=ub), "daqp")
        ok, x, y, z = _proxsuite_reference(seq, H, g, A, b, lb, ub, 20000 if d.found else 2000)
        polished = _kkt_on_active_set(H, g, A, b, lb, ub, x, z) if ok else None
        if polished is None and d.found:
            polished = _kkt_on_active_set(H, g, A, b, lb, ub, d.x, np.asarray(d.z_box))
        if polished is not None:
            xs.append(polished[0])
            src.append("kkt")
            kres.append(polished[1])
            nact.append(polished[2])
        elif ok:
            xs.append(x)
            src.append("proxsuite")
            kres.append(residuals(H, g, A, b, lb, ub, x, y, z))
            nact.append(int(np.sum(np.abs(z) > 1e-9)))
        else:
            xs.append(None)
            src.append("infeasible")
            kres.append(np.nan)
            nact.append(-1)
    return Reference(xs, src, np.array(kres), np.array(nact))


# --------------------------------------------------------------------------- variants
class Variant:
    """A solver under test: ``solve`` returns (x, success, iterations or -1, in-solver µs or
    NaN), the last being the time the solver itself reports (wrappers excluded)."""

    name = "variant"
    note = ""
    noisy = False  # prints from native code (replayed with stdout silenced at the fd level)

    def reset(self) -> None:
        """Called before each replay of a sequence (fresh solver state)."""

    def solve(self, H, g, A, b, lb, ub) -> tuple[np.ndarray | None, bool, int, float]:
        raise NotImplementedError


class BackendVariant(Variant):
    """One of the controller's own backends (``control/solvers``)."""

    def __init__(self, name: str, make: Any, note: str) -> None:
        self.name, self.make, self.note = name, make, note
        self.backend: QPBackend | None = None

    def reset(self) -> None:
        self.backend = self.make()

    def solve(self, H, g, A, b, lb, ub):
        sol = self.backend.solve(H, g, A, b, lb, ub)
        return sol.x, sol.success, sol.iterations, NAN


class QpSolversVariant(Variant):
    """``qpsolvers.solve_problem`` with dense inputs (what a user of qpsolvers writes)."""

    def __init__(self, solver: str) -> None:
        self.solver = solver
        self.name = f"qpsolvers {solver}"
        self.options = QPSOLVERS_OPTIONS.get(solver, {})
        self.note = ", ".join(f"{k}={v}" for k, v in self.options.items()) or "defaults"

    def solve(self, H, g, A, b, lb, ub):
        try:
            problem = qpsolvers.Problem(H, g, A=A, b=b, lb=lb, ub=ub)
            sol = qpsolvers.solve_problem(problem, solver=self.solver, **self.options)
        except Exception:  # a solver error is a failed solve here
            return None, False, -1, NAN
        inner = getattr(sol, "solve_time", None)
        inner_us = 1e6 * inner if inner else NAN
        return sol.x, bool(sol.found), _qpsolvers_iterations(sol), inner_us


def _qpsolvers_iterations(sol: Any) -> int:
    ex = sol.extras or {}
    info = ex.get("info")
    if info is not None and hasattr(info, "iter"):
        return int(info.iter)
    if "iterations" in ex:
        return int(np.ravel(ex["iterations"])[0])
    return -1


class CasadiVariant(Variant):
    """``casadi.conic`` with a dense sparsity pattern, created once, called every tick."""

    def __init__(self, plugin: str, n: int, n_eq: int) -> None:
        import casadi

        self.casadi = casadi
        self.plugin = plugin
        self.name = f"casadi {plugin}"
        self.note = "conic, defaults"
        self.noisy = True  # qpOASES prints its infeasibility errors despite printLevel none
        self.n, self.n_eq = n, n_eq
        self.solver = None

    def reset(self) -> None:
        ca = self.casadi
        opts: dict[str, Any] = {"error_on_fail": False}
        if self.plugin == "qpoases":
            opts["printLevel"] = "none"
        elif self.plugin == "osqp":
            opts["osqp"] = {"verbose": False}
        sparsity = {
            "h": ca.Sparsity.dense(self.n, self.n),
            "a": ca.Sparsity.dense(self.n_eq, self.n),
        }
        with quiet_native_output():
            self.solver = ca.conic("qp", self.plugin, sparsity, opts)

    def solve(self, H, g, A, b, lb, ub):
        try:
            r = self.solver(h=H, g=g, a=A, lba=b, uba=b, lbx=lb, ubx=ub)
        except RuntimeError:
            return None, False, -1, NAN
        stats = self.solver.stats()
        it = int(stats.get("iter_count", -1))
        inner = stats.get("t_wall_solver", 0.0)
        inner_us = 1e6 * inner if inner else NAN
        return np.asarray(r["x"]).ravel(), bool(stats.get("success", False)), it, inner_us


class DaqpDirectVariant(Variant):
    """DAQP through its own Python API (``daqp.solve``) with preallocated bound and sense
    arrays: what a DAQP backend in ``control/solvers`` would cost."""

    def __init__(self, n: int, n_eq: int) -> None:
        import daqp

        self.daqp = daqp
        self.name = "daqp direct"
        self.note = "daqp.solve, bounds + equalities (sense 5), defaults"
        self.n = n
        self.upper = np.zeros(n + n_eq)
        self.lower = np.zeros(n + n_eq)
        self.sense = np.zeros(n + n_eq, dtype=np.intc)
        self.sense[n:] = 5  # equality constraints

    def solve(self, H, g, A, b, lb, ub):
        n = self.n
        self.upper[:n], self.upper[n:] = ub, b
        self.lower[:n], self.lower[n:] = lb, b
        x, _, flag, info = self.daqp.solve(H, g, A, self.upper, self.lower, self.sense)
        inner_us = 1e6 * (info.get("solve_time", 0.0) + info.get("setup_time", 0.0))
        return np.asarray(x), flag > 0, int(info.get("iterations", -1)), inner_us


def casadi_plugins(wanted: Sequence[str]) -> list[str]:
    try:
        import casadi
    except ImportError:
        return []
    return [p for p in wanted if casadi.has_conic(p)]


def make_variants(n: int, n_eq: int, quick: bool, only: Sequence[str] | None) -> list[Variant]:
    variants: list[Variant] = [
        BackendVariant(
            "proxsuite warm (ours)",
            lambda: ProxSuiteBackend(n, n_eq),
            "persistent dense QP, update + warm start, eps_abs 1e-9, rho 3e-8, max_iter 50/10",
        ),
        BackendVariant(
            "proxsuite persistent cold",
            lambda: ProxSuiteBackend(n, n_eq, warm_start=False),
            "persistent dense QP, update, equality-constrained initial guess",
        ),
        BackendVariant(
            "daqp persistent (DaqpBackend)",
            lambda: DaqpBackend(n, n_eq),
            "persistent daqp.Model, update + hot start, primal_tol 1e-9, iter_limit 200",
        ),
        BackendVariant(
            "proxsuite rebuilt",
            lambda: ProxSuiteRebuiltBackend(n, n_eq),
            "new dense QP object every tick, eps_abs 1e-9, rho 3e-8, max_iter 50/10",
        ),
    ]
    variants += [QpSolversVariant(s) for s in sorted(qpsolvers.available_solvers)]
    try:
        variants.append(DaqpDirectVariant(n, n_eq))
    except ImportError:
        pass
    plugins = casadi_plugins(CASADI_PLUGINS[:1] if quick else CASADI_PLUGINS)
    variants += [CasadiVariant(p, n, n_eq) for p in plugins]
    if only:
        variants = [v for v in variants if any(o in v.name for o in only)]
    return variants


# --------------------------------------------------------------------------- replay
@dataclasses.dataclass
class ReplayResult:
    times: np.ndarray  # (reps, ticks) µs
    ok: np.ndarray  # (ticks,) bool, from the last repetition
    iters: np.ndarray  # (ticks,)
    inner: np.ndarray  # (reps, ticks) in-solver µs (NaN: not reported)
    x: list[np.ndarray | None]


def _replay_once(
    seq: QPSequence, v: Variant, bufs: list, r: ReplayResult, rep: int, xs: list | None
) -> None:
    """One timed pass of ``v`` over ``seq``; solutions and statuses kept when ``xs`` is a list."""
    clock = time.perf_counter
    for i in range(len(seq)):
        for buf, a in zip(bufs, seq.problem(i), strict=True):
            buf[...] = a
        H, g, A, b, lb, ub = bufs
        t0 = clock()
        x, ok, it, inner = v.solve(H, g, A, b, lb, ub)
        r.times[rep, i] = (clock() - t0) * 1e6
        r.inner[rep, i] = inner
        if xs is not None:
            xs.append(None if x is None else np.array(x, dtype=float))
            r.ok[i] = ok and x is not None and bool(np.all(np.isfinite(x)))
            r.iters[i] = it


def replay_all(seq: QPSequence, variants: list[Variant], reps: int) -> dict[str, ReplayResult]:
    """Replay ``seq`` through every variant ``reps`` times, interleaving the variants.

    Each QP is first copied (untimed) into one set of persistent buffers that every solve
    receives, as the controller passes its own preallocated arrays every tick."""
    T = len(seq)
    bufs = [aligned_copy(a) for a in seq.problem(0)]
    res = {
        v.name: ReplayResult(
            np.full((reps, T), np.nan), np.zeros(T, bool), np.zeros(T), np.full((reps, T), NAN), []
        )
        for v in variants
    }
    for rep in range(reps):
        order = variants[rep % len(variants) :] + variants[: rep % len(variants)]
        for v in order:
            r = res[v.name]
            v.reset()
            last = rep == reps - 1
            xs = []
            quiet = quiet_native_output() if v.noisy else contextlib.nullcontext()
            gc.disable()
            try:
                with quiet:
                    _replay_once(seq, v, bufs, r, rep, xs if last else None)
            finally:
                gc.enable()
            if last:
                r.x = xs
    return res


def solver_table(
    seq: QPSequence, ref: Reference, results: dict[str, ReplayResult], variants: list[Variant]
) -> tuple[list[str], list[list[str]], dict[str, dict]]:
    feasible = np.array([x is not None for x in ref.x])
    headers = [
        "solver",
        "p50 µs",
        "p99 µs",
        "max µs",
        f"sgm{SGM_SHIFT_US:.0f} µs",
        "in-solver p50 µs",
        "ok %",
        "iters mean",
        "iters max",
        "err p50",
        "err max",
        "ok on infeas.",
        "infeas. p50 / max µs",
        "settings",
    ]
    rows, summary = [], {}
    for v in variants:
        r = results[v.name]
        t = best_of_reps(r.times)
        errs = np.full(len(seq), np.nan)
        for i, (x, xr) in enumerate(zip(r.x, ref.x, strict=True)):
            if xr is not None and x is not None and r.ok[i]:
                errs[i] = float(np.abs(x - xr).max())
        ok_rate = 100.0 * r.ok[feasible].mean() if feasible.any() else float("nan")
        claims = int(np.sum(r.ok[~feasible]))
        it = r.iters[r.iters >= 0]
        s = {
            "p50": pct(t, 50),
            "p99": pct(t, 99),
            "max": float(np.nanmax(t)),
            "sgm": shifted_geomean(t),
            "ok": ok_rate,
            "err_max": float(np.nanmax(errs)) if np.isfinite(errs).any() else float("nan"),
            "iters_mean": float(it.mean()) if it.size else float("nan"),
        }
        summary[v.name] = s
        rows.append(
            [
                v.name,
                fmt(s["p50"]),
                fmt(s["p99"]),
                fmt(s["max"]),
                fmt(s["sgm"]),
                fmt(pct(best_of_reps(r.inner), 50)) if np.isfinite(r.inner).any() else "–",
                fmt(ok_rate),
                fmt(s["iters_mean"]),
                fmt(float(it.max())) if it.size else "–",
                f"{pct(errs, 50):.1e}",
                f"{s['err_max']:.1e}",
                f"{claims}/{int((~feasible).sum())}",
                f"{fmt(pct(t[~feasible], 50))} / {fmt(float(np.max(t[~feasible])))}"
                if (~feasible).any()
                else "–",
                v.note,
            ]
        )
    return headers, rows, summary


def ratio_rows(summary: dict[str, dict]) -> list[list[str]]:
    ours = summary.get("proxsuite warm (ours)")
    rows = []
    if ours is None:
        return rows
    for other in ("proxsuite persistent cold", "proxsuite rebuilt", "qpsolvers proxqp"):
        if other in summary:
            o = summary[other]
            rows.append(
                [
                    f"{other} / warm",
                    fmt(o["p50"] / ours["p50"], 2),
                    fmt(o["sgm"] / ours["sgm"], 2),
                    fmt(o["p99"] / ours["p99"], 2),
                ]
            )
    return rows


# --------------------------------------------------------------------------- main
def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="shorter runs, one repetition")
    p.add_argument("--reps", type=int, default=None, help="repetitions (default 3, quick 1)")
    p.add_argument("--ticks", type=int, default=None, help="ticks of each recorded run")
    p.add_argument("--solvers", nargs="*", default=None, help="only variants matching these")
    p.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse(argv)
    reps = args.reps or (1 if args.quick else 3)
    warnings.filterwarnings("ignore", module="qpsolvers")
    report = Report(NAME, "QP solvers on the controller's recorded QP sequences", argv)
    sequences = record_sequences(args.ticks, args.quick)
    for label, (seq, meta) in sequences.items():
        ref = reference_solutions(seq)
        feasible = np.array([x is not None for x in ref.x])
        run = meta["run"]
        act = ref.active[ref.active >= 0]
        report.note(
            f"\n**{label}**: {len(seq)} QPs ({seq.n} variables, {seq.n_eq} equalities, "
            f"{seq.n} bounds) from {meta['ticks']} ticks; DRAW ticks {run['draw_ticks']}, "
            f"mean force in DRAW {fmt(run.get('force_mean', float('nan')), 2)} N; "
            f"active bounds per QP: mean {fmt(float(act.mean()) if act.size else np.nan, 2)}, "
            f"max {int(act.max()) if act.size else 0}; infeasible QPs {int((~feasible).sum())}; "
            f"reference via KKT on the active set for {ref.source.count('kkt')}, "
            f"ProxSuite 1e-11 for {ref.source.count('proxsuite')}; reference KKT residual max "
            f"{np.nanmax(ref.kkt_residual):.1e}."
        )
        if meta["relaxed_ticks"]:
            r_us, o_us = meta["tick_relaxed_us"], meta["tick_other_us"]
            report.note(
                f"In the loop, {meta['relaxed_ticks']} ticks had a failed first QP (relaxed "
                f"re-solve): their controller tick took median {fmt(pct(r_us, 50))} µs, max "
                f"{fmt(float(np.nanmax(r_us)))} µs, against median {fmt(pct(o_us, 50))} µs on "
                "the other ticks (info['tick_us'] while recording)."
            )
        variants = make_variants(seq.n, seq.n_eq, args.quick, args.solvers)
        results = replay_all(seq, variants, reps)
        headers, rows, summary = solver_table(seq, ref, results, variants)
        report.table(
            f"{label}: solve time per QP (best of {reps} interleaved repetitions per tick), "
            "success and error ‖x − x_ref‖∞ against the reference",
            headers,
            rows,
        )
        rr = ratio_rows(summary)
        if rr:
            report.table(
                f"{label}: ratios against the warm-started persistent ProxSuite (> 1: ours faster)",
                ["ratio", "p50", f"sgm{SGM_SHIFT_US:.0f}", "p99"],
                rr,
            )
    report.write(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
