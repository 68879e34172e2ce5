"""Joint-speed feasibility of a drawing path: the fastest Cartesian speed the joints allow.

At a path point p (surface frame) with unit in-plane tangent d, the pen tip moves with world
velocity v = s · R_s [d, 0] (R_s the surface rotation, s the speed, m/s) while the pen stays
perpendicular to the surface. The joint velocity that does this is the minimum-norm solution,
weighted by the joint speed limits q̇̄ (W = diag(1/q̇̄)),

    q̇ = W⁻¹ (A W⁻¹)⁺ b,   A = [J_v ; C J_ω],   b = [v ; 0],

with J_v, J_ω the tip Jacobian's linear and angular rows (world frame, ``RobotModel.tip_jacobian``)
and C the rows of the constraint on the angular velocity: with ``yaw_free=False`` all three
(the pen's orientation is held, as the controller's posture task does), with ``yaw_free=True``
only the two perpendicular to the pen axis (rotation about the pen is free). q̇ is linear in s,
so the largest feasible speed is

    s_max(p, d) = 1 / max_i (|q̇_i(s = 1)| / q̇̄_i)    (m/s).

The posture at each point is found by Newton steps on the tip pose (pen perpendicular, the
given yaw), starting from :func:`kdtransfer.control.shared.start_posture` at the first point and
from
the previous point's solution after that. :func:`joint_speed_cap` wraps this as the
``speed_cap`` of :func:`kdtransfer.tracking.retime`, with a safety ``margin`` (the controller
needs headroom to correct errors).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from kdtransfer.exceptions import KdTransferError, ParameterError, ShapeError
from kdtransfer.interface.arrays import FloatArray
from kdtransfer.interface.surface import SurfaceFrame
from kdtransfer.robot.model import RobotModel

NEWTON_STEPS = 20  # at most, per point
NEWTON_TOL = 1e-9  # m / rad
DEFAULT_MARGIN = 0.9  # fraction of the joint speed limits a planned stroke may use


def posture_along(
    robot: RobotModel,
    surface: SurfaceFrame,
    points: FloatArray,
    yaw: float = 0.0,
    q0: FloatArray | None = None,
) -> FloatArray:
    """(n, nv) joint angles with the pen tip on each surface point, pen perpendicular.

    Raises:
        KdTransferError: the Newton steps do not reach ``NEWTON_TOL`` at some point.
    """
    from kdtransfer.control.shared.start_posture import start_posture

    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ShapeError(f"posture_along: points must be (n, 2) surface xy, got {pts.shape}")
    rot = surface.tool_rotation(yaw, robot.tool_axis)
    q = (
        start_posture(robot, surface, xy=pts[0], height=0.0, yaw=yaw)
        if q0 is None
        else np.array(q0, dtype=float)
    )
    out = np.zeros((pts.shape[0], robot.nv))
    for k, xy in enumerate(pts):
        target = pin.SE3(rot, surface.to_world(np.array([xy[0], xy[1], 0.0])))
        for _ in range(NEWTON_STEPS):
            pose = robot.tip_pose(q)
            err = np.concatenate(
                [target.translation - pose.translation, pin.log3(target.rotation @ pose.rotation.T)]
            )
            if np.linalg.norm(err) < NEWTON_TOL:
                break
            q = q + np.linalg.lstsq(robot.tip_jacobian(q), err, rcond=None)[0]
        else:
            raise KdTransferError(
                f"posture_along: no posture puts the pen on surface point {xy.tolist()} m "
                f"(pose error {np.linalg.norm(err):.1e} after {NEWTON_STEPS} Newton steps, "
                f"expected < {NEWTON_TOL})"
            )
        out[k] = q
    return out


def joint_speed_ratio(
    robot: RobotModel,
    surface: SurfaceFrame,
    q: FloatArray,
    tangent: ArrayLike,
    yaw_free: bool = False,
) -> FloatArray:
    """(nv,) |q̇_i| / q̇̄_i per m/s of tip speed along the in-plane ``tangent`` at posture ``q``
    (module docstring); the largest entry is 1 / s_max."""
    d = np.asarray(tangent, dtype=float)
    d = d / np.linalg.norm(d)
    J = robot.tip_jacobian(q)
    R = robot.tip_pose(q).rotation
    C = R[:, :2].T if yaw_free else np.eye(3)
    A = np.vstack([J[:3], C @ J[3:]])
    b = np.concatenate([surface.rotation @ np.array([d[0], d[1], 0.0]), np.zeros(C.shape[0])])
    w_inv = np.asarray(robot.limits.velocity, dtype=float)
    qd = w_inv * (np.linalg.pinv(A * w_inv) @ b)
    return np.abs(qd) / w_inv


def max_feasible_speed(
    robot: RobotModel,
    surface: SurfaceFrame,
    points: ArrayLike,
    tangents: ArrayLike,
    yaw: float = 0.0,
    yaw_free: bool = False,
    q0: FloatArray | None = None,
) -> FloatArray:
    """(n,) the largest tip speed (m/s) the joint speed limits allow at each surface point,
    moving along its tangent (module docstring)."""
    pts = np.asarray(points, dtype=float)
    tan = np.asarray(tangents, dtype=float)
    if tan.shape != pts.shape:
        raise ShapeError(f"max_feasible_speed: tangents {tan.shape} must match points {pts.shape}")
    qs = posture_along(robot, surface, pts, yaw, q0)
    return np.array(
        [
            1.0 / joint_speed_ratio(robot, surface, q, d, yaw_free).max()
            for q, d in zip(qs, tan, strict=True)
        ]
    )


def joint_speed_cap(
    robot: RobotModel,
    surface: SurfaceFrame | None = None,
    margin: float = DEFAULT_MARGIN,
    yaw: float = 0.0,
    yaw_free: bool = False,
):
    """A ``speed_cap(points, tangents) -> (n,) m/s`` for :func:`kdtransfer.tracking.retime`:
    ``margin`` × :func:`max_feasible_speed` for the given surface pose (None: the robot's
    ``default_surface()``)."""
    if not (0.0 < margin <= 1.0):
        raise ParameterError(f"joint_speed_cap: margin must be in (0, 1], got {margin!r}")
    surf = robot.default_surface() if surface is None else surface

    def cap(points: FloatArray, tangents: FloatArray) -> FloatArray:
        return margin * max_feasible_speed(robot, surf, points, tangents, yaw, yaw_free)

    return cap
