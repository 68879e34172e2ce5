"""QP backends: one file each. ProxSuite (persistent, warm-started) is the control loop's;
DAQP (persistent, hot-started dual active set) is the alternative for the rare ticks with an
active bound (it decides infeasibility in tens of µs)."""

from kdtransfer.control.hybrid.solvers.base import QPBackend, QPSolution
from kdtransfer.control.hybrid.solvers.daqp_backend import DaqpBackend
from kdtransfer.control.hybrid.solvers.proxsuite_backend import (
    ProxSuiteBackend,
    ProxSuiteRebuiltBackend,
)
from kdtransfer.control.hybrid.solvers.qpsolvers_backend import QpSolversBackend

__all__ = [
    "DaqpBackend",
    "ProxSuiteBackend",
    "ProxSuiteRebuiltBackend",
    "QPBackend",
    "QPSolution",
    "QpSolversBackend",
]
