"""Start posture by inverse kinematics with mink: the pen tip at a surface point, pen
perpendicular to the surface.

mink solves a sequence of differential-IK QPs (here through the ``daqp`` backend, a dual
active-set solver that is exact and fast on these small problems) on the MuJoCo model of the
given arm (:func:`kdtransfer.robot.mujoco_model.mujoco_model`, generated from the same
Pinocchio model, so the IK's tip is the controller's tip). The target is the tip frame at
``surface.to_world((x, y, height))`` with orientation ``surface.tool_rotation(yaw)`` (tip z axis
= −n̂: the pen perpendicular to the surface, pointing into it). Joint limits enter as
``mink.ConfigurationLimit``; a posture task towards the seed keeps the solution in the seed's
basin, away from the wrist and elbow singularities, until the tip is within 1 mm.

A target farther from the first joint than the summed link lengths is refused at once.
Seeds, tried in order until one gives a valid posture: ``seed_q`` if given, else the robot's
``ik_seed`` (its drawing posture, when its constructor knows one), then the middle of the joint
ranges, then ``RANDOM_SEEDS`` uniform random postures inside the limits (fixed generator seed,
so the result is deterministic). A posture is valid when the tip error is below ``tol``, every
joint is inside its limits and σ_min of the tip Jacobian is at least ``MIN_SINGULAR_VALUE``.
"""

from __future__ import annotations

import mink
import numpy as np

from kdtransfer.exceptions import ParameterError, WorkspaceError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.kinova import DRAWING_Q
from kdtransfer.robot.model import RobotModel
from kdtransfer.robot.mujoco_model import mujoco_model

# The Gen2's seed and posture reference (elbow up, wrist bent so the pen points down).
DRAWING_SEED_Q = DRAWING_Q
IK_DT = 0.02  # s, integration step of the differential-IK iterations
MIN_SINGULAR_VALUE = 0.05  # σ_min of the tip Jacobian accepted at the start posture
RANDOM_SEEDS = 6  # random seeds tried after the robot's own and the mid-range posture
SEED_RNG = 0  # generator seed of the random seeds
SEED_LIMIT_MARGIN = 0.1  # rad, random and mid-range seeds stay this far inside the limits


def _seeds(robot: RobotModel, seed_q: FloatArray | None) -> list[FloatArray]:
    lo, hi = robot.limits.position_lower, robot.limits.position_upper
    if seed_q is not None:
        seed = np.asarray(seed_q, dtype=float)
        if seed.shape != (robot.nv,) or not np.all(np.isfinite(seed)):
            raise ParameterError(
                f"seed_q must be {robot.nv} finite joint angles (rad), got shape {seed.shape}"
            )
        return [seed]
    seeds = [] if robot.ik_seed is None else [np.asarray(robot.ik_seed, dtype=float)]
    margin = np.minimum(SEED_LIMIT_MARGIN, 0.25 * (hi - lo))
    seeds.append(0.5 * (lo + hi))
    rng = np.random.default_rng(SEED_RNG)
    seeds += [rng.uniform(lo + margin, hi - margin) for _ in range(RANDOM_SEEDS)]
    return seeds


def _chain_length(robot: RobotModel) -> float:
    """Upper bound of the tip's distance from the first joint: Σ of the joint-to-joint
    distances after it plus the last joint to the tip, m."""
    model = robot.model
    total = sum(
        float(np.linalg.norm(model.jointPlacements[j].translation)) for j in range(2, model.njoints)
    )
    return total + float(np.linalg.norm(model.frames[robot.tip_frame_id].placement.translation))


