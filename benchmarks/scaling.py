"""Tick time against the number of joints: the same controller on other example-robot-data arms.

Usage:
    python -m benchmarks.scaling            # full run (~1.5 min)
    python -m benchmarks.scaling --quick    # shorter runs (~10 s)

Arms: the Kinova Gen2 (6 DoF, the project's robot), the UR5 (6 DoF, a 15 cm pen on ``tool0``)
and the Franka Panda (7 DoF, fingers locked with ``pin.buildReducedModel``, pen 7 cm beyond the
hand's TCP), built by :mod:`kdtransfer.robot.generic` with their URDF limits. Each draws the
nominal stroke (approach, press 8 N, 10 cm min-jerk line, release) in closed loop on the
rigid-contact plant of ``kdtransfer.sim.rigid_contact``, from a start posture found by inverse
kinematics (mink for the Gen2, whose MJCF exists; a damped-least-squares IK on the Pinocchio
model for the others). The recorded ticks are then replayed, interleaved over arms and
repetitions, through the shipped controller and the naive baseline of ``controller_tick.py``.

Last, each arm draws in MuJoCo (``kd.sim.simulate`` with ``Scenario.line_drawing(robot=...,
surface=...)``: the arm's own generated MJCF, the hybrid controller at 1 kHz, wrist sensor) and
the closed-loop real-time factor (simulated s / wall s of the loop) is reported per arm, best of
the repetitions, against the Gen2's in the same process.
"""

from __future__ import annotations

import argparse
import gc
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import kdtransfer as kd
from benchmarks.common import (
    DrawingRun,
    Report,
    drawing_run,
    fmt,
    nominal_length,
    pct,
    recording_controller,
    replay,
)
from benchmarks.controller_tick import NaiveController
from kdtransfer.control import SurfaceFrame
from kdtransfer.exceptions import KdTransferError
from kdtransfer.robot.generic import panda, ur5

NAME = "scaling"
START_XY = (-0.05, 0.0)  # m, surface frame: start of the line
START_HEIGHT = 0.003  # m above the surface
IK_LIMIT_MARGIN = 0.05  # rad kept from the joint limits by the IK
MIN_SIGMA = 0.05  # smallest singular value of the tip Jacobian accepted at the start


@dataclass
class Arm:
    name: str
    robot: kd.robot.RobotModel
    surface: SurfaceFrame
    q0: np.ndarray


def dls_ik(
    robot: kd.robot.RobotModel,
    target: pin.SE3,
    q_seed: np.ndarray,
    iters: int = 500,
    damping: float = 1e-3,
    gain: float = 0.5,
    null_gain: float = 0.1,
    tol: float = 1e-9,
) -> np.ndarray:
    """Damped-least-squares IK for the tip pose ``target`` (world frame).

    e = log₆(T_tip⁻¹ T_target) (tip-local twist), J the tip Jacobian in the LOCAL frame,
    Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e + (I − J⁺ J) k (q_seed − q), q ← clip(q + γ Δq) inside the joint
    limits shrunk by ``IK_LIMIT_MARGIN``. Raises KdTransferError if ‖e‖ stays above ``tol``
    or the result is within σ_min(J) < ``MIN_SIGMA`` of a singularity.
    """
    model, data, fid = robot.model, robot.model.createData(), robot.tip_frame_id
    lo = robot.limits.position_lower + IK_LIMIT_MARGIN
    hi = robot.limits.position_upper - IK_LIMIT_MARGIN
    q_seed = np.asarray(q_seed, dtype=float)
    q = np.clip(q_seed, lo, hi)
    err = np.inf
    for _ in range(iters):
        pin.framesForwardKinematics(model, data, q)
        e = pin.log6(data.oMf[fid].actInv(target)).vector
        err = float(np.linalg.norm(e))
        if err < tol:
            break
        J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL)
        dq = J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), e)
        dq += (np.eye(robot.nv) - np.linalg.pinv(J) @ J) @ (null_gain * (q_seed - q))
        q = np.clip(q + gain * dq, lo, hi)
    if err >= tol:
        raise KdTransferError(f"{robot.name}: IK did not converge (error {err:.1e})")
    sigma = np.linalg.svd(robot.tip_jacobian(q), compute_uv=False).min()
    if sigma < MIN_SIGMA:
        raise KdTransferError(f"{robot.name}: IK result near a singularity (σ_min {sigma:.3f})")
    return q


def _start(robot: kd.robot.RobotModel, surface: SurfaceFrame, seed: Sequence[float]) -> np.ndarray:
    p = surface.to_world(np.array([START_XY[0], START_XY[1], START_HEIGHT]))
    return dls_ik(robot, pin.SE3(surface.tool_rotation(0.0), p), np.asarray(seed, dtype=float))


