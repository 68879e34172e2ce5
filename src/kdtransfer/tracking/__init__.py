"""Fingertip tracking: Kalman filtering, camera-to-surface calibration, retiming to the arm's
limits, and the per-sample :class:`Reference` the controller follows.

Typical offline use (one trial)::

    track = FingertipFilter().filter_trial(trial)              # camera frame, RTS-smoothed
    cal = SurfaceCalibration().fit([track.position[:, track.valid]])
    xy = cal.to_drawing(track.position[:, track.valid])        # surface xy (k, 2), area-checked
    ref, report = retime(track.t[track.valid], xy, force=F_hat, force_t=t_force)
    ref.sample(t) -> kdtransfer.control.Setpoint
"""

from kdtransfer.tracking.calibration import SurfaceCalibration
from kdtransfer.tracking.filter import FingertipFilter
from kdtransfer.tracking.joint_speed import joint_speed_cap, max_feasible_speed
from kdtransfer.tracking.limits import (
    DRAWING_MAX_ACCELERATION,
    DRAWING_MAX_JERK,
    DRAWING_MAX_SPEED,
    GEN2_MAX_LINEAR_SPEED,
    CartesianLimits,
)
from kdtransfer.tracking.reference import Reference
from kdtransfer.tracking.retiming import RetimingReport, retime
from kdtransfer.tracking.track import FilterStep, FingertipTrack, FrameStatus
from kdtransfer.tracking.workspace import DrawingArea

__all__ = [
    "DRAWING_MAX_ACCELERATION",
    "DRAWING_MAX_JERK",
    "DRAWING_MAX_SPEED",
    "GEN2_MAX_LINEAR_SPEED",
    "CartesianLimits",
    "DrawingArea",
    "FilterStep",
    "FingertipFilter",
    "FingertipTrack",
    "FrameStatus",
    "Reference",
    "RetimingReport",
    "SurfaceCalibration",
    "joint_speed_cap",
    "max_feasible_speed",
    "retime",
]