def _solve(model, seed, target, tol, max_iter) -> tuple[FloatArray, float]:
    cfg = mink.Configuration(model)
    cfg.update(seed.copy())
    tip = mink.FrameTask("pen_tip", "site", position_cost=1.0, orientation_cost=0.5)
    tip.set_target(target)
    posture = mink.PostureTask(model, cost=1e-3)
    posture.set_target(seed)
    limits = [mink.ConfigurationLimit(model)]
    err = np.inf
    tasks: list[mink.Task] = [tip, posture]
    for _ in range(max_iter):
        vel = mink.solve_ik(cfg, tasks, IK_DT, "daqp", damping=1e-4, limits=limits)
        cfg.integrate_inplace(vel, IK_DT)
        err = float(np.linalg.norm(tip.compute_error(cfg)))
        if err < 1e-3:
            tasks = [tip]  # near the goal: drop the posture pull so the tip error reaches tol
        if err < tol:
            break
    return np.array(cfg.q[: model.nv]), err


def start_posture(
    robot: RobotModel,
    surface: SurfaceFrame | None = None,
    xy: FloatArray | tuple[float, float] = (0.0, 0.0),
    height: float = 0.02,
    yaw: float = 0.0,
    seed_q: FloatArray | None = None,
    tol: float = 1e-6,
    max_iter: int = 800,
    tool_axis: str | None = None,
) -> FloatArray:
    """Joint angles (rad) that put ``robot``'s tip ``height`` m above surface point ``xy`` (m,
    surface frame) with the pen perpendicular to ``surface`` (default: the robot's
    ``default_surface()``), rotated by ``yaw`` rad about the pen axis. ``tool_axis``: the tip
    axis that points into the surface (:meth:`SurfaceFrame.tool_rotation`; default: the
    robot's ``tool_axis``, "z" for a pen).

    Raises WorkspaceError (a KdTransferError) when no seed gives a valid posture (see the module
    docstring): the point is outside the arm's reachable workspace with the pen perpendicular,
    or only reachable at a joint limit or near a singularity; the message gives each failure.
    """
    if not isinstance(robot, RobotModel):
        raise ParameterError(f"robot must be a kdtransfer RobotModel, got {type(robot).__name__}")
    surface = robot.default_surface() if surface is None else surface
    if not isinstance(surface, SurfaceFrame):
        raise ParameterError(f"surface must be a SurfaceFrame, got {type(surface).__name__}")
    tool_axis = robot.tool_axis if tool_axis is None else tool_axis
    model = mujoco_model(robot)
    target = mink.SE3.from_rotation_and_translation(
        mink.SO3.from_matrix(surface.tool_rotation(yaw, tool_axis)),
        surface.to_world(np.array([xy[0], xy[1], height])),
    )
    point = surface.to_world(np.array([xy[0], xy[1], height]))
    where = tuple(float(c) for c in xy)
    reach = _chain_length(robot)
    shoulder = robot.model.jointPlacements[1].translation
    if float(np.linalg.norm(point - shoulder)) > reach:
        raise WorkspaceError(
            f"{robot.name}: surface point {where} at height {height} m (world "
            f"{np.round(point, 4).tolist()}) is {np.linalg.norm(point - shoulder):.3f} m from the "
            f"first joint, beyond the arm's reach ({reach:.3f} m, the summed link lengths): "
            "outside the reachable workspace"
        )
    failures = []
    for seed in _seeds(robot, seed_q):
        q, err = _solve(model, seed, target, tol, max_iter)
        if err >= tol:
            failures.append(f"tip error {err:.2e} m·rad ≥ tol {tol:.0e}")
            continue
        if not robot.within_limits(q):
            failures.append(f"posture {np.round(q, 3).tolist()} outside the joint limits")
            continue
        sigma = float(np.linalg.svd(robot.tip_jacobian(q), compute_uv=False).min())
        if sigma < MIN_SINGULAR_VALUE:
            failures.append(f"σ_min(J) = {sigma:.3f} < {MIN_SINGULAR_VALUE} (near a singularity)")
            continue
        return q
    raise WorkspaceError(
        f"{robot.name}: no start posture with the tip's {tool_axis} axis into the surface (normal "
        f"{np.round(surface.normal, 3).tolist()}) at surface point {where}, height {height} m "
        f"(world {np.round(point, 4).tolist()}): is it inside the arm's reachable workspace? Tried "
        f"{len(failures)} seeds: " + "; ".join(failures)
    )