def arms() -> list[Arm]:
    """The three arms with their surfaces and start postures (pen vertical, 3 mm above)."""
    gen2 = kd.robot.kinova_gen2()
    s_gen2 = SurfaceFrame()
    out = [
        Arm(
            "Kinova Gen2",
            gen2,
            s_gen2,
            kd.control.start_posture(gen2, s_gen2, xy=START_XY, height=START_HEIGHT),
        )
    ]
    # UR5: surface 45 cm ahead, 15 cm to the side of the base, at base height; elbow up,
    # wrist pointing down (shoulder_lift −π/2, elbow π/2, wrists −π/2).
    r, s = ur5(), SurfaceFrame(origin=np.array([0.45, 0.15, 0.0]))
    out.append(Arm("UR5", r, s, _start(r, s, [0.0, -1.57, 1.57, -1.57, -1.57, 0.0])))
    # Panda: surface 45 cm ahead at base height; seed = the SRDF's "default" posture.
    r, s = panda(), SurfaceFrame(origin=np.array([0.45, 0.0, 0.0]))
    out.append(Arm("Franka Panda", r, s, _start(r, s, [0, -0.785, 0, -2.356, 0, 1.571, 0.785])))
    return out


def measure(
    recorded: dict[str, DrawingRun], arm_by_name: dict[str, Arm], reps: int
) -> dict[str, dict]:
    """Interleaved replays (arms × {ours, naive} × reps); per tick the best repetition."""
    jobs = [(a, kind) for a in recorded for kind in ("ours", "naive")]
    walls: dict[tuple[str, str], list[np.ndarray]] = {j: [] for j in jobs}
    infos: dict[tuple[str, str], list[list[dict]]] = {j: [] for j in jobs}
    for rep in range(reps):
        order = jobs[rep % len(jobs) :] + jobs[: rep % len(jobs)]
        for name, kind in order:
            arm = arm_by_name[name]
            if kind == "ours":
                ctrl = kd.control.HybridForcePositionController(arm.robot, surface=arm.surface)
            else:
                ctrl = NaiveController(arm.robot, surface=arm.surface)
            gc.disable()
            try:
                w, inf = replay(ctrl, recorded[name])
            finally:
                gc.enable()
            walls[(name, kind)].append(w)
            infos[(name, kind)].append(inf)
    out: dict[str, dict] = {}
    for name in recorded:
        W = np.array(walls[(name, "ours")])
        best = np.argmin(W, axis=0)
        chosen = [infos[(name, "ours")][best[k]][k] for k in range(W.shape[1])]

        def col(key: str, chosen=chosen) -> np.ndarray:
            return np.array([float(i.get(key, np.nan)) for i in chosen])

        core = col("dynamics_us") + col("build_us") + col("solve_us")
        out[name] = {
            "wall": W.min(axis=0),
            "core": core,
            "dyn": col("dynamics_us"),
            "build": col("build_us"),
            "solve": col("solve_us"),
            "iters": col("iterations"),
            "naive": np.array(walls[(name, "naive")]).min(axis=0),
        }
    return out


def kernel_times(arm: Arm, run: DrawingRun, n: int = 500) -> float:
    """Median µs of ``pin.computeAllTerms`` on the run's first ``n`` states."""
    model, data = arm.robot.model, arm.robot.model.createData()
    ts = []
    for st in run.states[:n]:
        t0 = time.perf_counter()
        pin.computeAllTerms(model, data, st.q, st.v)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)) * 1e6


RTF_FORCE_N = 5.0  # N, the closed-loop MuJoCo runs: a 12 cm line at 5 N in 3 s (quick: 1 s)


def closed_loop_rtf(arm: Arm, duration: float, reps: int) -> dict[str, float]:
    """Best-of-``reps`` real-time factor of ``kd.sim.simulate`` on ``arm``, and its metrics.

    The line is 12 cm long in 3 s (shorter strokes: 4 cm per second of stroke); the arm starts
    5 mm above the surface.
    """
    scn = kd.sim.Scenario.line_drawing(
        force=RTF_FORCE_N,
        length=min(0.12, 0.04 * duration),
        duration=duration,
        robot=arm.robot,
        surface=arm.surface,
        start_height=0.005,
        settle_time=0.2,
    )
    best: dict[str, float] = {}
    for _ in range(reps):
        m = kd.sim.simulate(scn, seed=0).metrics
        if not best or m["rtf"] > best["rtf"]:
            best = dict(m)
    return best


