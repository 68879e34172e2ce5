"""kdtransfer: muscle-synergy kinodynamic transfer from a human demonstration to a Kinova Gen2.

Subpackages follow the data flow: ``datasets`` / ``io`` (sessions), ``emg`` (envelopes and
quality), ``synergy`` (NMF, force synergy, force command), ``tracking`` (fingertip filter,
calibration, retiming), ``robot`` (the Gen2 model), ``control`` (QP controllers), ``sim``
(MuJoCo validation) and ``report``.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from kdtransfer.exceptions import KdTransferError

_SUBPACKAGES = (
    "control",
    "datasets",
    "emg",
    "exceptions",
    "interface",
    "io",
    "pipeline",
    "report",
    "robot",
    "sim",
    "synergy",
    "tracking",
)

if TYPE_CHECKING:  # the names, for type checkers and IDEs; at run time they load on first use
    from kdtransfer import (
        control,
        datasets,
        emg,
        interface,
        io,
        pipeline,
        report,
        robot,
        sim,
        synergy,
        tracking,
    )
    from kdtransfer.pipeline import KinodynamicTransfer


def __getattr__(name: str) -> Any:
    """Subpackages load on first use (``kd.sim`` imports MuJoCo, ``kd.control`` Pinocchio and
    CasADi; ``import kdtransfer.interface`` alone needs only NumPy)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f"kdtransfer.{name}")
    if name == "KinodynamicTransfer":
        return importlib.import_module("kdtransfer.pipeline").KinodynamicTransfer
    raise AttributeError(f"module 'kdtransfer' has no attribute {name!r}")


__version__ = "0.1.0"

__all__ = [
    "KdTransferError",
    "KinodynamicTransfer",
    "__version__",
    "control",
    "datasets",
    "emg",
    "exceptions",
    "interface",
    "io",
    "pipeline",
    "report",
    "robot",
    "sim",
    "synergy",
    "tracking",
]
