"""Controller limits: each turns a physical limit into bounds on the QP's decision vector."""

from kdtransfer.control.hybrid.limits.force_limits import ForceLimit
from kdtransfer.control.hybrid.limits.joint_limits import JointLimit
from kdtransfer.control.hybrid.limits.torque_limits import TorqueLimit

__all__ = ["ForceLimit", "JointLimit", "TorqueLimit"]