def parse(argv: Sequence[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="shorter runs, fewer repetitions")
    p.add_argument("--reps", type=int, default=None, help="repetitions (default 3, quick 1)")
    p.add_argument("--ticks", type=int, default=None, help="ticks of each recorded run")
    p.add_argument("--out", default=None, help="results folder (default benchmarks/results)")
    return p.parse_args(argv)


def main(argv: Sequence[str] | None = None) -> int:
    args = parse(argv)
    reps = args.reps or (1 if args.quick else 3)
    ticks, duration = nominal_length(args.quick, args.ticks)
    report = Report(NAME, "Controller tick time against DoF (example-robot-data arms)", argv)
    arm_list = arms()
    by_name = {a.name: a for a in arm_list}
    recorded, runs_rows = {}, []
    for a in arm_list:
        ctrl = recording_controller(a.robot, surface=a.surface)
        run = drawing_run(
            a.robot,
            a.q0,
            ctrl,
            force=8.0,
            length=0.10,
            duration=duration,
            ticks=ticks,
            surface=a.surface,
        )
        recorded[a.name] = run
        s = run.summary(8.0)
        runs_rows.append(
            [
                a.name,
                a.robot.nv,
                fmt(s["ok"] * 100),
                s["draw_ticks"],
                fmt(s["force_mean"], 2),
                fmt(s.get("force_max_err", np.nan), 2),
                s.get("low_force_ticks", 0),
                fmt(s["path_rmse"] * 1e3, 3),
                fmt(float(np.abs(run.tau).max()), 2),
            ]
        )
    report.table(
        f"Closed-loop drawing runs ({ticks} ticks at 1 kHz, rigid-contact plant, 8 N, 10 cm)",
        [
            "arm",
            "nv",
            "OK ticks %",
            "DRAW ticks",
            "mean force N",
            "max |F − 8| N",
            "DRAW ticks F < 1 N",
            "x RMSE mm",
            "max |τ| N·m",
        ],
        runs_rows,
    )
    res = measure(recorded, by_name, reps)
    rows = []
    for a in arm_list:
        r = res[a.name]
        it = r["iters"][np.isfinite(r["iters"])]
        rows.append(
            [
                a.name,
                a.robot.nv,
                2 * a.robot.nv + 1,
                fmt(kernel_times(a, recorded[a.name])),
                fmt(pct(r["dyn"], 50)),
                fmt(pct(r["build"], 50)),
                fmt(pct(r["solve"], 50)),
                fmt(pct(r["core"], 50)),
                fmt(pct(r["core"], 99)),
                fmt(pct(r["wall"], 50)),
                fmt(float(it.mean()), 2) if it.size else "–",
                fmt(pct(r["naive"], 50)),
                fmt(pct(r["naive"], 50) / pct(r["wall"], 50), 2),
            ]
        )
    report.table(
        f"Tick time against DoF (µs, best of {reps} interleaved repetitions per tick)",
        [
            "arm",
            "nv",
            "QP vars",
            "computeAllTerms",
            "dynamics p50",
            "build p50",
            "solve p50",
            "dyn+build+solve p50",
            "p99",
            "step wall p50",
            "iters mean",
            "naive wall p50",
            "naive / ours",
        ],
        rows,
    )
    if args.ticks:
        rtf_duration = max(0.2, min(3.0, args.ticks / 1000.0))
    else:
        rtf_duration = 1.0 if args.quick else 3.0
    rtf = {a.name: closed_loop_rtf(a, rtf_duration, reps) for a in arm_list}
    base = rtf[arm_list[0].name]["rtf"]
    report.table(
        f"Closed-loop MuJoCo real-time factor per arm (kd.sim.simulate, 1 kHz, {RTF_FORCE_N:g} N "
        f"line in {rtf_duration:g} s, best of {reps})",
        [
            "arm",
            "nv",
            "simulated s",
            "RTF",
            "µs per 1 ms tick",
            f"RTF / {arm_list[0].name}",
            "force rel RMSE %",
            "path RMSE mm",
            "MuJoCo warnings",
        ],
        [
            [
                a.name,
                a.robot.nv,
                fmt(rtf[a.name]["sim_time"], 2),
                fmt(rtf[a.name]["rtf"], 1),
                fmt(1e3 / rtf[a.name]["rtf"], 1),
                fmt(rtf[a.name]["rtf"] / base, 2),
                fmt(100 * rtf[a.name]["force_rel_rmse"], 2),
                fmt(1e3 * rtf[a.name]["path_rmse"], 3),
                int(rtf[a.name]["mujoco_warnings"]),
            ]
            for a in arm_list
        ],
    )
    report.write(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
