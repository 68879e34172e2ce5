"""The hybrid force/position QP controller: its tasks, limits, kernel and solvers."""

from kdtransfer.control.hybrid.controller import HybridForcePositionController
from kdtransfer.control.hybrid.gains import HybridGains

__all__ = ["HybridForcePositionController", "HybridGains"]
